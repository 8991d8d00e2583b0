"""`stewart-opt run`: solve every cost of a config from every start."""

from __future__ import annotations

import sys

from .common import EXIT_INTERRUPTED, EXIT_NONE, EXIT_OK, EXIT_PARTIAL, add_multistart_parser, run_config, say


def cmd_run(args) -> int:
    from ..report.plot import top_views
    from ..study.summary import format_table, summarise

    config, out_dir, outcome = run_config(args)
    summaries = summarise(outcome.records, list(config.costs))
    say(f"{config.name}: {len(outcome.records)} solves ({outcome.skipped} resumed) -> {out_dir}")
    say(format_table(summaries))
    best = [s for s in summaries if s.best is not None]
    if best:
        path = top_views(
            [s.best["design"] for s in best],
            [f"best {s.cost}" for s in best],
            out_dir / "best_designs.png",
            values=[f"{s.cost} = {s.best['objective']:.6g}" for s in best],
            three_points=config.three_points,
        )
        say(f"top views: {path}")
    if outcome.interrupted:
        print("interrupted: finished solves are saved; rerun with --resume to complete", file=sys.stderr)
        return EXIT_INTERRUPTED
    succeeded = sum(1 for r in outcome.records if r["success"])
    if succeeded == len(outcome.records):
        return EXIT_OK
    return EXIT_PARTIAL if succeeded else EXIT_NONE


def add_parser(commands) -> None:
    run_cmd = add_multistart_parser(commands, "run", "solve every cost of a config from every start")
    run_cmd.set_defaults(handler=cmd_run)
