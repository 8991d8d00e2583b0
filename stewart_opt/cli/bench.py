"""`stewart-opt bench`: speed and robustness against the scipy baseline, in one run."""

from __future__ import annotations

import json
from pathlib import Path

from .common import EXIT_OK


def cmd_bench(args) -> int:
    if getattr(args, "cluster", False):
        return _cmd_cluster(args)
    from ..report.bench import benchmark, format_report

    report = benchmark(args.starts, args.seed, args.process_starts, args.parallel_starts, args.memory_starts, args.jit)
    print(format_report(report))
    if args.json:
        Path(args.json).write_text(json.dumps(report, indent=1))
    return EXIT_OK


def _cmd_cluster(args) -> int:
    # the sweep on a local Dask cluster against the same sweep serially, alone (it takes minutes)
    from ..report.cluster_bench import cluster_speedup, format_cluster

    entry = cluster_speedup()
    print(format_cluster(entry))
    if args.json:
        Path(args.json).write_text(json.dumps({"cluster": entry}, indent=1))
    return EXIT_OK


def add_parser(commands) -> None:
    bench_cmd = commands.add_parser("bench", help="speed and robustness against the scipy baseline, in one run")
    bench_cmd.add_argument("--starts", type=int, default=30, help="random starts besides the paper's guesses [30]")
    bench_cmd.add_argument("--seed", type=int, default=0, help="seed of the random starts [0]")
    bench_cmd.add_argument("--json", help="write the whole report to this file")
    bench_cmd.add_argument("--process-starts", type=int, default=30, help="starts of the whole-process timing [30]")
    bench_cmd.add_argument("--parallel-starts", type=int, default=100, help="starts of the parallel timing [100]")
    bench_cmd.add_argument("--memory-starts", type=int, default=200, help="starts of the peak-memory run [200]")
    bench_cmd.add_argument("--jit", action="store_true", help="also time the NLP compiled to C (slow to build)")
    bench_cmd.add_argument(
        "--cluster", action="store_true", help="only: a 240-solve sweep serially and on a local 2-worker Dask cluster"
    )
    bench_cmd.set_defaults(handler=cmd_bench)
