"""`stewart-opt bench`: speed and robustness against the scipy baseline, in one run.

One benchmark per run: the default (neutral designs), `--workspace CONFIG` (with `--scaling`),
`--front`, `--cluster`, `--certify` or `--page MD`. Every option is checked before anything is
measured: an option the chosen benchmark does not read, two benchmarks at once, a config without
a workspace where one is needed or a `--json` that could not be written is refused in one line.
"""

from __future__ import annotations

import json
from pathlib import Path

from ..nlp.workspace_problem import FORMS
from ..study.errors import ConfigError
from ..study.workspace_config import MAX_GRID_LEVELS
from .common import EXIT_OK, bounded_float, bounded_int, grid_levels
from .option_checks import check_output_file, given_options, refused

#: Most starts of any benchmark part: 10^4 solves already take minutes.
MAX_BENCH_STARTS = 10_000

#: `bench --certify`'s config when --workspace is left out: the source tree's, wherever the
#: command is run from (an installed package without the source tree has none: --workspace then).
DEFAULT_CERTIFY_CONFIG = Path(__file__).resolve().parents[2] / "configs" / "workspace_demo.yaml"

#: Options whose default is filled in once the benchmark is known (None: given or not is told apart).
DEFAULTS = {
    "starts": None,
    "seed": 0,
    "json": None,
    "repeat": 3,
    "form": "rows",
    "scaling": False,
    "scaling_grids": (3, 4, 5),
    "scaling_time_limit": None,
    "process_starts": 30,
    "parallel_starts": 100,
    "memory_starts": 200,
    "jit": False,
    "certify_seconds": 60.0,
    "workspace": None,
}

_DEFAULT_BENCH = "the default benchmark"
#: Per option: the benchmarks that read it, and how the refusal names them.
READ_BY = {
    "starts": ({"neutral", "workspace"}, f"{_DEFAULT_BENCH} or --workspace CONFIG"),
    "seed": ({"neutral", "workspace", "front"}, f"{_DEFAULT_BENCH}, --workspace CONFIG or --front"),
    "json": ({"neutral", "workspace", "front", "cluster", "certify", "batch"}, "every benchmark but --page"),
    "repeat": ({"workspace"}, "--workspace CONFIG"),
    "form": ({"workspace"}, "--workspace CONFIG"),
    "scaling": ({"workspace"}, "--workspace CONFIG"),
    "scaling_grids": ({"scaling"}, "--workspace CONFIG --scaling"),
    "scaling_time_limit": ({"scaling"}, "--workspace CONFIG --scaling"),
    "process_starts": ({"neutral"}, _DEFAULT_BENCH),
    "parallel_starts": ({"neutral"}, _DEFAULT_BENCH),
    "memory_starts": ({"neutral"}, _DEFAULT_BENCH),
    "jit": ({"neutral"}, _DEFAULT_BENCH),
    "certify_seconds": ({"certify"}, "--certify"),
    "workspace": ({"workspace", "certify"}, "its own benchmark or --certify"),
}
#: The benchmarks that run alone, by their flag.
ALONE = ("page", "certify", "cluster", "front", "batch")
_NAMES = {"neutral": _DEFAULT_BENCH, "workspace": "--workspace CONFIG", "page": "--page MD"}


def chosen_benchmark(args) -> set[str]:
    """The benchmark the arguments ask for, as the READ_BY names it reads by ({"workspace",
    "scaling"} for the scaling study); ConfigError for two at once or an option it does not read.
    Every option left out gets its default."""
    alone = [name for name in ALONE if getattr(args, name)]
    if len(alone) > 1:
        flags = " and ".join(f"--{name}" for name in alone)
        raise ConfigError(
            flags, "", "one benchmark per run (each is its own report for docs/performance.md); run them one by one"
        )
    given = given_options(args, DEFAULTS)
    main = alone[0] if alone else ("workspace" if args.workspace else "neutral")
    reading = {main} | ({"scaling"} if main == "workspace" and args.scaling else set())
    for dest in DEFAULTS:
        readers, works_with = READ_BY[dest]
        if dest in given and not readers & reading:
            raise refused(dest, _NAMES.get(main, f"--{main}"), works_with)
    return reading


def cmd_bench(args) -> int:
    reading = chosen_benchmark(args)
    if "page" in reading:
        return _cmd_page(args)
    if "certify" in reading:
        return _cmd_certify(args)
    if "cluster" in reading:
        _json_first(args)
        return _cmd_cluster(args)
    if "front" in reading:
        _json_first(args)
        return _cmd_front(args)
    if "batch" in reading:
        _json_first(args)
        return _cmd_batch(args)
    if "workspace" in reading:
        return _cmd_workspace(args)
    from ..bench.neutral import benchmark, format_report

    _json_first(args)
    starts = 30 if args.starts is None else args.starts
    report = benchmark(starts, args.seed, args.process_starts, args.parallel_starts, args.memory_starts, args.jit)
    print(format_report(report))
    if args.json:
        Path(args.json).write_text(json.dumps(report, indent=1))
    return EXIT_OK


def _json_first(args) -> None:
    """--json checked before the benchmark runs (a folder or a missing one was found only at the end)."""
    if args.json:
        check_output_file(args.json, "--json")


def _cmd_workspace(args) -> int:
    # a workspace config: the toolbox (exchange method) against the SLSQP baselines, and scaling
    from ..bench.workspace import format_workspace, workspace_benchmark

    _workspace_config(args.workspace, "--workspace")
    if args.scaling:
        _check_scaling_grids(args.workspace, args.scaling_grids)
    _json_first(args)
    report = workspace_benchmark(
        args.workspace, args.starts, args.seed, args.scaling, args.scaling_grids, args.scaling_time_limit, args.form,
        args.repeat,
    )  # fmt: skip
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


def _workspace_config(path: str, option: str):
    """The RunConfig at `path`, which a benchmark needs with a workspace (ConfigError otherwise)."""
    from ..study.config import load_config

    config = load_config(path)
    if config.workspace is None:
        raise ConfigError(path, "workspace", f"missing; {option} needs a config with a workspace")
    return config


def _check_scaling_grids(config_path: str, grids: tuple[int, ...]) -> None:
    """Each grid of --scaling-grids gives at most MAX_SAMPLE_POSES sample poses on the config's
    workspace (what a run of that config would accept)."""
    from ..model.workspace import grid_pose_count
    from ..study.workspace_config import MAX_SAMPLE_POSES

    workspace = _workspace_config(config_path, "--scaling").workspace
    for levels in grids:
        count = grid_pose_count(workspace, levels)
        if count > MAX_SAMPLE_POSES:
            raise ConfigError(
                "bench",
                "--scaling-grids",
                f"grid {levels} gives {count} sample poses on {config_path}'s workspace, "
                f"expected at most {MAX_SAMPLE_POSES}",
            )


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

    path = args.workspace or DEFAULT_CERTIFY_CONFIG
    if args.workspace is None and not DEFAULT_CERTIFY_CONFIG.is_file():
        raise ConfigError("--certify", "", f"no default config at {path} (no source tree); give --workspace CONFIG")
    _workspace_config(str(path), "--certify")
    _json_first(args)
    report = certify_benchmark(str(path), args.certify_seconds, progress=True)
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
    # options a benchmark reads have no argparse default (DEFAULTS fills them in): one given to a
    # benchmark that does not read it is refused instead of ignored
    bench_cmd = commands.add_parser("bench", help="speed and robustness against the scipy baseline, in one run")
    bench_cmd.add_argument(
        "--starts",
        type=bounded_int(0, MAX_BENCH_STARTS),
        help="random starts besides the paper's guesses [30; with --workspace: the config's starts]",
    )
    bench_cmd.add_argument("--seed", type=bounded_int(0, 2**32 - 1), help="seed of the random starts [0]")
    bench_cmd.add_argument("--json", help="write the whole report to this file (checked before anything runs)")
    bench_cmd.add_argument(
        "--repeat",
        type=bounded_int(1, 20),
        help="with --workspace: runs of each solve, every method alike, the least time counted [3]",
    )
    for name, default, what in (
        ("process", 30, "the whole-process timing"),
        ("parallel", 100, "the parallel timing"),
        ("memory", 200, "the peak-memory run"),
    ):
        bench_cmd.add_argument(
            f"--{name}-starts", type=bounded_int(1, MAX_BENCH_STARTS), help=f"starts of {what} [{default}]"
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
        help="with --workspace: the worst-case costs' NLP form tried first (docs/formulation.md) [rows]",
    )
    bench_cmd.add_argument(
        "--scaling", action="store_true", help="with --workspace: time and peak memory for 65 to 15625 sample poses"
    )
    bench_cmd.add_argument(
        "--scaling-grids",
        type=grid_levels(MAX_GRID_LEVELS),
        help="with --scaling: grid levels of the scaling study after the corners [3,4,5]",
    )
    bench_cmd.add_argument(
        "--scaling-time-limit",
        type=bounded_float(0.0, 86400.0),
        help="with --scaling: seconds per scaling size, > 0; a slower one ends the study [none]",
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
        help="only: certified bounds of the optima of --workspace CONFIG at gaps 5%%, 1%%, 0.1%% "
        "[the source tree's configs/workspace_demo.yaml, from any folder]",
    )
    bench_cmd.add_argument(
        "--certify-seconds",
        type=bounded_float(0.0, 86400.0),
        help="with --certify: time budget of each certification, > 0 [60]",
    )
    bench_cmd.add_argument(
        "--batch",
        action="store_true",
        help="only: evaluate_designs on 10^4 designs and solve_many on 100 starts against their loops",
    )
    bench_cmd.set_defaults(handler=cmd_bench)
