"""docs/performance.md's tables, rendered from the benchmark reports next to it (docs/bench_*.json),
and README.md's example outputs, from their commands' JSON (docs/front_*.json, front_page.py).

A page's prose is written by hand; each table sits between `<!-- generated from FILE -->` and
`<!-- end generated -->` and is rendered here from FILE (relative to the page), so that no figure
on the page can drift from the run that measured it (`stewart-opt bench --page PAGE` rewrites them).
"""

from __future__ import annotations

import json
import re
from pathlib import Path

from .front_page import render_example

BLOCK = re.compile(r"(<!-- generated from (?P<file>[\w./-]+) -->\n)(?P<body>.*?)(<!-- end generated -->)", re.S)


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
    return "\n".join(lines)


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
    if report.get("date"):
        lines += ["", f"Measured {report['date']}."]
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


def scaling_table(report: dict) -> str:
    """A scaling study rerun on its own (its rows, with the note on how it was run)."""
    return "\n".join([f"`{report['config']}`: {report.get('note', '')}", "", *_scaling_lines(report["rows"])])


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
        f"99% of the better one reached {when(eps)} (epsilon-constraint) and {when(nsga)} (NSGA-II)."
    )


def render(file: str, report: dict) -> str:
    """The generated text for one benchmark report file (or an example's, front_page.py)."""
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
    raise ValueError(f"{file}: not a benchmark report this page knows (keys {sorted(report)[:6]})")


def generated_blocks(page: Path) -> list[tuple[str, str]]:
    """(file, body) of every generated block of the page, in order."""
    return [(m.group("file"), m.group("body")) for m in BLOCK.finditer(Path(page).read_text())]


def rendered(page: Path, file: str) -> str:
    """The body a block of `page` generated from `file` (beside the page) should hold."""
    report = json.loads((Path(page).parent / file).read_text())
    return render(file, report).rstrip("\n") + "\n"


def update_page(page: Path) -> int:
    """Rewrite every generated block of `page` from its report; the number of blocks."""
    page = Path(page)
    text = page.read_text()
    count = 0

    def replace(match):
        nonlocal count
        count += 1
        return match.group(1) + rendered(page, match.group("file")) + match.group(4)

    page.write_text(BLOCK.sub(replace, text))
    return count
