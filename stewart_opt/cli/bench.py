"""`stewart-opt bench`: speed and robustness against the scipy baseline, in one run."""

from __future__ import annotations

import json
from pathlib import Path

from ..nlp.workspace_problem import FORMS
from .common import EXIT_OK, bounded_float, bounded_int

#: Most starts of any benchmark part: 10^4 solves already take minutes.
MAX_BENCH_STARTS = 10_000


def cmd_bench(args) -> int:
    if getattr(args, "page", None):
        return _cmd_page(args)
    if getattr(args, "certify", False):
        return _cmd_certify(args)
    if getattr(args, "cluster", False):
        return _cmd_cluster(args)
    if getattr(args, "front", False):
        return _cmd_front(args)
    if getattr(args, "batch", False):
        return _cmd_batch(args)
    if args.workspace or args.scaling:
        return _cmd_workspace(args)
    from ..bench.neutral import benchmark, format_report

    starts = 30 if args.starts is None else args.starts
    report = benchmark(starts, args.seed, args.process_starts, args.parallel_starts, args.memory_starts, args.jit)
    print(format_report(report))
    if args.json:
        Path(args.json).write_text(json.dumps(report, indent=1))
    return EXIT_OK


def _cmd_workspace(args) -> int:
    # a workspace config: the toolbox (exchange method) against the SLSQP baselines, and scaling
    from ..bench.workspace import format_workspace, workspace_benchmark
    from ..study.errors import ConfigError

    if not args.workspace:
        raise ConfigError("bench", "--scaling", "a workspace config: --workspace CONFIG --scaling")
    grids = _scaling_grids(args.workspace, args.scaling_grids) if args.scaling else ()
    report = workspace_benchmark(
        args.workspace, args.starts, args.seed, args.scaling, grids, args.scaling_time_limit, args.form, args.repeat
    )
    print(format_workspace(report))
    if args.json:
        Path(args.json).write_text(json.dumps(report, indent=1))
    return EXIT_OK


def _cmd_page(args) -> int:
    # no measuring: the page's generated tables rewritten from the reports beside it
    from ..bench.performance_page import update_page

    count = update_page(Path(args.page))
    print(f"{args.page}: {count} tables rendered from the benchmark reports beside it")
    return EXIT_OK


def _scaling_grids(config_path: str, text: str) -> tuple[int, ...]:
    """Grid levels of --scaling-grids: each 2 to MAX_GRID_LEVELS, and at most MAX_SAMPLE_POSES
    sample poses on the config's workspace (what a run of that config would accept)."""
    from ..model.workspace import grid_pose_count
    from ..study.config import load_config
    from ..study.errors import ConfigError
    from ..study.workspace_config import MAX_GRID_LEVELS, MAX_SAMPLE_POSES

    items = [item.strip() for item in text.split(",")]
    if not all(item.isdigit() and 2 <= int(item) <= MAX_GRID_LEVELS for item in items):
        raise ConfigError(
            "bench", "--scaling-grids", f"comma-separated grid levels from 2 to {MAX_GRID_LEVELS}, got {text[:50]!r}"
        )
    grids = tuple(int(item) for item in items)
    workspace = load_config(config_path).workspace
    if workspace is None:
        raise ConfigError(config_path, "workspace", "missing; --scaling needs a workspace config")
    for levels in grids:
        count = grid_pose_count(workspace, levels)
        if count > MAX_SAMPLE_POSES:
            raise ConfigError(
                "bench",
                "--scaling-grids",
                f"grid {levels} gives {count} sample poses on {config_path}'s workspace, "
                f"expected at most {MAX_SAMPLE_POSES}",
            )
    return grids


def _cmd_front(args) -> int:
    # the worst-cond(M) / stroke-ratio front: epsilon-constraint (the workspace solver) against NSGA-II, alone
    from ..bench.front import format_front, front_benchmark

    entry = front_benchmark(seed=args.seed)
    print(format_front(entry))
    if args.json:
        Path(args.json).write_text(json.dumps({"front": entry}, indent=1))
    return EXIT_OK


def _cmd_cluster(args) -> int:
    # the sweep on a local Dask cluster against the same sweep serially, alone (it takes minutes)
    from ..bench.cluster import cluster_speedup, format_cluster

    entry = cluster_speedup()
    print(format_cluster(entry))
    if args.json:
        Path(args.json).write_text(json.dumps({"cluster": entry}, indent=1))
    return EXIT_OK


def _cmd_certify(args) -> int:
    # proven bounds for the workspace demo's optima, on its box and a six-axis box, at three gaps
    from ..bench.certify import certify_benchmark, format_certify

    report = certify_benchmark(args.workspace or "configs/workspace_demo.yaml", args.certify_seconds, progress=True)
    print(format_certify(report))
    if args.json:
        Path(args.json).write_text(json.dumps(report, indent=1))
    return EXIT_OK


def _cmd_batch(args) -> int:
    # the batched API (evaluate_designs, solve_many) against its one-at-a-time loops, alone
    from ..bench.batch import batch_benchmark, format_batch

    report = batch_benchmark()
    print(format_batch(report))
    if args.json:
        Path(args.json).write_text(json.dumps(report, indent=1))
    return EXIT_OK


def add_parser(commands) -> None:
    bench_cmd = commands.add_parser("bench", help="speed and robustness against the scipy baseline, in one run")
    bench_cmd.add_argument(
        "--starts",
        type=bounded_int(0, MAX_BENCH_STARTS),
        help="random starts besides the paper's guesses [30; with --workspace: the config's starts]",
    )
    bench_cmd.add_argument("--seed", type=bounded_int(0, 2**32 - 1), default=0, help="seed of the random starts [0]")
    bench_cmd.add_argument("--json", help="write the whole report to this file")
    bench_cmd.add_argument(
        "--repeat",
        type=bounded_int(1, 20),
        default=3,
        help="with --workspace: runs of each solve, every method alike, the least time counted [3]",
    )
    bench_cmd.add_argument(
        "--process-starts",
        type=bounded_int(1, MAX_BENCH_STARTS),
        default=30,
        help="starts of the whole-process timing [30]",
    )
    bench_cmd.add_argument(
        "--parallel-starts",
        type=bounded_int(1, MAX_BENCH_STARTS),
        default=100,
        help="starts of the parallel timing [100]",
    )
    bench_cmd.add_argument(
        "--memory-starts",
        type=bounded_int(1, MAX_BENCH_STARTS),
        default=200,
        help="starts of the peak-memory run [200]",
    )
    bench_cmd.add_argument("--jit", action="store_true", help="also time the NLP compiled to C (slow to build)")
    bench_cmd.add_argument(
        "--cluster", action="store_true", help="only: a 240-solve sweep serially and on a local 2-worker Dask cluster"
    )
    bench_cmd.add_argument(
        "--workspace",
        metavar="CONFIG",
        help="only: the toolbox (SLSQP first, and IPOPT alone) against the SLSQP baselines on this workspace config",
    )
    bench_cmd.add_argument(
        "--form",
        choices=FORMS,
        default="rows",
        help="with --workspace: the worst-case costs' NLP form tried first (docs/formulation.md) [rows]",
    )
    bench_cmd.add_argument(
        "--scaling", action="store_true", help="with --workspace: time and peak memory for 65 to 15625 sample poses"
    )
    bench_cmd.add_argument(
        "--scaling-grids", default="3,4,5", help="grid levels of the scaling study after the corners [3,4,5]"
    )
    bench_cmd.add_argument(
        "--scaling-time-limit",
        type=bounded_float(0.0, 86400.0),
        help="seconds per scaling size, > 0; a slower one ends the study [none]",
    )
    bench_cmd.add_argument(
        "--front", action="store_true", help="only: a trade-off front, epsilon-constraint against NSGA-II"
    )
    bench_cmd.add_argument(
        "--page",
        metavar="MD",
        help="only: rewrite the generated tables of this page (docs/performance.md) from the reports beside it",
    )
    bench_cmd.add_argument(
        "--certify",
        action="store_true",
        help="only: certified bounds of the optima of --workspace CONFIG [configs/workspace_demo.yaml] "
        "at gaps 5%%, 1%%, 0.1%%",
    )
    bench_cmd.add_argument(
        "--certify-seconds",
        type=bounded_float(0.0, 86400.0),
        default=60.0,
        help="with --certify: time budget of each certification, > 0 [60]",
    )
    bench_cmd.add_argument(
        "--batch",
        action="store_true",
        help="only: evaluate_designs on 10^4 designs and solve_many on 100 starts against their loops",
    )
    bench_cmd.set_defaults(handler=cmd_bench)
