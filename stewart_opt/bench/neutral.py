"""Benchmark: the IPOPT pipeline against the scipy baseline, side by side in one run.

Everything is measured in this one process run (or its children), so the printed ratios
compare like with like on the same machine state. Speed is reported, never asserted.
"""

from __future__ import annotations

import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from datetime import date
from pathlib import Path

import casadi as ca
import numpy as np

from ..model.functions import neutral_jacobian
from ..nlp.compiled import CACHE_ENV
from ..nlp.costs import COSTS, get_cost
from ..nlp.problems import build_problem
from ..nlp.solvers import Solver
from ..study.analysis.summary import same_value
from ..study.config.run_config import parse_config, random_designs
from ..study.execution.backends import Progress
from ..study.execution.multistart import run
from .baseline import baseline_solve, numpy_M

PAPER_GUESSES = {
    "fig4a": (3.464, 0.0, 1.732, 0.0, 1.732),
    "fig4b": (2.0, 0.7321, 1.7321, 0.0, 1.0),
    "fig4c": (2.4495, 0.0, 1.414, 0.518, 1.0),
}
BASELINES = ("SLSQP", "Nelder-Mead")


def bench_starts(count: int, seed: int) -> list[np.ndarray]:
    """The paper's three Fig. 4 guesses, then `count` seeded random starts in [0.2, 3]^5."""
    return [np.array(d) for d in PAPER_GUESSES.values()] + list(random_designs(count, seed, 0.2, 3.0))


def _stats(times, evaluations, values, best, cost) -> dict:
    reached = [v is not None and np.isfinite(v) and same_value(v, best) for v in values]
    return {
        "median_time_s": float(np.median(times)),
        "max_time_s": float(np.max(times)),
        "median_evaluations": float(np.median(evaluations)),
        "reached_best_share": float(np.mean(reached)),
        "best_value": float(
            max(values, key=lambda v: -np.inf if v is None else (-v if cost.sense == "minimise" else v))
        ),
    }


def _counted(bar: Progress, result):
    bar.step(bool(getattr(result, "success", True)))
    return result


def compare_solvers(starts: list[np.ndarray]) -> dict:
    """Per cost: time, evaluations and success share of ours, SLSQP-FD and Nelder-Mead."""
    report = {}
    bar = Progress(len(COSTS) * len(starts) * (1 + len(BASELINES)), "bench solves")
    for name in COSTS:
        cost = get_cost(name)
        began = time.perf_counter()
        # compiled functions, as every run gets them once the library is cached
        solver = Solver(build_problem(name), jit=True)
        build_time = time.perf_counter() - began
        ours = [_counted(bar, solver.solve(s)) for s in starts]
        baselines = {m: [_counted(bar, baseline_solve(name, s, m)) for s in starts] for m in BASELINES}
        values = [r.objective for r in ours if r.objective is not None]
        values += [r.fun for rs in baselines.values() for r in rs]
        finite = [v for v in values if np.isfinite(v)]
        best = min(finite) if cost.sense == "minimise" else max(finite)
        methods = {
            "stewart_opt (IPOPT)": _stats(
                [r.wall_time_s for r in ours],
                [r.evaluations.get("f", 0) for r in ours],
                [r.objective for r in ours],
                best,
                cost,
            )
            | {
                "solve_succeeded_share": float(np.mean([r.status == "Solve_Succeeded" for r in ours])),
                "build_time_s": build_time,
                "median_iterations": float(np.median([r.iterations for r in ours])),
                "retried_share": float(np.mean([r.attempts > 1 for r in ours])),
                "compiled": solver.build.compiled,
                "hessian": solver.ipopt_options.get("hessian_approximation", "exact"),
                "median_hessian_evaluations": float(np.median([r.evaluations.get("hess_l", 0) for r in ours])),
                "evaluation_share_of_solve_time": float(
                    np.sum([r.evaluation_time_s for r in ours]) / np.sum([r.wall_time_s for r in ours])
                ),
                "nlp_size": {
                    "x": solver.problem.nlp["x"].numel(),
                    "g": solver.problem.nlp["g"].numel(),
                },
            },
        }
        for method, results in baselines.items():
            methods[f"{method} (scipy, numpy SVD)"] = _stats(
                [r.wall_time_s for r in results], [r.nfev for r in results], [r.fun for r in results], best, cost
            )
        ours_median = methods["stewart_opt (IPOPT)"]["median_time_s"]
        ratios = {m: methods[f"{m} (scipy, numpy SVD)"]["median_time_s"] / ours_median for m in BASELINES}
        report[name] = {"best_value": best, "methods": methods, "median_time_ratio_baseline_over_ours": ratios}
    bar.close()
    return report


def compiled_effect(starts: list[np.ndarray], costs=tuple(COSTS)) -> dict:
    """Per cost, in an empty cache folder: the interpreted build, the cold compiled build (C
    generation and compilation), the warm one (the cached library), the median solve of each,
    whether the results are identical, and after how many solves the compile pays back."""
    entry = {}
    saved = os.environ.get(CACHE_ENV)
    with tempfile.TemporaryDirectory() as cache:
        os.environ[CACHE_ENV] = cache
        try:
            for name in costs:
                problem = build_problem(name)
                builds, solvers = {}, {}
                for label, jit in (("interpreted", False), ("cold", True), ("warm", True)):
                    began = time.perf_counter()
                    solvers[label] = Solver(problem, jit=jit)
                    builds[label] = time.perf_counter() - began
                interpreted = [solvers["interpreted"].solve(s) for s in starts]
                compiled = [solvers["warm"].solve(s) for s in starts]
                slow = float(np.median([r.wall_time_s for r in interpreted]))
                fast = float(np.median([r.wall_time_s for r in compiled]))
                saving = slow - fast + (builds["interpreted"] - builds["warm"]) / max(len(starts), 1)
                entry[name] = {
                    "compiled": solvers["warm"].build.compiled,
                    "interpreted_build_s": builds["interpreted"],
                    "cold_build_s": builds["cold"],
                    "compile_s": solvers["cold"].build.compile_s,
                    "warm_build_s": builds["warm"],
                    "interpreted_median_time_s": slow,
                    "compiled_median_time_s": fast,
                    "identical_results": all(
                        a.status == b.status and a.design == b.design and a.objective == b.objective
                        for a, b in zip(interpreted, compiled)
                    ),
                    "payback_solves": solvers["cold"].build.compile_s / saving if saving > 0 else None,
                }
        finally:
            if saved is None:
                os.environ.pop(CACHE_ENV, None)
            else:
                os.environ[CACHE_ENV] = saved
    return entry


def _timed_run(folder: Path, count: int, seed: int, costs: list[str]) -> tuple[float, float]:
    """(wall time s, peak memory MB) of a serial `stewart-opt run` child of `count` random starts."""
    config = folder / f"bench_{len(costs)}_{count}.yaml"
    config.write_text(
        json.dumps({"name": config.stem, "costs": costs, "random_starts": {"count": count, "seed": seed}})
    )
    out = folder / config.stem
    return _timed_child(
        [sys.executable, "-m", "stewart_opt.cli", "run", str(config), "--out", str(out), "--quiet", "--workers", "1"]
    )


def _timed_child(arguments: list[str]) -> tuple[float, float]:
    """(wall time s, peak resident memory MB) of a child process."""
    began = time.perf_counter()
    child = subprocess.Popen(arguments, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    _, status, usage = os.wait4(child.pid, 0)
    wall = time.perf_counter() - began
    if os.waitstatus_to_exitcode(status) not in (0, 1):
        raise RuntimeError(f"benchmark child failed: {' '.join(arguments)}")
    return wall, usage.ru_maxrss / 1024.0  # Linux reports KiB


def whole_process(count: int, seed: int, folder: Path) -> dict:
    """`stewart-opt run` (import + build + solves) against a scipy SLSQP script, each a fresh process."""
    ours, _ = _timed_run(folder, count, seed, ["condition_number"])
    script = (
        "import numpy as np; from stewart_opt.study.config.run_config import random_designs; "
        "from stewart_opt.bench.baseline import baseline_solve; "
        f"[baseline_solve('condition_number', s, 'SLSQP') for s in random_designs({count}, {seed}, 0.2, 3.0)]"
    )
    slsqp, _ = _timed_child([sys.executable, "-c", script])
    return {"starts": count, "stewart_opt_run_s": ours, "slsqp_script_s": slsqp, "ratio_slsqp_over_ours": slsqp / ours}


def throughput(count: int = 2000) -> dict:
    """Designs per second: numeric M from the CasADi Function (one call per design, and mapped
    over all designs at once) against the plain numpy implementation."""
    designs = random_designs(count, 1, 0.2, 3.0)
    symbol = ca.SX.sym("design", 5)
    function = ca.Function("M", [symbol], [neutral_jacobian(symbol)])
    mapped = function.map(count)
    timings = {}
    began = time.perf_counter()
    for d in designs:
        function(d)
    timings["casadi_per_call"] = count / (time.perf_counter() - began)
    began = time.perf_counter()
    mapped(designs.T)
    timings["casadi_map"] = count / (time.perf_counter() - began)
    began = time.perf_counter()
    for d in designs:
        numpy_M(d)
    timings["numpy_loop"] = count / (time.perf_counter() - began)
    return {
        "designs": count,
        "designs_per_second": timings,
        "ratio_map_over_numpy": timings["casadi_map"] / timings["numpy_loop"],
        "ratio_per_call_over_numpy": timings["casadi_per_call"] / timings["numpy_loop"],
    }


def parallel_speedup(count: int, seed: int, folder: Path) -> dict:
    """Serial against a 2-process pool on the same multistart; the results must be identical."""
    config = parse_config(
        {"name": "parallel", "costs": ["condition_number"], "random_starts": {"count": count, "seed": seed}}
    )
    timings, records = {}, {}
    for workers in (1, 2):
        began = time.perf_counter()
        outcome = run(config, folder / f"parallel{workers}", workers=workers, progress=False)
        timings[workers] = time.perf_counter() - began
        records[workers] = sorted((r["start"], r["objective"], tuple(r["design"].values())) for r in outcome.records)
    return {
        "starts": count,
        "cores": os.cpu_count(),
        "serial_s": timings[1],
        "two_workers_s": timings[2],
        "speedup": timings[1] / timings[2],
        "identical_results": records[1] == records[2],
    }


def peak_memory(count: int, seed: int, folder: Path) -> dict:
    """Peak resident memory of a `stewart-opt run` of all four costs from `count` random starts, serial."""
    wall, peak = _timed_run(folder, count, seed, list(COSTS))
    return {"starts": count, "solves": count * len(COSTS), "peak_rss_mb": peak, "wall_s": wall}


def benchmark(
    starts: int = 30,
    seed: int = 0,
    process_starts: int = 30,
    parallel_starts: int = 100,
    memory_starts: int = 200,
    jit: bool = False,
) -> dict:
    """Run every measurement; returns the JSON-ready report."""
    with tempfile.TemporaryDirectory() as work:
        folder = Path(work)
        extra = {"compiled": compiled_effect(bench_starts(starts, seed))} if jit else {}
        return extra | {
            "date": date.today().isoformat(),
            "machine": {
                "cpu_count": os.cpu_count(),
                "platform": platform.platform(),
                "python": platform.python_version(),
                "processor": platform.processor() or platform.machine(),
                "casadi": ca.__version__,
            },
            "starts": {"paper_guesses": list(PAPER_GUESSES), "random": starts, "seed": seed},
            "solvers": compare_solvers(bench_starts(starts, seed)),
            "whole_process": whole_process(process_starts, seed, folder),
            "throughput": throughput(),
            "parallel": parallel_speedup(parallel_starts, seed, folder),
            "memory": peak_memory(memory_starts, seed, folder),
        }


def format_report(report: dict) -> str:
    lines = [
        f"stewart_opt benchmark {report['date']} on {report['machine']['cpu_count']} cores, "
        f"{report['machine']['platform']}, casadi {report['machine']['casadi']}",
        f"starts: {', '.join(report['starts']['paper_guesses'])} + {report['starts']['random']} random "
        f"(seed {report['starts']['seed']}) in [0.2, 3]^5",
        "",
    ]
    header = f"{'cost / method':<34} {'median s':>9} {'max s':>8} {'evals':>7} {'reach best':>10} {'best value':>13}"
    for cost, entry in report["solvers"].items():
        lines += [cost, header]
        for method, s in entry["methods"].items():
            lines.append(
                f"  {method:<32} {s['median_time_s']:9.4f} {s['max_time_s']:8.4f} {s['median_evaluations']:7.0f} "
                f"{s['reached_best_share']:10.0%} {s['best_value']:13.9g}"
            )
        ratios = ", ".join(f"{m} {r:.1f}x" for m, r in entry["median_time_ratio_baseline_over_ours"].items())
        ours = entry["methods"]["stewart_opt (IPOPT)"]
        size = ours["nlp_size"]
        lines += [
            f"  median-time ratio baseline / ours: {ratios}; IPOPT Solve_Succeeded {ours['solve_succeeded_share']:.0%}",
            f"  where our time goes: {ours['median_iterations']:.0f} iterations (median), "
            f"{ours['evaluation_share_of_solve_time']:.0%} of it evaluating the NLP's functions; "
            f"{size['x']} variables, {size['g']} constraints, {ours['hessian']} Hessian, "
            f"{'compiled' if ours['compiled'] else 'interpreted'} functions, build {ours['build_time_s']:.3f} s, "
            f"{ours['retried_share']:.0%} of starts retried",
            "",
        ]
    w, t, p, m = report["whole_process"], report["throughput"], report["parallel"], report["memory"]
    for cost, c in report.get("compiled", {}).items():
        payback = "never" if c["payback_solves"] is None else f"after {c['payback_solves']:.0f} solves"
        lines.append(
            f"compiled {cost}: compile {c['compile_s']:.1f} s once, then build {c['warm_build_s'] * 1e3:.0f} ms "
            f"(interpreted {c['interpreted_build_s'] * 1e3:.0f} ms); "
            f"median solve {c['compiled_median_time_s'] * 1e3:.2f} ms against "
            f"{c['interpreted_median_time_s'] * 1e3:.2f} ms; identical results: {c['identical_results']}; "
            f"compile pays back {payback}"
        )
    lines += [
        f"whole process, {w['starts']} starts of cond(M): stewart-opt run {w['stewart_opt_run_s']:.2f} s, "
        f"SLSQP script {w['slsqp_script_s']:.2f} s, ratio {w['ratio_slsqp_over_ours']:.1f}x",
        "numeric M, designs/s: "
        + ", ".join(f"{k} {v:,.0f}" for k, v in t["designs_per_second"].items())
        + f" (map / numpy {t['ratio_map_over_numpy']:.1f}x)",
        f"parallel multistart, {p['starts']} starts: serial {p['serial_s']:.2f} s, "
        f"2 workers {p['two_workers_s']:.2f} s, "
        f"speed-up {p['speedup']:.2f}x, identical results: {p['identical_results']}",
        f"peak memory, {m['starts']} starts x 4 costs ({m['solves']} solves, serial): {m['peak_rss_mb']:.0f} MB "
        f"in {m['wall_s']:.1f} s",
    ]
    return "\n".join(lines)
