"""`stewart-opt compare`: the distinct optima of every cost and which costs share them.

Reads the solves of the config already in the out directory (runs.jsonl of a run of the same
config, checked by its fingerprint) and solves only what is missing, saying which it does.
"""

from __future__ import annotations

import sys

from .common import (
    EXIT_INTERRUPTED,
    EXIT_NONE,
    EXIT_OK,
    add_multistart_parser,
    bounded_int,
    out_directory,
    say,
)


def cmd_compare(args) -> int:
    from ..report.plot import top_views
    from ..study.analysis.compare import compare, format_comparison
    from ..study.config.run_config import load_config, one_run
    from ..study.execution.multistart import run, tasks
    from ..study.records.run_records import config_fingerprint, read_runs_checked, write_json_atomic

    config = one_run(load_config(args.config), "compare")
    out_dir = out_directory(args, config)
    total = len(tasks(config))
    found, _ = read_runs_checked(out_dir, config_fingerprint(config.to_dict())) if out_dir.is_dir() else ([], 0)
    wanted = {(cost, start.name) for _, cost, start in tasks(config)}
    have = len({(r["cost"], r["start"]) for r in found} & wanted)
    if have == total:
        print(f"compare: reading all {total} solves of {config.name} from {out_dir}", file=sys.stderr)
    elif have:
        print(
            f"compare: {have} of {total} solves found in {out_dir}; solving the other {total - have}", file=sys.stderr
        )
    else:
        print(f"compare: no solves of this config in {out_dir}; solving all {total}", file=sys.stderr)
    outcome = run(
        config,
        out_dir,
        resume=True,
        workers=args.workers,
        progress=not args.quiet,
        scheduler=getattr(args, "scheduler", None),
        force=args.force,
    )
    comparison = compare(outcome.records, list(config.costs))
    write_json_atomic(out_dir / "comparison.json", comparison)
    say(format_comparison(comparison))
    designs, titles, values = [], [], []
    for cost, groups in comparison["groups"].items():
        for index, group in enumerate(groups, 1):
            for member, design in enumerate(group["designs"][: args.family_members], 1):
                designs.append(design)
                family = f", member {member}/{group['distinct_designs']}" if group["distinct_designs"] > 1 else ""
                titles.append(f"{cost} optimum {index}{family}")
                values.append(f"{cost} = {group['value']:.6g} ({group['count']} starts)")
    if designs:
        unit_m = None if config.physics is None else config.physics.unit_m  # axes in mm when known
        path = top_views(
            designs, titles, out_dir / "comparison.png", values=values, three_points=config.three_points, unit_m=unit_m
        )
        say(f"top views: {path}")
    say(f"comparison: {out_dir / 'comparison.json'}")
    if outcome.interrupted:
        return EXIT_INTERRUPTED
    if not any(r["success"] for r in outcome.records):
        print("compare: no solve succeeded, there is nothing to compare", file=sys.stderr)
        return EXIT_NONE
    return EXIT_OK


def add_parser(commands) -> None:
    compare_cmd = add_multistart_parser(commands, "compare", "distinct optima of every cost and which costs share them")
    compare_cmd.add_argument(
        "--family-members", type=bounded_int(1, 100), default=3, help="top views per family of optima [3]"
    )
    compare_cmd.set_defaults(handler=cmd_compare)
