"""`stewart-opt bench`: speed and robustness against the scipy baseline, in one run.

One benchmark per run: the default (neutral designs), `--workspace CONFIG` (with `--scaling`),
`--front`, `--cluster`, `--certify`, `--batch`, `--fallbacks` or `--page MD`. Every option is checked before anything is
measured: an option the chosen benchmark does not read, two benchmarks at once, a config without
a workspace where one is needed or a `--json` that could not be written is refused in one line.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from ..nlp.problems import FORMS, check_form
from ..study.config.workspace_config import MAX_GRID_LEVELS
from ..study.errors import ConfigError
from .common import EXIT_OK, bounded_float, bounded_int, grid_levels
from .option_checks import check_output_file, given_options, refused

#: Most starts of any benchmark part: 10^4 solves already take minutes.
MAX_BENCH_STARTS = 10_000

#: `bench --certify`'s config when --workspace is left out: the source tree's, wherever the
#: command is run from (an installed package without the source tree has none: --workspace then).
DEFAULT_CERTIFY_CONFIG = Path(__file__).resolve().parents[2] / "configs" / "workspace_demo.yaml"

_DEFAULT_BENCH = "the default benchmark"
#: Per option: its default (filled in once the benchmark is known: no argparse default, so that one
#: given is told from one left out), the benchmarks that read it and how a refusal names them.
OPTIONS = {
    "starts": (None, {"neutral", "workspace", "fallbacks"}, f"{_DEFAULT_BENCH}, --workspace CONFIG or --fallbacks"),
    "seed": (0, {"neutral", "workspace", "front"}, f"{_DEFAULT_BENCH}, --workspace CONFIG or --front"),
    "json": (
        None,
        {"neutral", "workspace", "front", "cluster", "certify", "batch", "fallbacks"},
        "every benchmark but --page",
    ),
    "repeat": (3, {"workspace"}, "--workspace CONFIG"),
    "form": ("rows", {"workspace"}, "--workspace CONFIG"),
    "scaling": (False, {"workspace"}, "--workspace CONFIG"),
    "scaling_grids": ((3, 4, 5), {"scaling"}, "--workspace CONFIG --scaling"),
    "scaling_time_limit": (None, {"scaling"}, "--workspace CONFIG --scaling"),
    "process_starts": (30, {"neutral"}, _DEFAULT_BENCH),
    "parallel_starts": (100, {"neutral"}, _DEFAULT_BENCH),
    "memory_starts": (200, {"neutral"}, _DEFAULT_BENCH),
    "jit": (False, {"neutral"}, _DEFAULT_BENCH),
    "certify_seconds": (60.0, {"certify"}, "--certify"),
    "workspace": (None, {"workspace", "certify"}, "its own benchmark or --certify"),
}
#: The benchmarks that run alone, by their flag.
ALONE = ("page", "certify", "cluster", "front", "batch", "fallbacks")
_NAMES = {"neutral": _DEFAULT_BENCH, "workspace": "--workspace CONFIG", "page": "--page MD"}


def _form(value: str) -> str:
    """--form's value, one of FORMS; a removed form is refused with the reason (one line, exit 2)."""
    try:
        check_form(value)
    except ValueError as error:
        raise argparse.ArgumentTypeError(str(error)) from None
    return value


def chosen_benchmark(args) -> set[str]:
    """The benchmark the arguments ask for, by the names OPTIONS knows it by ({"workspace",
    "scaling"} for the scaling study); ConfigError for two at once or an option it does not read.
    Every option left out gets its default."""
    alone = [name for name in ALONE if getattr(args, name)]
    if len(alone) > 1:
        flags = " and ".join(f"--{name}" for name in alone)
        raise ConfigError(
            flags, "", "one benchmark per run (each is its own report for docs/performance.md); run them one by one"
        )
    given = given_options(args, {dest: default for dest, (default, _, _) in OPTIONS.items()})
    main = alone[0] if alone else ("workspace" if args.workspace else "neutral")
    reading = {main} | ({"scaling"} if main == "workspace" and args.scaling else set())
    for dest, (_, readers, works_with) in OPTIONS.items():
        if dest in given and not readers & reading:
            raise refused(dest, _NAMES.get(main, f"--{main}"), works_with)
    return reading


def cmd_bench(args) -> int:
    reading = chosen_benchmark(args)
    if "page" in reading:
        return _cmd_page(args)
    _check_inputs(args, reading)
    if "certify" in reading:
        return _cmd_certify(args)
    if "cluster" in reading:
        return _cmd_cluster(args)
    if "front" in reading:
        return _cmd_front(args)
    if "batch" in reading:
        return _cmd_batch(args)
    if "fallbacks" in reading:
        return _cmd_fallbacks(args)
    if "workspace" in reading:
        return _cmd_workspace(args)
    from ..bench.neutral import benchmark, format_report

    starts = 30 if args.starts is None else args.starts
    report = benchmark(starts, args.seed, args.process_starts, args.parallel_starts, args.memory_starts, args.jit)
    print(format_report(report))
    return _write_json(args, report)


def _check_inputs(args, reading: set[str]) -> None:
    """Before the benchmark runs: its config (a workspace where one is needed, the scaling grids),
    then --json (a folder or a missing one was found only at the end, after minutes)."""
    if "certify" in reading and args.workspace is None:
        if not DEFAULT_CERTIFY_CONFIG.is_file():
            raise ConfigError(
                "--certify",
                "",
                f"no default config at {DEFAULT_CERTIFY_CONFIG} (no source tree); give --workspace CONFIG",
            )
        args.workspace = str(DEFAULT_CERTIFY_CONFIG)
    if args.workspace is not None:
        config = _workspace_config(args.workspace, "--certify" if "certify" in reading else "--workspace")
        if "scaling" in reading:
            _check_scaling_grids(args.workspace, config.workspace, args.scaling_grids)
    if args.json:
        check_output_file(args.json, "--json")


def _write_json(args, report: dict) -> int:
    """The report to --json, when given; the exit status of a benchmark that ran."""
    if args.json:
        Path(args.json).write_text(json.dumps(report, indent=1))
    return EXIT_OK


def _cmd_workspace(args) -> int:
    # a workspace config: the toolbox (exchange method) against the SLSQP baselines, and scaling
    from ..bench.workspace import format_workspace, workspace_benchmark

    report = workspace_benchmark(
        args.workspace, args.starts, args.seed, args.scaling, args.scaling_grids, args.scaling_time_limit, args.form,
        args.repeat,
    )  # fmt: skip
    print(format_workspace(report))
    return _write_json(args, report)


def _cmd_page(args) -> int:
    # no measuring: the page's generated tables rewritten from the reports beside it
    from ..bench.performance_page import update_page

    count = update_page(Path(args.page))
    print(f"{args.page}: {count} tables rendered from the benchmark reports beside it")
    return EXIT_OK


def _workspace_config(path: str, option: str):
    """The RunConfig at `path`, which a benchmark needs with a workspace (ConfigError otherwise)."""
    from ..study.config.run_config import load_config, one_run

    config = one_run(load_config(path), "bench")
    if config.workspace is None:
        raise ConfigError(path, "workspace", f"missing; {option} needs a config with a workspace")
    return config


def _check_scaling_grids(config_path: str, workspace, grids: tuple[int, ...]) -> None:
    """Each grid of --scaling-grids gives at most MAX_SAMPLE_POSES sample poses on the config's
    workspace (what a run of that config would accept)."""
    from ..model.workspace import grid_pose_count
    from ..study.config.workspace_config import MAX_SAMPLE_POSES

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
    return _write_json(args, {"front": entry})


def _cmd_cluster(args) -> int:
    # the sweep on a local Dask cluster against the same sweep serially, alone (it takes minutes)
    from ..bench.cluster import cluster_speedup, format_cluster

    entry = cluster_speedup()
    print(format_cluster(entry))
    return _write_json(args, {"cluster": entry})


def _cmd_certify(args) -> int:
    # proven bounds for the workspace demo's optima, on its box and a six-axis box, at three gaps
    from ..bench.certify import certify_benchmark, format_certify

    report = certify_benchmark(args.workspace, args.certify_seconds, progress=True)
    print(format_certify(report))
    return _write_json(args, report)


def _cmd_batch(args) -> int:
    # the batched API (evaluate_designs, solve_many) against its one-at-a-time loops, alone
    from ..bench.batch import batch_benchmark, format_batch

    report = batch_benchmark()
    print(format_batch(report))
    return _write_json(args, report)


def _cmd_fallbacks(args) -> int:
    # which attempt ended each solve of the benchmark configs, from their starts and wide ones, alone
    from ..bench.fallbacks import CONFIGS, ROOT, WIDE_STARTS, fallbacks, format_fallbacks

    missing = [path for path in CONFIGS if not (ROOT / path).is_file()]
    if missing:
        raise ConfigError("--fallbacks", "", f"no {missing[0]} under {ROOT} (it measures the source tree's configs)")
    report = fallbacks(wide=WIDE_STARTS if args.starts is None else args.starts)
    print(format_fallbacks(report))
    return _write_json(args, report)


def add_parser(commands) -> None:
    # options a benchmark reads have no argparse default (OPTIONS fills them in): one given to a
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
        type=_form,
        metavar="{" + ",".join(FORMS) + "}",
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
    bench_cmd.add_argument(
        "--fallbacks",
        action="store_true",
        help="only: which attempt (form, solver) ended each solve of the benchmark configs, from their "
        "starts and --starts wide ones [20] (docs/formulation.md, 'Fallbacks: measured')",
    )
    bench_cmd.set_defaults(handler=cmd_bench)
