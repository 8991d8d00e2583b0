"""Workspace benchmark: a config's discretised workspace problem solved by the toolbox (the
exchange method, with SLSQP first and with IPOPT alone) and by the numpy + scipy SLSQP
baselines (finite differences, exact gradients) from the same starts, and how the toolbox's
time and memory grow with the number of sample poses.

Both methods are judged alike, at the design each returns: its cost over the config's samples
by numpy's SVD (the physical costs by the model's forces and frequencies), and feasible when the
largest relative constraint violation over the samples (the physical limits' too) is at most
FEASIBLE_TOL. Speed is reported, never asserted.

A data sheet (a config with physics): the baseline is the finite-difference one, with the
physical costs and limits in numpy (baseline.numpy_physics); IPOPT alone and the exact-gradient
baseline (M's costs only) are left out. With a leg-force limit, the sheet is also solved at a
force limit it cannot meet (INFEASIBLE_SHARE of the least worst |f_i| found, in tens of N),
each start's time and failure reported.
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
import threading
import time
from dataclasses import replace

import numpy as np

from ..model.design import DESIGN_NAMES
from ..model.three_points import ThreePoints
from ..model.workspace import sample_offsets
from ..model.workspace_indices import evaluate_over_poses
from ..model.workspace_physics import physics_over_poses
from ..nlp.active import INFEASIBLE
from ..nlp.costs import WORKSPACE_COSTS, get_workspace_cost
from ..nlp.formulations import WorkspaceLimits, violations
from ..nlp.solvers import CONVERGED_STATUSES
from ..nlp.workspace import DEFAULT_SOLVER, WorkspaceSolver, attempts_for
from ..study.analysis.summary import same_value
from ..study.config.run_config import RunConfig, load_config
from .baseline import WORKSPACE_BASELINE_COSTS, workspace_baseline_solve
from .baseline_exact import METHOD as EXACT_METHOD
from .baseline_exact import workspace_exact_baseline_solve
from .neutral import bench_starts
from .stamp import measured_now

#: Largest relative constraint violation (over the samples) of a design counted as feasible.
FEASIBLE_TOL = 1e-6
#: Grid levels of the scaling study after the corners: with all six axes free, 65 (corners),
#: 729, 4096 and 15625 poses.
SCALING_GRIDS = (3, 4, 5)
#: A data sheet's unreachable force limit: the largest multiple of 10 N at most this share of
#: the least worst |f_i| the comparison found (150 N on both data-sheet configs).
INFEASIBLE_SHARE = 0.96


def _judge(config: RunConfig, cost_name: str, design: np.ndarray, offsets: np.ndarray) -> tuple[float, float]:
    """(cost over the offsets by SVD or the physics, largest relative violation (0 if feasible)) of a design."""
    indices = evaluate_over_poses(design, offsets, config.three_points, config.length)
    limits = WorkspaceLimits.of_config(config)
    design_violation, per_pose = violations(limits, indices, design=design)
    violation = max(0.0, float(design_violation), float(np.max(per_pose, initial=-np.inf)))
    if cost_name in ("worst_leg_force", "lowest_natural_frequency"):
        over = physics_over_poses(design, offsets, config.physics)
        value = over.pose_max_force.max() if cost_name == "worst_leg_force" else over.first_frequency.min()
        return float(value), violation
    value = {
        "worst_condition_number": indices.worst_cond_M,
        "worst_min_singular_value": indices.worst_min_sigma_M,
        "conditioning_index": indices.conditioning_index,
    }[cost_name]
    return float(value), violation


def _baseline_unsupported(config: RunConfig, cost_name: str) -> str:
    """Why the baseline cannot solve this problem ('' if it can)."""
    if cost_name not in WORKSPACE_BASELINE_COSTS:
        return f"no baseline for {cost_name}"
    if config.jacobian != "M" or config.three_points != ThreePoints():
        return "the baseline knows M with T = B1, B3, B5 only"
    if getattr(config.constraints, "leg_clearance", None) is not None and config.physics is None:
        return "the baseline has no leg clearance constraint"
    return ""


def _baseline_notes(config: RunConfig) -> list[str]:
    """What the baselines leave out of a data sheet's problem (judged with it all the same)."""
    if config.physics is None:
        return []
    notes = ["IPOPT alone and the exact-gradient baseline (M's costs) not run on a data sheet"]
    if getattr(config.constraints, "leg_clearance", None) is not None:
        notes.append("the baseline has no leg clearance rows: its designs are judged with the clearance")
    return notes


FD_METHOD = "SLSQP-FD epigraph (scipy, numpy SVD)"
#: The toolbox's rows, by workspace solver (nlp.workspace.SOLVERS); OURS, the default's, is what the ratios divide by.
SOLVER_METHODS = {"slsqp": "stewart_opt (SLSQP, exchange)", "ipopt": "stewart_opt (IPOPT, exchange)"}
OURS = SOLVER_METHODS[DEFAULT_SOLVER]


def _baseline(config: RunConfig, cost_name: str, start: np.ndarray, offsets: np.ndarray, exact: bool = False):
    variables = config.variables
    lower = np.array([variables[n].lower if n in variables else 0.0 for n in DESIGN_NAMES])
    upper = np.array([variables[n].upper if n in variables else 10.0 for n in DESIGN_NAMES])
    gauge = None if config.gauge.kind == "none" else (config.gauge.kind, config.gauge.value)
    constraints = config.constraints
    solve = workspace_exact_baseline_solve if exact else workspace_baseline_solve
    physical = {}
    if config.physics is not None:
        limits = config.physics_limits
        physical = {
            "physics": config.physics,
            "leg_force_max": getattr(limits, "leg_force_max_N", None),
            "frequency_min": getattr(limits, "natural_frequency_min_hz", None),
        }
    return solve(
        cost_name,
        start,
        offsets,
        lower,
        upper,
        gauge,
        constraints.stroke_ratio,
        constraints.leg_length,
        constraints.joint_angle_deg,
        constraints.base_radius_max,
        **physical,
    )


def _method_stats(times, values, violations_, best, sense) -> dict:
    feasible = [v is not None and math.isfinite(v) and g <= FEASIBLE_TOL for v, g in zip(values, violations_)]
    reached = [f and same_value(v, best) for f, v in zip(feasible, values)]
    good = [v for f, v in zip(feasible, values) if f]
    return {
        "median_time_s": float(np.median(times)),
        "max_time_s": float(np.max(times)),
        "feasible_share": float(np.mean(feasible)),
        "reached_best_share": float(np.mean(reached)),
        "best_value": (min(good) if sense == "minimise" else max(good)) if good else None,
    }


def _least_time(repeat: int, solve, *args, **kwargs):
    """`solve(*args, **kwargs)` `repeat` times: the last result with the least wall time of them
    all (timeit's rule: the least disturbed by the rest of the machine; the solves are deterministic)."""
    results = [solve(*args, **kwargs) for _ in range(max(1, repeat))]
    return replace(results[-1], wall_time_s=min(r.wall_time_s for r in results))


def workspace_comparison(
    config: RunConfig, starts: list[np.ndarray], names: list[str] | None = None, form: str = "rows", repeat: int = 1
) -> dict:
    """Per workspace cost of the config: the toolbox with each workspace solver (exchange method,
    worst-case costs first in `form`) and the two SLSQP baselines from the same starts (5,) over
    the config's samples, judged alike; the ratios are of the default solver's median time.
    repeat: each solve's time is the least of this many runs, for every method alike."""
    offsets = sample_offsets(config.workspace)
    names = names or [f"start {i}" for i in range(len(starts))]
    report = {}
    for cost_name in config.costs:
        if cost_name not in WORKSPACE_COSTS:
            continue
        cost = get_workspace_cost(cost_name)
        entry = {"poses": len(offsets)}
        runs = {}
        for solver_name, method in SOLVER_METHODS.items():
            if solver_name != "ipopt" and all(a[1] != solver_name for a in attempts_for(cost_name, form, solver_name)):
                continue  # this form or cost is IPOPT's alone: the IPOPT row says it all
            if solver_name == "ipopt" and config.physics is not None:
                continue  # seconds to minutes per solve on a data sheet (docs/performance.md)
            began = time.perf_counter()
            solver = WorkspaceSolver.from_config(replace(config, workspace_solver=solver_name), cost_name, form)
            build = time.perf_counter() - began
            results = [_least_time(repeat, solver.solve, s, n) for s, n in zip(starts, names)]
            judged = [_judge(config, cost_name, r.design_vector, offsets) for r in results]
            runs[method] = (results, judged)
            entry[method] = {
                "build_s": build,
                "converged_share": float(np.mean([r.status in CONVERGED_STATUSES for r in results])),
                "verified_success_share": float(np.mean([r.success for r in results])),
                "median_iterations": float(np.median([r.iterations for r in results])),
                "median_exchange_rounds": float(np.median([r.exchange_rounds for r in results])),
                "median_verify_time_s": float(np.median([r.verify_time_s for r in results])),
                # how many solves each attempt count ended in: 1 = the first solver and form alone
                "attempts": {
                    str(n): sum(r.attempts == n for r in results) for n in sorted({r.attempts for r in results})
                },
            }
        ours_method = OURS if OURS in runs else SOLVER_METHODS["ipopt"]
        unsupported = _baseline_unsupported(config, cost_name)
        theirs, theirs_judged, exact, exact_judged = [], [], [], []
        if not unsupported:
            theirs = [_least_time(repeat, _baseline, config, cost_name, s, offsets) for s in starts]
            theirs_judged = [_judge(config, cost_name, r.x, offsets) for r in theirs]
        if not unsupported and config.physics is None:
            exact = [_least_time(repeat, _baseline, config, cost_name, s, offsets, exact=True) for s in starts]
            exact_judged = [_judge(config, cost_name, r.x, offsets) for r in exact]
        judged = [j for _, run in runs.values() for j in run] + theirs_judged + exact_judged
        feasible_values = [v for v, g in judged if math.isfinite(v) and g <= FEASIBLE_TOL]
        best = (min(feasible_values) if cost.sense == "minimise" else max(feasible_values)) if feasible_values else None
        entry["best_value"] = best
        for method, (results, run_judged) in runs.items():
            times = [r.wall_time_s for r in results]
            values, violations_ = [v for v, _ in run_judged], [g for _, g in run_judged]
            entry[method] |= _method_stats(times, values, violations_, best, cost.sense)
        ours_time = entry[ours_method]["median_time_s"]
        if ours_method != SOLVER_METHODS["ipopt"] and SOLVER_METHODS["ipopt"] in entry:
            entry["median_time_ratio_ipopt_over_ours"] = entry[SOLVER_METHODS["ipopt"]]["median_time_s"] / ours_time
        if unsupported:
            entry["baseline"] = unsupported
        else:
            entry["SLSQP-FD epigraph (scipy, numpy SVD)"] = _method_stats(
                [r.wall_time_s for r in theirs],
                [v for v, _ in theirs_judged],
                [g for _, g in theirs_judged],
                best,
                cost.sense,
            ) | {"median_evaluations": float(np.median([r.nfev for r in theirs]))}
            entry["median_time_ratio_baseline_over_ours"] = entry[FD_METHOD]["median_time_s"] / ours_time
        if exact:
            entry[EXACT_METHOD] = _method_stats(
                [r.wall_time_s for r in exact],
                [v for v, _ in exact_judged],
                [g for _, g in exact_judged],
                best,
                cost.sense,
            ) | {"median_evaluations": float(np.median([r.nfev for r in exact]))}
            entry["median_time_ratio_exact_baseline_over_ours"] = entry[EXACT_METHOD]["median_time_s"] / ours_time
        if _baseline_notes(config):
            entry["baseline_notes"] = _baseline_notes(config)
        report[cost_name] = entry
    return report


def infeasible_probe(config: RunConfig, comparison: dict, starts, names) -> dict | None:
    """A data sheet at a force limit it cannot meet (INFEASIBLE_SHARE of the least worst |f_i| the
    comparison found, rounded down to 10 N). Per cost and start: wall time (s), status and failure; whether every
    failure names leg_force_N with a reach within 1 % of that least value. None without a
    leg-force limit or a worst_leg_force optimum."""
    limits = getattr(config, "physics_limits", None)
    least = comparison.get("worst_leg_force", {}).get("best_value")
    if limits is None or limits.leg_force_max_N is None or least is None:
        return None
    bound = 10.0 * math.floor(INFEASIBLE_SHARE * least / 10.0)
    sheet = replace(config, physics_limits=replace(limits, leg_force_max_N=bound))
    probe = {"leg_force_max_N": bound, "least_worst_force_N": least, "costs": {}}
    for cost_name in config.costs:
        solver = WorkspaceSolver.from_config(sheet, cost_name)
        runs = []
        for start, name in zip(starts, names):
            began = time.perf_counter()
            result = solver.solve(start, name)
            seconds = time.perf_counter() - began
            failure = result.failure or ""
            reach = None
            if failure.startswith("leg_force_N max"):
                reach = float(failure.split(" is ", 1)[1].split(" N", 1)[0])
            named = result.status == INFEASIBLE and reach is not None and abs(reach - least) <= 0.01 * least
            runs.append({"start": name, "wall_s": seconds, "status": result.status, "named": named, "failure": failure})
        probe["costs"][cost_name] = {
            "max_wall_s": max(r["wall_s"] for r in runs),
            "named_share": float(np.mean([r["named"] for r in runs])),
            "runs": runs,
        }
    return probe


def _starts(config: RunConfig, count: int | None, seed: int) -> tuple[list[np.ndarray], list[str]]:
    if count is None:
        return [np.array(s.design) for s in config.starts], [s.name for s in config.starts]
    starts = bench_starts(count, seed)
    return starts, [f"start {i}" for i in range(len(starts))]


def scaling_child(config_path: str, samples: str, count: int | None, seed: int) -> dict:
    """In this process: the config with `samples` (JSON) solved by the toolbox (its default
    workspace solver) from the starts, per workspace cost: median time per solve, success share
    (the parent reads the peak memory)."""
    config = load_config(config_path)
    config = replace(config, workspace=replace(config.workspace, samples=json.loads(samples)))
    starts, names = _starts(config, count, seed)
    entry = {"poses": len(sample_offsets(config.workspace)), "costs": {}}
    for cost_name in config.costs:
        if cost_name not in WORKSPACE_COSTS:
            continue
        began = time.perf_counter()
        solver = WorkspaceSolver.from_config(config, cost_name)
        build = time.perf_counter() - began
        results = [solver.solve(s, n) for s, n in zip(starts, names)]
        entry["costs"][cost_name] = {
            "build_s": build,
            "median_time_s": float(np.median([r.wall_time_s for r in results])),
            "median_verify_time_s": float(np.median([r.verify_time_s for r in results])),
            "verified_success_share": float(np.mean([r.success for r in results])),
            "median_exchange_rounds": float(np.median([r.exchange_rounds for r in results])),
        }
    return entry


def scaling_study(
    config_path: str, count: int | None, seed: int, grids=SCALING_GRIDS, time_limit_s: float | None = None
) -> list[dict]:
    """The corners, then grids of `grids` levels, each in a fresh child process: median
    time per solve, peak memory, and both as ratios to the corners. A child that fails or runs
    past `time_limit_s` ends the study with a row saying so (its peak memory is kept)."""
    config = load_config(config_path)
    rows = []
    for label, samples in [("corners", "corners")] + [(f"grid {g}", {"grid": g}) for g in grids]:
        arguments = [sys.executable, "-m", __name__, config_path, json.dumps(samples), str(seed)]
        if count is not None:
            arguments.append(str(count))
        began = time.perf_counter()
        child = subprocess.Popen(arguments, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
        timer = threading.Timer(time_limit_s, child.kill) if time_limit_s else None
        if timer:
            timer.start()
        out = child.stdout.read()
        _, status, usage = os.wait4(child.pid, 0)
        if timer:
            timer.cancel()
        row = {"samples": label, "wall_s": time.perf_counter() - began, "peak_rss_mb": usage.ru_maxrss / 1024.0}
        if os.waitstatus_to_exitcode(status) != 0:
            poses = len(sample_offsets(replace(config.workspace, samples=samples)))
            killed = time_limit_s and row["wall_s"] >= time_limit_s
            reason = f"stopped after {time_limit_s:g} s" if killed else "the child process failed"
            rows.append(row | {"poses": poses, "finished": False, "reason": reason, "costs": {}})
            break
        rows.append(row | {"finished": True} | json.loads(out))
    base = rows[0]
    for row in rows:
        row["pose_ratio"] = row["poses"] / base["poses"]
        if row["finished"] and base["finished"]:
            row["time_ratio"] = {
                c: row["costs"][c]["median_time_s"] / base["costs"][c]["median_time_s"] for c in row["costs"]
            }
    return rows


def workspace_benchmark(
    config_path: str,
    starts: int | None = None,
    seed: int = 0,
    scaling: bool = False,
    grids=SCALING_GRIDS,
    time_limit_s: float | None = None,
    form: str = "rows",
    repeat: int = 1,
) -> dict:
    """The comparison (and with `scaling` the scaling study over `grids`) of the config at
    `config_path`; form: the worst-case costs' first NLP form (workspace_problem.FORMS); repeat:
    runs per solve of the comparison, the least time counted."""
    config = load_config(config_path)
    if config.workspace is None:
        from ..study.errors import ConfigError

        raise ConfigError(config_path, "workspace", "a workspace to benchmark (bench --workspace)")
    start_designs, names = _starts(config, starts, seed)
    report = {
        "config": str(config_path),
        "date": measured_now(),
        "starts": len(start_designs),
        "constraints": config.constraints.to_config(),
        "form": form,
        "repeat": repeat,
        "comparison": workspace_comparison(config, start_designs, names, form, repeat),
    }
    if config.physics is not None:
        limits = config.physics_limits
        report["physics_limits"] = {
            "leg_force_max_N": getattr(limits, "leg_force_max_N", None),
            "natural_frequency_min_hz": getattr(limits, "natural_frequency_min_hz", None),
        }
        probe = infeasible_probe(config, report["comparison"], start_designs, names)
        if probe is not None:
            report["infeasible"] = probe
    if scaling:
        report["scaling"] = scaling_study(str(config_path), starts, seed, grids, time_limit_s)
    return report


def format_workspace(report: dict) -> str:
    repeat = report.get("repeat", 1)
    times = f", each time the least of {repeat} runs" if repeat > 1 else ""
    lines = [f"workspace benchmark of {report['config']}: {report['starts']} starts{times}", ""]
    header = f"{'cost / method':<40} {'median s':>9} {'max s':>8} {'feasible':>9} {'reach best':>10} {'best value':>13}"
    for cost, entry in report["comparison"].items():
        lines += [f"{cost} over {entry['poses']} poses (best feasible {entry['best_value']})", header]
        for method, s in entry.items():
            if isinstance(s, dict):
                best = "n/a" if s["best_value"] is None else f"{s['best_value']:.9g}"
                lines.append(
                    f"  {method:<38} {s['median_time_s']:9.4f} {s['max_time_s']:8.4f} {s['feasible_share']:9.0%} "
                    f"{s['reached_best_share']:10.0%} {best:>13}"
                )
        for method in SOLVER_METHODS.values():
            if method not in entry:
                continue
            ours = entry[method]
            converged = ours.get("converged_share", ours.get("solve_succeeded_share"))
            lines.append(
                f"  {method}: converged {converged:.0%}, verified {ours['verified_success_share']:.0%}, "
                f"median {ours['median_exchange_rounds']:.0f} exchange rounds, {ours['median_iterations']:.0f} "
                f"iterations, solves per attempt count {ours.get('attempts', {})}"
            )
        if "median_time_ratio_baseline_over_ours" in entry:
            ipopt = entry.get("median_time_ratio_ipopt_over_ours")
            exact = entry.get("median_time_ratio_exact_baseline_over_ours")
            lines.append(
                f"  median-time ratio SLSQP-FD / ours: {entry['median_time_ratio_baseline_over_ours']:.2f}x"
                + ("" if exact is None else f", SLSQP exact / ours: {exact:.2f}x")
                + ("" if ipopt is None else f", IPOPT alone / ours: {ipopt:.2f}x")
            )
        else:
            lines.append(f"  baseline: {entry['baseline']}")
        lines += [f"  note: {note}" for note in entry.get("baseline_notes", [])]
        lines.append("")
    probe = report.get("infeasible")
    if probe is not None:
        lines.append(
            f"at leg_force_N max {probe['leg_force_max_N']:g} N (the least worst |f_i| found: "
            f"{probe['least_worst_force_N']:.6g} N):"
        )
        for cost, entry in probe["costs"].items():
            lines.append(
                f"  {cost}: slowest start {entry['max_wall_s']:.3f} s, {entry['named_share']:.0%} named leg_force_N "
                f"within 1 %; {entry['runs'][0]['failure']}"
            )
        lines.append("")
    for row in report.get("scaling", []):
        if not row["finished"]:
            lines.append(
                f"scaling {row['samples']:>7}: {row['poses']:6d} poses ({row['pose_ratio']:.0f}x), not finished: "
                f"{row['reason']} (peak {row['peak_rss_mb']:.0f} MB)"
            )
            continue
        costs = ", ".join(
            f"{c} {v['median_time_s'] * 1e3:.1f} ms ({row['time_ratio'][c]:.2f}x)" for c, v in row["costs"].items()
        )
        lines.append(
            f"scaling {row['samples']:>7}: {row['poses']:6d} poses ({row['pose_ratio']:.0f}x), peak "
            f"{row['peak_rss_mb']:.0f} MB; median per solve: {costs}"
        )
    return "\n".join(lines)


if __name__ == "__main__":
    # scaling child: CONFIG SAMPLES_JSON SEED [COUNT]
    config_arg, samples_arg, seed_arg = sys.argv[1:4]
    count_arg = int(sys.argv[4]) if len(sys.argv) > 4 else None
    print(json.dumps(scaling_child(config_arg, samples_arg, count_arg, int(seed_arg))))
