"""`stewart-opt run`: solve every cost of a config from every start."""

from __future__ import annotations

import sys

from .common import (
    EXIT_INTERRUPTED,
    EXIT_NONE,
    EXIT_OK,
    EXIT_PARTIAL,
    add_multistart_parser,
    out_directory,
    run_config,
    run_options,
    say,
)


def cmd_run(args) -> int:
    from ..report.plot import top_views
    from ..study.analysis.summary import format_table, summarise
    from ..study.config.run_config import load_config

    config = load_config(args.config)
    if config.catalogue:
        return cmd_catalogue(args, config)
    config, out_dir, outcome = run_config(args, config)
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


def cmd_catalogue(args, config) -> int:
    """`run` of a config with an actuators catalogue: one run per actuator, the table, the best."""
    from ..study.execution.catalogue import CATALOGUE_FILE, run_catalogue

    out_dir = out_directory(args, config)
    outcome = run_catalogue(config, out_dir, **run_options(args))
    for row, run in zip(outcome.rows, outcome.outcomes):
        say(f"{row.actuator}: {len(run.records)} solves ({resumed_counts(run)}) -> {run.out_dir}")
    say(catalogue_table(outcome))
    say(f"table: {out_dir / CATALOGUE_FILE}")
    if outcome.interrupted:
        print("interrupted: finished solves are saved; rerun with --resume to complete", file=sys.stderr)
        return EXIT_INTERRUPTED
    return EXIT_OK if outcome.best is not None else EXIT_NONE


def catalogue_table(outcome) -> str:
    """The catalogue's table: per actuator its value of the cost, feasible or not, the limits its
    best design sits on or the one that fails; then the best feasible actuator."""
    rows = [("actuator", outcome.cost, "feasible", "binding limits / failure")]
    for row in outcome.rows:
        value = "-" if row.value is None else f"{row.value:.6g}"
        why = ", ".join(row.binding) or "none" if row.feasible else row.failure or "no success"
        rows.append((row.actuator, value, "yes" if row.feasible else "no", why))
    widths = [max(len(r[i]) for r in rows) for i in range(3)]
    lines = ["  ".join(r[i].ljust(widths[i]) for i in range(3)) + "  " + r[3] for r in rows]
    if outcome.best is None:
        lines.append("no feasible actuator")
    else:
        best = next(r for r in outcome.rows if r.actuator == outcome.best)
        lines.append(f"best feasible actuator: {best.actuator} ({outcome.cost} = {best.value:.6g})")
    return "\n".join(lines)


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
