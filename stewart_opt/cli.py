"""The `stewart-opt` command: evaluate a design, run the optimal-design NLPs of a config.

Exit status: 0 success; 1 some solves did not succeed (`run`); 2 bad input (one line on
stderr naming the file, the key and what is expected); 3 no solve succeeded; 130 interrupted
(finished solves are in DIR/runs.jsonl and DIR/results.json).
"""

from __future__ import annotations

import argparse
import json
import sys
import traceback
from pathlib import Path

from .design import DESIGN_NAMES, parse_design
from .errors import ConfigError
from .indices import evaluate_design

EXIT_OK, EXIT_PARTIAL, EXIT_INPUT, EXIT_NONE, EXIT_INTERRUPTED = 0, 1, 2, 3, 130


def _format_indices(design: dict, indices) -> str:
    lines = ["design: " + ", ".join(f"{n}={design[n]:g}" for n in DESIGN_NAMES)]
    if indices.reason:
        lines.append(f"singular: {indices.reason}")

    def number(value):
        return "inf (singular)" if value == float("inf") else ("n/a" if value is None else f"{value:.10g}")

    lines += [
        f"cond(M)        {number(indices.cond_M)}",
        f"cond(J)        {number(indices.cond_J)}   (L = platform circumradius)",
        f"|det M|        {number(indices.det_M)}",
        f"mean sigma(M)  {number(indices.mean_sigma_M)}",
        f"min sigma(M)   {number(indices.min_sigma_M)}",
    ]
    if indices.sigma_M is not None:
        lines.append("sigma(M)       " + " ".join(f"{s:.6g}" for s in indices.sigma_M))
    return "\n".join(lines)


def cmd_evaluate(args) -> int:
    try:
        design = parse_design(args.design)
        indices = evaluate_design(design)
    except ValueError as error:
        raise ConfigError("--design", "", str(error)) from None
    if args.json:
        print(json.dumps({"design": design} | indices.to_json(), indent=1))
    else:
        print(_format_indices(design, indices))
    return EXIT_OK


def cmd_run(args) -> int:
    from .plot import top_views
    from .summary import format_table, summarise

    config, out_dir, outcome = _run_config(args)
    summaries = summarise(outcome.records, list(config.costs))
    print(f"{config.name}: {len(outcome.records)} solves ({outcome.skipped} resumed) -> {out_dir}")
    print(format_table(summaries))
    best = [s for s in summaries if s.best is not None]
    if best:
        path = top_views(
            [s.best["design"] for s in best], [f"best {s.cost}" for s in best], out_dir / "best_designs.png"
        )
        print(f"top views: {path}")
    if outcome.interrupted:
        print("interrupted: finished solves are saved; rerun with --resume to complete", file=sys.stderr)
        return EXIT_INTERRUPTED
    succeeded = sum(1 for r in outcome.records if r["success"])
    if succeeded == len(outcome.records):
        return EXIT_OK
    return EXIT_PARTIAL if succeeded else EXIT_NONE


def cmd_compare(args) -> int:
    from .compare import compare, format_comparison
    from .plot import top_views
    from .records import write_json_atomic

    config, out_dir, outcome = _run_config(args)
    comparison = compare(outcome.records, list(config.costs))
    write_json_atomic(out_dir / "comparison.json", comparison)
    print(format_comparison(comparison))
    designs, titles = [], []
    for cost, groups in comparison["groups"].items():
        for index, group in enumerate(groups, 1):
            for member, design in enumerate(group["designs"][: args.family_members], 1):
                designs.append(design)
                family = f", member {member}/{group['distinct_designs']}" if group["distinct_designs"] > 1 else ""
                titles.append(f"{cost} optimum {index}{family}")
    if designs:
        print(f"top views: {top_views(designs, titles, out_dir / 'comparison.png')}")
    print(f"comparison: {out_dir / 'comparison.json'}")
    return EXIT_INTERRUPTED if outcome.interrupted else EXIT_OK


def cmd_reproduce(args) -> int:
    from .reproduce import reproduce

    path, _ = reproduce(Path(args.out), Path(args.config))
    print(f"report: {path}")
    return EXIT_OK


def cmd_bench(args) -> int:
    from .bench import benchmark, format_report

    report = benchmark(args.starts, args.seed, args.process_starts, args.parallel_starts, args.memory_starts, args.jit)
    print(format_report(report))
    if args.json:
        Path(args.json).write_text(json.dumps(report, indent=1))
    return EXIT_OK


def _multistart_parser(commands, name: str, description: str) -> argparse.ArgumentParser:
    """A subcommand that runs a config's multistart: CONFIG, --out, --resume, --workers, --quiet."""
    command = commands.add_parser(name, help=description)
    command.add_argument("config", help="YAML config file")
    command.add_argument("--out", help="output folder [results/<config name>/]")
    command.add_argument("--resume", action="store_true", help="keep the solves already in DIR/runs.jsonl")
    command.add_argument("--workers", type=int, help="processes [all cores from 40 solves on, else 1]")
    command.add_argument("--quiet", action="store_true", help="no progress bar")
    return command


def _run_config(args):
    """Load the config and run its multistart as the arguments say: (config, out_dir, outcome)."""
    from .config import load_config
    from .multistart import run

    config = load_config(args.config)
    out_dir = Path(args.out) if args.out else Path("results") / config.name
    return config, out_dir, run(config, out_dir, resume=args.resume, workers=args.workers, progress=not args.quiet)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="stewart-opt", description=__doc__.splitlines()[0])
    parser.add_argument("--debug", action="store_true", help="show tracebacks of input errors")
    commands = parser.add_subparsers(dest="command", required=True)

    evaluate = commands.add_parser("evaluate", help="indices of one design at its neutral pose")
    evaluate.add_argument("--design", required=True, help="e.g. a1=3.464,a2=0,b1=1.732,b2=0,zp=1.732")
    evaluate.add_argument("--json", action="store_true", help="print a JSON object")
    evaluate.set_defaults(handler=cmd_evaluate)

    run_cmd = _multistart_parser(commands, "run", "solve every cost of a config from every start")
    run_cmd.set_defaults(handler=cmd_run)

    compare_cmd = _multistart_parser(commands, "compare", "distinct optima of every cost and which costs share them")
    compare_cmd.add_argument("--family-members", type=int, default=3, help="top views per family of optima [3]")
    compare_cmd.set_defaults(handler=cmd_compare)

    reproduce_cmd = commands.add_parser("reproduce", help="regenerate docs/reproduction.md and its figures")
    reproduce_cmd.add_argument("--out", default="docs", help="output folder [docs]")
    reproduce_cmd.add_argument("--config", default="configs/paper_fig4.yaml", help="multistart config [paper_fig4]")
    reproduce_cmd.set_defaults(handler=cmd_reproduce)

    bench_cmd = commands.add_parser("bench", help="speed and robustness against the scipy baseline, in one run")
    bench_cmd.add_argument("--starts", type=int, default=30, help="random starts besides the paper's guesses [30]")
    bench_cmd.add_argument("--seed", type=int, default=0, help="seed of the random starts [0]")
    bench_cmd.add_argument("--json", help="write the whole report to this file")
    bench_cmd.add_argument("--process-starts", type=int, default=30, help="starts of the whole-process timing [30]")
    bench_cmd.add_argument("--parallel-starts", type=int, default=100, help="starts of the parallel timing [100]")
    bench_cmd.add_argument("--memory-starts", type=int, default=200, help="starts of the peak-memory run [200]")
    bench_cmd.add_argument("--jit", action="store_true", help="also time the NLP compiled to C (slow to build)")
    bench_cmd.set_defaults(handler=cmd_bench)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.handler(args)
    except ConfigError as error:
        if args.debug:
            traceback.print_exc()
        print(f"error: {error}", file=sys.stderr)
        return EXIT_INPUT


if __name__ == "__main__":
    sys.exit(main())
