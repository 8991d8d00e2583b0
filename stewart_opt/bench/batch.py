"""Benchmark of the batched API against its one-at-a-time baseline, in one run.

Three parts, each timed against the loop a user would otherwise write: `evaluate_designs` on
10^4 designs against `evaluate_design` per design; `evaluate_designs_over_poses` on designs x
the workspace demo's samples against `evaluate_over_poses` per design; `Solver.solve_many` on
100 starts (serially and with two forked workers) against one `solve` per start. Each part
checks that the batch gives the loop's values. Times are the least of `repeat` runs on a shared
machine: compare them within the report (as ratios), not across machines.
"""

from __future__ import annotations

import os
import time

import numpy as np

from ..model.batch import evaluate_designs, evaluate_designs_over_poses
from ..model.indices import evaluate_design
from ..model.workspace import Workspace, sample_offsets
from ..model.workspace_indices import evaluate_over_poses
from ..nlp.problems import build_problem
from ..nlp.solvers import Solver

#: Design ranges of the random designs (lengths), wide enough to hold singular designs too.
LOW, HIGH = 0.2, 3.0
#: The workspace demo's box (configs/workspace_demo.yaml): its corners are the poses.
DEMO_BOX = Workspace(
    translation={axis: (-0.2, 0.2) for axis in ("x", "y", "z")},
    rotation_deg={"roll": (-10.0, 10.0), "pitch": (-10.0, 10.0)},
)
#: The solve_many part's cost and its timing fields (left out of the comparison of results).
SOLVE_COST = "condition_number"
TIMING = ("wall_time_s", "evaluation_time_s")


def _least(repeat: int, function) -> tuple[float, object]:
    """(least wall time over `repeat` runs (s), the last run's value)."""
    best, value = np.inf, None
    for _ in range(repeat):
        began = time.perf_counter()
        value = function()
        best = min(best, time.perf_counter() - began)
    return best, value


def _relative_gap(a: np.ndarray, b: np.ndarray) -> float:
    """Largest |a - b| / |b| over the finite entries; inf where one is finite and the other not."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if not np.array_equal(np.isfinite(a), np.isfinite(b)):
        return float("inf")
    finite = np.isfinite(b)
    if not finite.any():
        return 0.0
    return float(np.max(np.abs(a[finite] - b[finite]) / np.maximum(np.abs(b[finite]), 1e-300)))


def evaluate_part(designs: np.ndarray, repeat: int) -> dict:
    """evaluate_designs against a loop of evaluate_design over the same designs."""
    evaluate_designs(designs[:8])  # the mapped Function built before timing, as the loop's is
    loop_s, loop = _least(repeat, lambda: [evaluate_design(d) for d in designs])
    batch_s, batch = _least(repeat, lambda: evaluate_designs(designs))
    sigma_loop = np.array([np.full(9, np.nan) if r.sigma_M is None else r.sigma_M for r in loop])
    gap = max(
        _relative_gap(batch.cond_M, [r.cond_M for r in loop]),
        _relative_gap(batch.cond_J, [r.cond_J for r in loop]),
        _relative_gap(batch.sigma_M, sigma_loop),
    )
    return {
        "designs": len(designs),
        "loop_s": round(loop_s, 4),
        "batch_s": round(batch_s, 4),
        "loop_us_per_design": round(1e6 * loop_s / len(designs), 2),
        "batch_us_per_design": round(1e6 * batch_s / len(designs), 2),
        "speedup": round(loop_s / batch_s, 2),
        "max_relative_difference": gap,
        "same_singular_flags": bool(np.array_equal(batch.singular, [r.singular for r in loop])),
    }


def workspace_part(designs: np.ndarray, repeat: int) -> dict:
    """evaluate_designs_over_poses against a loop of evaluate_over_poses (no clearance: the
    batch leaves it out) over the demo's corners."""
    offsets = sample_offsets(DEMO_BOX)
    loop_s, loop = _least(repeat, lambda: [evaluate_over_poses(d, offsets, clearance=False) for d in designs])
    batch_s, batch = _least(repeat, lambda: evaluate_designs_over_poses(designs, offsets))
    gap = max(
        _relative_gap(batch.cond_M, np.array([r.cond_M for r in loop])),
        _relative_gap(batch.leg_lengths, np.array([r.leg_lengths for r in loop])),
    )
    return {
        "designs": len(designs),
        "poses": len(offsets),
        "loop_s": round(loop_s, 4),
        "batch_s": round(batch_s, 4),
        "speedup": round(loop_s / batch_s, 2),
        "max_relative_difference": gap,
    }


def _comparable(result) -> dict:
    return {key: value for key, value in result.to_json().items() if key not in TIMING}


def solve_part(starts: np.ndarray, workers: int) -> dict:
    """solve_many (serial, then `workers` forked processes) against a loop of solve."""
    solver = Solver(build_problem(SOLVE_COST))
    solver.solve(starts[0])  # IPOPT's first call (its libraries loaded) before timing
    names = [f"start {i}" for i in range(len(starts))]
    began = time.perf_counter()
    loop = [solver.solve(start, name) for start, name in zip(starts, names)]
    loop_s = time.perf_counter() - began
    began = time.perf_counter()
    serial = solver.solve_many(starts, names=names)
    serial_s = time.perf_counter() - began
    began = time.perf_counter()
    parallel = solver.solve_many(starts, workers=workers, names=names)
    parallel_s = time.perf_counter() - began
    expected = [_comparable(r) for r in loop]
    return {
        "cost": SOLVE_COST,
        "starts": len(starts),
        "workers": workers,
        "loop_s": round(loop_s, 3),
        "solve_many_s": round(serial_s, 3),
        f"solve_many_{workers}_workers_s": round(parallel_s, 3),
        "serial_ratio": round(loop_s / serial_s, 2),
        "workers_speedup": round(loop_s / parallel_s, 2),
        "same_results_serial": [_comparable(r) for r in serial] == expected,
        "same_results_workers": [_comparable(r) for r in parallel] == expected,
        "verified_successes": sum(r.success for r in loop),
    }


def batch_benchmark(designs: int = 10_000, starts: int = 100, seed: int = 0, repeat: int = 3, workers: int = 2) -> dict:
    """The three parts' report (JSON-safe): seeded random designs uniform in [LOW, HIGH]^5 and
    random starts of the same law."""
    rng = np.random.default_rng(seed)
    matrix = rng.uniform(LOW, HIGH, size=(designs, 5))
    start_rows = rng.uniform(LOW, HIGH, size=(starts, 5))
    return {
        "batch": {
            "seed": seed,
            "cpus": os.cpu_count(),
            "repeat": repeat,
            "evaluate": evaluate_part(matrix, repeat),
            "workspace_evaluate": workspace_part(matrix[: max(1, designs // 20)], repeat),
            "solve_many": solve_part(start_rows, workers),
        }
    }


def format_batch(report: dict) -> str:
    """The report as the lines `stewart-opt bench --batch` prints."""
    entry = report["batch"]
    evaluate, workspace, solves = entry["evaluate"], entry["workspace_evaluate"], entry["solve_many"]
    workers = solves["workers"]
    return "\n".join(
        [
            f"evaluate_designs, {evaluate['designs']} designs: {evaluate['batch_s']:.3f} s "
            f"({evaluate['batch_us_per_design']} us per design) vs a loop of evaluate_design "
            f"{evaluate['loop_s']:.3f} s "
            f"({evaluate['loop_us_per_design']} us): {evaluate['speedup']}x, largest relative difference "
            f"{evaluate['max_relative_difference']:.1e}",
            f"evaluate_designs_over_poses, {workspace['designs']} designs x {workspace['poses']} poses: "
            f"{workspace['batch_s']:.3f} s vs a loop of evaluate_over_poses {workspace['loop_s']:.3f} s: "
            f"{workspace['speedup']}x, largest relative difference {workspace['max_relative_difference']:.1e}",
            f"solve_many, {solves['starts']} starts of {solves['cost']}: {solves['solve_many_s']:.2f} s serially, "
            f"{solves[f'solve_many_{workers}_workers_s']:.2f} s with {workers} workers, vs {solves['loop_s']:.2f} s "
            f"for a loop of solve: {solves['workers_speedup']}x with workers; results equal to the loop's: "
            f"{solves['same_results_serial'] and solves['same_results_workers']}",
        ]
    )
