"""docs/performance.md's tables, rendered from the benchmark reports next to it (docs/bench_*.json),
and README.md's example outputs, from their commands' JSON (docs/front_*.json, front_page.py).

A page's prose is written by hand; each table sits between `<!-- generated from FILE -->` (or
`<!-- generated from FILE VIEW -->`, one of VIEWS, when a page shows several views of one report)
and `<!-- end generated -->` and is rendered here from FILE (relative to the page), so that no
figure on the page can drift from the run that measured it (`stewart-opt bench --page PAGE`
rewrites them). Past figures come from docs/bench_history.json (history.py): every committed
version of the reports.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

from ..study.errors import ConfigError
from .fallbacks import fallbacks_table
from .front_page import render_example
from .history import COMMAND as HISTORY_COMMAND
from .history import HISTORY

BLOCK = re.compile(
    r"(<!-- generated from (?P<source>(?P<file>[\w./-]+)(?: (?P<view>[\w-]+))?) -->\n)"
    r"(?P<body>.*?)(<!-- end generated -->)",
    re.S,
)


def _ms(seconds) -> str:
    return "n/a" if seconds is None else f"{seconds * 1e3:.1f} ms"


def _share(value) -> str:
    return "n/a" if value is None else f"{value:.0%}"


def _ratio(value) -> str:
    return "n/a" if value is None else f"{value:.2f}x"


def neutral_table(report: dict) -> str:
    """Per neutral-pose cost: each method's median time per solve and share of starts at the best."""
    costs = report["solvers"]
    methods = list(next(iter(costs.values()))["methods"])
    ratios = list(next(iter(costs.values()))["median_time_ratio_baseline_over_ours"])
    header = ["cost", *methods, *(f"{name} / ours" for name in ratios)]
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for cost, entry in costs.items():
        cells = [
            f"{_ms(entry['methods'][m]['median_time_s'])}, {_share(entry['methods'][m]['reached_best_share'])}"
            for m in methods
        ]
        cells += [_ratio(entry["median_time_ratio_baseline_over_ours"][name]) for name in ratios]
        lines.append("| " + " | ".join([cost, *cells]) + " |")
    return "\n".join([*lines, "", _neutral_measured(report)])


def _methods(entry: dict) -> list[str]:
    """The methods of one workspace cost's comparison: the entries that hold a median time."""
    return [key for key, value in entry.items() if isinstance(value, dict) and "median_time_s" in value]


def _method_cell(stats: dict) -> str:
    verified = stats.get("verified_success_share", stats.get("feasible_share"))
    return (
        f"{_ms(stats['median_time_s'])}, {_share(verified)} verified/feasible, "
        f"{_share(stats.get('reached_best_share'))} at the best, {stats.get('best_value', float('nan')):.9g}"
    )


def workspace_table(report: dict) -> str:
    """Per workspace cost: each method's median time, verified (or feasible) share, share at the
    best and best value, then the baselines' time over ours."""
    lines = [f"`{report['config']}`, {report['starts']} starts per cost:", ""]
    entries = report["comparison"]
    methods = _methods(next(iter(entries.values())))
    ratio_keys = sorted({k for e in entries.values() for k in e if k.startswith("median_time_ratio")})
    header = [
        "cost (poses)",
        *methods,
        *(key.replace("median_time_ratio_", "").replace("_", " ") for key in ratio_keys),
    ]
    lines += ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for cost, entry in entries.items():
        cells = [_method_cell(entry[m]) if m in entry else "n/a" for m in methods]
        for key in ratio_keys:
            value = entry.get(key)
            if isinstance(value, dict):
                cells.append(", ".join(f"{name} {_ratio(v)}" for name, v in value.items()))
            else:
                cells.append(_ratio(value))
        lines.append("| " + " | ".join([f"{cost} ({entry.get('poses', '?')})", *cells]) + " |")
    scaling = report.get("scaling") or []
    if scaling:
        lines += ["", *_scaling_lines(scaling)]
    if report.get("infeasible"):
        lines += ["", *_infeasible_lines(report["infeasible"])]
    lines += ["", measured(report, f"stewart-opt bench --workspace {report['config']}")]
    return "\n".join(lines)


def _infeasible_lines(probe: dict) -> list[str]:
    """A data sheet at a force limit it cannot meet: per cost the slowest start, the share of
    starts whose failure names leg_force_N within 1 % of the least worst |f_i|, and one failure."""
    lines = [
        f"At `leg_force_N: {{max: {probe['leg_force_max_N']:g}}}` (the least worst |f_i| found: "
        f"{probe['least_worst_force_N']:.6g} N):",
        "",
        "| cost | slowest start | named within 1 % | failure (first start) |",
        "|---|---|---|---|",
    ]
    for cost, entry in probe["costs"].items():
        failure = entry["runs"][0]["failure"].replace("|", "\\|")
        lines.append(f"| {cost} | {entry['max_wall_s']:.3f} s | {_share(entry['named_share'])} | {failure} |")
    return lines


def _scaling_lines(rows: list[dict]) -> list[str]:
    """The table of a scaling study's rows (samples, poses, median time per solve of each cost,
    peak memory), each size's poses and times as multiples of the first row's; a row that did not
    finish says why."""
    first = rows[0]
    costs = list(first["costs"])
    lines = ["| samples | poses | " + " | ".join(costs) + " | peak memory |", "|" + "---|" * (len(costs) + 3)]
    for row in rows:
        if not row.get("finished", True):
            lines.append(f"| {row['samples']} | {row.get('poses', '?')} | not finished: {row.get('reason', '')} |")
            continue
        cells = []
        for cost in costs:
            entry, base = row["costs"].get(cost), first["costs"][cost]["median_time_s"]
            cells.append(
                "n/a" if entry is None else f"{_ms(entry['median_time_s'])} ({entry['median_time_s'] / base:.1f}x)"
            )
        lines.append(
            f"| {row['samples']} | {row['poses']} ({row['poses'] / first['poses']:.0f}x) | "
            + " | ".join(cells)
            + f" | {row['peak_rss_mb']:.0f} MB |"
        )
    return lines


def workspace_solvers(report: dict) -> str:
    """A workspace report's methods per cost (ours on the exchange, SLSQP first, then the
    baselines): median iterations (evaluations for a baseline) and time per solve, that time over
    the first method's, verified (or feasible) share and share at the best."""
    lines = [
        "| cost (poses) | method | iterations (evaluations) | solve (median) | time / first's | verified "
        "| at the best |",
        "|---|---|---|---|---|---|---|",
    ]
    for cost, entry in report["comparison"].items():
        methods = _methods(entry)
        first = entry[methods[0]]["median_time_s"]
        for method in methods:
            stats = entry[method]
            steps = stats.get("median_iterations")
            steps = f"({stats['median_evaluations']:g})" if steps is None else f"{steps:g}"
            lines.append(
                f"| {cost} ({entry['poses']}) | {method} | {steps} | {_ms(stats['median_time_s'])} "
                f"| {_ratio(stats['median_time_s'] / first)} "
                f"| {_share(stats.get('verified_success_share', stats.get('feasible_share')))} "
                f"| {_share(stats['reached_best_share'])} |"
            )
    return "\n".join([*lines, "", measured(report, f"stewart-opt bench --workspace {report['config']}")])


def scaling_table(report: dict) -> str:
    """A scaling study rerun on its own (its rows, with the note on how it was run)."""
    lines = [f"`{report['config']}`: {report.get('note', '')}", "", *_scaling_lines(report["rows"])]
    return "\n".join([*lines, "", measured(report, f"stewart-opt bench --workspace {report['config']} --scaling")])


def cluster_line(report: dict) -> str:
    c = report["cluster"]
    load = c.get("load_average")
    under = f" (load average {load[0]:.1f} before, {load[1]:.1f} after)" if load else ""
    if "workers_cpu_s" in c:
        # the cores the run needs, apart from what other jobs took: the busiest worker's CPU time
        workers = ", ".join(f"{s:.1f}" for s in c["workers_cpu_s"])
        under += (
            f"; CPU time serial {c['serial_cpu_s']:.1f} s, per worker {workers} s, client {c['client_cpu_s']:.1f} s"
            f" (serial CPU over the busiest worker's: {c['serial_cpu_s'] / max(c['workers_cpu_s']):.2f}x)"
        )
    return (
        f"{c['solves']} solves over {c['grid_points']} grid points (median solve {_ms(c['median_solve_s'])}, "
        f"least {_ms(c['min_solve_s'])}): serial {c['serial_s']:.1f} s, {c['workers']} one-thread Dask workers "
        f"{c['cluster_s']:.1f} s: **{c['speedup']:.2f}x**; identical tables: {c['identical_results']}{under}."
        + _short_tasks_line(c)
        + " "
        + measured(report, "stewart-opt bench --cluster")
    )


def _short_tasks_line(c: dict) -> str:
    """The engine's cost per task, when the report measured it (bench.cluster.short_tasks)."""
    short = c.get("short_tasks")
    if not short:
        return ""
    ideal = short["tasks"] * short["task_s"] / c["workers"]
    return (
        f" {short['tasks']} sleeps of {_ms(short['task_s'])} on the same cluster: one per Dask task"
        f" {short['one_per_dask_task_s']:.2f} s, in batches of about {short['batch_s']} s of work"
        f" {short['batched_s']:.2f} s (both workers busy throughout: {ideal:.2f} s)."
    )


def certify_table(report: dict) -> str:
    """Per design, box and target gap: the proven cond(M) bound, the worst found, gap, boxes and seconds;
    then the smaller boxes' runs with their time relative to the 5 % run."""
    lines = [
        "| cost | box | sampled worst | target | proven cond(M) <= | worst found | gap | boxes | s | status |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for entry in report["designs"]:
        if not entry["success"]:
            lines.append(f"| {entry['cost']} | solve failed | | | | | | | | |")
            continue
        for label, box in entry["boxes"].items():
            for run in box["runs"]:
                bound = "null" if run["cond_upper"] is None else f"{run['cond_upper']:.5g}"
                gap = "n/a" if run["cond_gap"] is None else f"{100 * run['cond_gap']:.2f} %"
                lines.append(
                    f"| {entry['cost']} | {label} | {box['sampled_worst_cond_M']:.5g} | {100 * run['target_gap']:g} % "
                    f"| {bound} | {run['cond_found']:.5g} | {gap} | {run['boxes']} | {run['seconds']:.1f} "
                    f"| {run['status']} |"
                )
    scaling = report.get("gap_scaling")
    if scaling:
        lines += [
            "",
            f"Smaller boxes, optimum of {scaling['cost']}:",
            "",
            "| box | target | proven cond(M) <= | worst found | boxes | s | time / 5 % run | status |",
            "|---|---|---|---|---|---|---|---|",
        ]
        for label, box in scaling["boxes"].items():
            for run in box["runs"]:
                bound = "null" if run["cond_upper"] is None else f"{run['cond_upper']:.6g}"
                lines.append(
                    f"| {label} | {100 * run['target_gap']:g} % | {bound} | {run['cond_found']:.6g} | {run['boxes']} "
                    f"| {run['seconds']:.2f} | {run['time_ratio_to_first_gap']:g}x | {run['status']} |"
                )
    if report.get("targets"):
        lines += ["", *_target_lines(report["targets"])]
    lines += ["", measured(report, _certify_command(report))]
    return "\n".join(lines)


def _target_lines(targets: dict) -> list[str]:
    """The certification targets: each one's time limit, status, boxes, seconds, whether it was met,
    and what it proved (its message)."""
    lines = ["| target | limit | status | boxes | s | met | result |", "|---|---|---|---|---|---|---|"]
    for run in targets.values():
        met = "**met**" if run["met"] else "not met"
        message = run.get("message", run.get("failure", "")).replace("|", "\\|")
        lines.append(
            f"| {run['target']} | {run.get('limit_s', 0):g} s | {run['status']} | {run.get('boxes', '')} "
            f"| {run.get('seconds', '')} | {met} | {message} |"
        )
    return lines


def front_line(report: dict) -> str:
    f = report["front"]
    eps, nsga = f["epsilon_constraint"], f["nsga2"]

    def when(entry):
        seconds = entry.get("time_to_99_percent_s")
        return "never" if seconds is None else f"after {seconds:.1f} s"

    return (
        f"Hypervolume against {tuple(f['reference_point'])}: epsilon-constraint {eps['hypervolume']:.3f}, "
        f"NSGA-II (population {nsga['population']}) {nsga['hypervolume']:.3f}, in {f['wall_time_s']:.1f} s each; "
        f"99% of the better one reached {when(eps)} (epsilon-constraint) and {when(nsga)} (NSGA-II). "
    ) + measured(report, "stewart-opt bench --front")


def _command_path(config: str) -> str:
    """A report's config as the command was given it: from `configs/` on (the certify benchmark
    keeps the absolute path of the machine it ran on)."""
    return config[config.index("configs/") :] if "configs/" in config else config


def _certify_command(report: dict) -> str:
    return f"stewart-opt bench --certify --workspace {_command_path(report['config'])}"


def measured(report: dict, command: str, where: str = "") -> str:
    """The line that says when and by which command a report was measured: its "date", or when
    the report was committed (`committed`, from the history) when it holds no date."""
    if report.get("date"):
        return f"Measured {report['date']} by `{command}`{where}."
    committed = f", the report committed {report['committed']}" if report.get("committed") else ""
    return f"Measured by `{command}`{where}{committed}."


def _neutral_measured(report: dict) -> str:
    """The neutral benchmark's measured line, with the machine it ran on."""
    m = report.get("machine") or {}
    machine = f" on {m['cpu_count']} cores, {m['platform']}, Python {m['python']}, casadi {m['casadi']}" if m else ""
    return measured(report, "stewart-opt bench --jit", machine)


def compiled_table(report: dict) -> str:
    """bench.json's compiled functions per cost: compile time, build and median solve time
    interpreted and compiled, the solves a compile pays back after, identical results."""
    lines = [
        "| cost | compile | build: interpreted, compiled | solve: interpreted, compiled | pays back after "
        "| identical |",
        "|---|---|---|---|---|---|",
    ]
    for cost, c in report["compiled"].items():
        lines.append(
            f"| {cost} | {c['compile_s']:.1f} s | {_ms(c['interpreted_build_s'])}, {_ms(c['warm_build_s'])} "
            f"| {_ms(c['interpreted_median_time_s'])}, {_ms(c['compiled_median_time_s'])} "
            f"| {c['payback_solves']:.0f} solves | {c['identical_results']} |"
        )
    return "\n".join([*lines, "", _neutral_measured(report)])


def process_lines(report: dict) -> str:
    """bench.json's whole-process, parallel, memory and throughput parts, one line each."""
    w, p, m, t = report["whole_process"], report["parallel"], report["memory"], report["throughput"]
    rate = t["designs_per_second"]
    return "\n".join(
        [
            f"- Whole process (`stewart-opt run`: import, build, solves), {w['starts']} starts of cond(M): "
            f"{w['stewart_opt_run_s']:.2f} s against {w['slsqp_script_s']:.2f} s for an SLSQP script: "
            f"{_ratio(w['ratio_slsqp_over_ours'])}.",
            f"- Parallel multistart, {p['starts']} starts on {p['cores']} cores: serial {p['serial_s']:.2f} s, "
            f"two workers {p['two_workers_s']:.2f} s: {_ratio(p['speedup'])}; identical results: "
            f"{p['identical_results']}.",
            f"- Peak memory of a {m['starts']}-start run of all four costs ({m['solves']} solves): "
            f"{m['peak_rss_mb']:.0f} MB.",
            f"- Numeric M over {t['designs']} designs: {rate['casadi_map']:,.0f} designs/s with the mapped CasADi "
            f"Function, {rate['casadi_per_call']:,.0f} one call at a time, {rate['numpy_loop']:,.0f} for a numpy loop.",
            "",
            _neutral_measured(report),
        ]
    )


def ipopt_settings(report: dict) -> str:
    """bench.json's first attempt per neutral-pose cost: its Hessian, median iterations and time
    per solve, share of the solve time in the NLP's functions, share of starts retried, share
    ending in Solve_Succeeded and the best value."""
    lines = [
        "| cost | Hessian | iterations (median) | solve (median) | in the functions | retried "
        "| Solve_Succeeded | best |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for cost, entry in report["solvers"].items():
        ours = entry["methods"][next(iter(entry["methods"]))]
        lines.append(
            f"| {cost} | {ours['hessian']} | {ours['median_iterations']:g} | {_ms(ours['median_time_s'])} "
            f"| {_share(ours.get('evaluation_share_of_solve_time'))} | {_share(ours['retried_share'])} "
            f"| {_share(ours['solve_succeeded_share'])} | {entry['best_value']:.10g} |"
        )
    return "\n".join([*lines, "", _neutral_measured(report)])


def batch_table(report: dict) -> str:
    """bench_batch.json: each batch function against the loop of its one-at-a-time call."""
    b = report["batch"]
    e, w, s = b["evaluate"], b["workspace_evaluate"], b["solve_many"]

    def values(entry):
        diff = entry["max_relative_difference"]
        return "identical" if diff == 0 else f"largest relative difference {diff:.1e}"

    def seconds(value):
        return f"{value:.2f} s" if value >= 1 else _ms(value)

    same = "every record equal but its times"
    lines = [
        "| part | batch | loop of the one-design call | batch / loop | values |",
        "|---|---|---|---|---|",
        f"| `evaluate_designs`, {e['designs']} designs at the neutral pose | {seconds(e['batch_s'])} "
        f"({e['batch_us_per_design']:.1f} us per design) | `evaluate_design`: {seconds(e['loop_s'])} "
        f"({e['loop_us_per_design']:.1f} us) | **{_ratio(e['speedup'])}** | {values(e)} |",
        f"| `evaluate_designs_over_poses`, {w['designs']} designs x {w['poses']} poses | {seconds(w['batch_s'])} "
        f"| `evaluate_over_poses`: {seconds(w['loop_s'])} | {_ratio(w['speedup'])} | {values(w)} |",
        f"| `Solver.solve_many`, {s['starts']} {s['cost']} starts, serial | {seconds(s['solve_many_s'])} "
        f"| `solve` per start: {seconds(s['loop_s'])} | {_ratio(s['serial_ratio'])} "
        f"| {same if s['same_results_serial'] else 'records differ'} |",
        f"| `Solver.solve_many`, {s['workers']} forked workers | {seconds(s['solve_many_2_workers_s'])} "
        f"| {seconds(s['loop_s'])} | **{_ratio(s['workers_speedup'])}** "
        f"| {same if s['same_results_workers'] else 'records differ'}; {s['verified_successes']} of {s['starts']} "
        "verified |",
    ]
    return "\n".join([*lines, "", measured(report, "stewart-opt bench --batch")])


def datasheet_best(report: dict) -> str:
    """A data-sheet benchmark's best value per cost under its physical limits, and the least
    worst |f_i| at the infeasible force limit."""
    limits = report["physics_limits"]
    lines = [
        f"Under `leg_force_N: {{max: {limits['leg_force_max_N']:g}}}` and "
        f"`natural_frequency_hz: {{min: {limits['natural_frequency_min_hz']:g}}}`, {report['starts']} starts per cost:",
        "",
        "| cost | best | verified | at the best |",
        "|---|---|---|---|",
    ]
    for cost, entry in report["comparison"].items():
        ours = entry[_methods(entry)[0]]
        lines.append(
            f"| {cost} | {entry['best_value']:.6g} | {_share(ours['verified_success_share'])} "
            f"| {_share(ours['reached_best_share'])} |"
        )
    probe = report.get("infeasible")
    if probe:
        named = min(entry["named_share"] for entry in probe["costs"].values())
        lines += [
            "",
            f"At `leg_force_N: {{max: {probe['leg_force_max_N']:g}}}` the least worst |f_i| under the other limits "
            f"is {probe['least_worst_force_N']:.6g} N; at least {_share(named)} of each cost's starts fail naming "
            "the limit and that value within 1 %.",
        ]
    return "\n".join([*lines, "", measured(report, f"stewart-opt bench --workspace {report['config']}")])


def infeasible_failure(report: dict) -> str:
    """A data-sheet benchmark's failure at the force limit it cannot meet, as its first start's
    record names it."""
    probe = report["infeasible"]
    failure = probe["costs"][next(iter(probe["costs"]))]["runs"][0]["failure"]
    return f"`{failure}`\n\n" + measured(report, f"stewart-opt bench --workspace {report['config']}")


def gap_growth(report: dict) -> str:
    """The certification benchmark's growth of the box count as the target gap shrinks, per
    optimum and box: each gap's boxes over the next larger gap's."""
    lines = ["| cost | box | boxes per gap | growth as the gap shrinks |", "|---|---|---|---|"]
    for entry in report["designs"]:
        for label, box in (entry.get("boxes") or {}).items():
            runs = box["runs"]
            counts = ", ".join(f"{100 * r['target_gap']:g} %: {r['boxes']}" for r in runs)
            growth = ", ".join(
                f"{_ratio(b['boxes'] / a['boxes'])} ({100 * a['target_gap']:g} -> {100 * b['target_gap']:g} %)"
                for a, b in zip(runs, runs[1:])
            )
            lines.append(f"| {entry['cost']} | {label} | {counts} | {growth} |")
    return "\n".join(lines)


def targets_table(report: dict) -> str:
    """The certification benchmark's targets alone, with the command that measured them."""
    return "\n".join([*_target_lines(report["targets"]), "", measured(report, _certify_command(report))])


def _subject(text: str) -> str:
    """A commit subject up to its first parenthesis (the figures the page shows follow it)."""
    head = text.split(" (", 1)[0].rstrip(" ;,:")
    return (head[:117] + "...") if len(head) > 120 else head


def _cell(value) -> str:
    if value is None:
        return ""
    if isinstance(value, float):
        return f"{value:.3g}"
    return str(value)


def history_table(report: dict, benchmark: str, columns: list[tuple[str, object]]) -> str:
    """One benchmark's figures over its committed versions (docs/bench_history.json): a row per
    commit, oldest first; `columns` are (header, cell) with cell a function of the version's
    {key: value}, blank when the version lacks a key."""
    versions: dict[str, dict] = {}
    for entry in report["entries"]:
        if entry["benchmark"] == benchmark:
            version = versions.setdefault(entry["commit"], {"date": entry["date"], "subject": entry["subject"]})
            version[entry["key"]] = entry["value"]
    header = ["committed", "change", *(name for name, _ in columns)]
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for version in versions.values():
        cells = []
        for _, cell in columns:
            try:
                cells.append(cell(version))
            except (KeyError, TypeError):
                cells.append("")
        lines.append(f"| {version['date']} | {_subject(version['subject'])} | " + " | ".join(cells) + " |")
    return "\n".join([*lines, "", f"From every committed version of docs/{benchmark} (`{HISTORY_COMMAND}`)."])


def _key(key: str, form=_cell):
    return lambda version: form(version[key])


def _boxes(run: str):
    """A certification run's cell: boxes and seconds, and its status when it is not certified."""

    def cell(version):
        status = version.get(f"{run} status", "certified")
        mark = "" if status == "certified" else f" ({status})"
        return f"{version[f'{run} boxes']}, {version[f'{run} s']:g} s{mark}"

    return cell


def _time(key: str):
    return _key(key, _ms)


def _times(key: str):
    return _key(key, _ratio)


_WORST_COND = "worst_condition_number"
HISTORY_VIEWS = {
    "certify": (
        "bench_certify.json",
        [
            (f"{box} {gap}", _boxes(f"{_WORST_COND} {key} {gap}"))
            for box, key in (("six-axis", "six_axes"), ("five-axis", "config"))
            for gap in ("5 %", "1 %", "0.1 %")
        ],
    ),
    "neutral": (
        "bench.json",
        [
            (
                f"{cost}: ours, SLSQP-FD / ours",
                lambda v, c=cost: (
                    f"{_ms(v[f'{c} stewart_opt (IPOPT) median_time_s'])}, {_ratio(v[f'{c} SLSQP / ours'])}"
                ),
            )
            for cost in ("condition_number", "min_singular_value")
        ],
    ),
    "workspace": (
        "bench_workspace_demo.json",
        [
            (name, _time(f"{_WORST_COND} {method} median_time_s"))
            for name, method in (
                ("IPOPT", "stewart_opt (IPOPT, exchange)"),
                ("SLSQP (default)", "stewart_opt (SLSQP, exchange)"),
                ("FD script", "SLSQP-FD epigraph (scipy, numpy SVD)"),
                ("exact-gradient SLSQP", "SLSQP exact gradients (scipy, numpy SVD)"),
            )
        ],
    ),
    "cluster": (
        "bench_cluster.json",
        [
            ("solves", _key("solves")),
            ("median solve", _time("median_solve_s")),
            ("serial", _key("serial_s", lambda s: f"{s:.1f} s")),
            ("2 workers", _key("cluster_s", lambda s: f"{s:.1f} s")),
            ("speedup", _times("speedup")),
        ],
    ),
    "front": (
        "bench_front.json",
        [
            ("epsilon-constraint hypervolume", _key("epsilon_constraint hypervolume", lambda h: f"{h:.4g}")),
            ("its 99 % after", _key("epsilon_constraint time_to_99_percent_s", lambda s: f"{s:.2f} s")),
            ("NSGA-II hypervolume", _key("nsga2 hypervolume", lambda h: f"{h:.4g}")),
            ("its 99 % after", _key("nsga2 time_to_99_percent_s", lambda s: f"{s:.2f} s")),
            ("wall time each", _key("wall_time_s", lambda s: f"{s:.1f} s")),
        ],
    ),
}


def _target(name: str):
    """A certification target's cell: its boxes and seconds."""
    return lambda version: f"{version[f'target {name} boxes']}, {version[f'target {name} s']:g} s"


CERTIFY_TARGETS = [
    ("six-axis cond(M) to 1 %", _target("six_axes_cond_M")),
    ("cond(J) to 1 %", _target("half_six_axes_cond_J")),
    ("singular pose inside", _target("singular_inside")),
    ("data sheet's box", _target("datasheet")),
]


def target_history(report: dict) -> str:
    """The certification targets' boxes and seconds over the committed versions that hold them
    (a version from before the targets has no row)."""
    table = history_table(report, "bench_certify.json", CERTIFY_TARGETS)
    empty = "| " + " | ".join([""] * len(CERTIFY_TARGETS)) + " |"
    return "\n".join(line for line in table.split("\n") if not line.endswith(empty))


#: Views a block may name after its file (`<!-- generated from FILE VIEW -->`).
VIEWS = {
    "compiled": compiled_table,
    "ipopt": ipopt_settings,
    "solvers": workspace_solvers,
    "process": process_lines,
    "best": datasheet_best,
    "failure": infeasible_failure,
    "growth": gap_growth,
    "targets": targets_table,
    "target-history": target_history,
    **{
        name: (lambda report, b=benchmark, c=columns: history_table(report, b, c))
        for name, (benchmark, columns) in HISTORY_VIEWS.items()
    },
}


def render(file: str, report: dict, view: str | None = None) -> str:
    """The generated text for one benchmark report file (or an example's, front_page.py); `view`
    names one of VIEWS when the block shows a view of the report other than its default."""
    if view is not None:
        if view not in VIEWS:
            raise ConfigError(file, "", f"no view {view!r} (views: {', '.join(sorted(VIEWS))})")
        return VIEWS[view](report)
    if "example" in report:
        return render_example(report)
    if "solvers" in report:
        return neutral_table(report)
    if "comparison" in report:
        return workspace_table(report)
    if "rows" in report and "time_ratio" in report:
        return scaling_table(report)
    if "cluster" in report:
        return cluster_line(report)
    if "front" in report:
        return front_line(report)
    if "gap_scaling" in report:
        return certify_table(report)
    if "batch" in report:
        return batch_table(report)
    if "wide_starts" in report:
        return fallbacks_table(report)
    if "entries" in report:
        raise ConfigError(file, "", f"a history shows one view of it (views: {', '.join(sorted(HISTORY_VIEWS))})")
    raise ConfigError(file, "", f"not a benchmark report this page knows (keys {sorted(report)[:6]})")


def generated_blocks(page: Path) -> list[tuple[str, str]]:
    """(source, body) of every generated block of the page, in order; the source is the marker's
    "FILE" or "FILE VIEW"."""
    return [(m.group("source"), m.group("body")) for m in BLOCK.finditer(Path(page).read_text())]


def source_file(source: str) -> str:
    """The file a block's source names (its view left out)."""
    return source.split(" ", 1)[0]


def _committed(folder: Path, file: str) -> str | None:
    """When the last version of a report without a date of its own was committed, from the history
    beside it (its test checks that this version is the report kept today); None without one."""
    history = folder / HISTORY
    if file == HISTORY or not history.is_file():
        return None
    dates = [e["date"] for e in json.loads(history.read_text())["entries"] if e["benchmark"] == file]
    return dates[-1] if dates else None


def rendered(page: Path, source: str) -> str:
    """The body a block of `page` generated from `source` ("FILE" or "FILE VIEW", FILE beside the
    page) should hold."""
    file, _, view = source.partition(" ")
    marker = f"<!-- generated from {source} -->"
    try:
        report = json.loads((Path(page).parent / file).read_text())
        if isinstance(report, dict) and "date" not in report:
            report = {**report, "committed": _committed(Path(page).parent, file)}
        return render(file, report, view or None).rstrip("\n") + "\n"
    except json.JSONDecodeError as error:
        raise ConfigError(str(page), marker, f"{file} is not JSON ({error})") from None
    except ConfigError as error:
        raise ConfigError(str(page), marker, f"{file}: {error.expected}") from None
    except (KeyError, TypeError, IndexError) as error:
        # a report of another version or kind: the key its renderer looked for
        raise ConfigError(str(page), marker, f"{file} lacks {error} where its renderer reads it") from None


def update_page(page: Path) -> int:
    """Rewrite every generated block of `page` from its report; the number of blocks."""
    page = Path(page)
    text = page.read_text()
    count = 0

    def replace(match):
        nonlocal count
        count += 1
        return match.group(1) + rendered(page, match.group("source")) + "<!-- end generated -->"

    page.write_text(BLOCK.sub(replace, text))
    return count
