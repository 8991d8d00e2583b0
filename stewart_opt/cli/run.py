"""`stewart-opt run`: solve every cost of a config from every start."""

from __future__ import annotations

import sys

from .common import EXIT_INTERRUPTED, EXIT_NONE, EXIT_OK, EXIT_PARTIAL, add_multistart_parser, run_config, say


def cmd_run(args) -> int:
    from ..report.plot import top_views
    from ..study.summary import format_table, summarise

    config, out_dir, outcome = run_config(args)
    summaries = summarise(outcome.records, list(config.costs))
    say(f"{config.name}: {len(outcome.records)} solves ({resumed_counts(outcome)}) -> {out_dir}")
    say(format_table(summaries))
    best = [s for s in summaries if s.best is not None]
    if best:
        path = out_dir / "best_designs.png"
        try:
            top_views(
                [s.best["design"] for s in best],
                [f"best {s.cost}" for s in best],
                path,
                values=[f"{s.cost} = {s.best['objective']:.6g}" for s in best],
                three_points=config.three_points,
                unit_m=None if config.physics is None else config.physics.unit_m,
            )
        except OSError as error:
            if error.filename is None:  # a write error of the figure names no file
                error.filename = str(path)
            error.add_note(f"finished solves are in {out_dir / 'runs.jsonl'} and {out_dir / 'results.json'}")
            raise
        say(f"top views: {path}")
    if outcome.interrupted:
        print("interrupted: finished solves are saved; rerun with --resume to complete", file=sys.stderr)
        return EXIT_INTERRUPTED
    succeeded = sum(1 for r in outcome.records if r["success"])
    if succeeded == len(outcome.records):
        return EXIT_OK
    return EXIT_PARTIAL if succeeded else EXIT_NONE


def resumed_counts(outcome) -> str:
    """'N resumed', then the resumed successes refuted (solved or certified again) and the lines of
    runs.jsonl skipped, where there are any."""
    parts = [f"{outcome.skipped} resumed"]
    if outcome.refuted:
        parts.append(f"{outcome.refuted} refuted and redone")
    if outcome.invalid:
        parts.append(f"{outcome.invalid} invalid lines skipped")
    return ", ".join(parts)


def add_parser(commands) -> None:
    run_cmd = add_multistart_parser(commands, "run", "solve every cost of a config from every start")
    run_cmd.set_defaults(handler=cmd_run)
