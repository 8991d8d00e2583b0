"""`stewart-opt reproduce`: regenerate docs/reproduction.md and its figures, or (`--datasheet CONFIG`)
the data-sheet section docs/datasheet.md and its figure."""

from __future__ import annotations

import sys
import time
from pathlib import Path

from ..study.errors import ConfigError
from .common import EXIT_OK


def parse_levels(text: str, option: str) -> list[float | None]:
    """'none,180,165' -> [None, 180.0, 165.0]; ConfigError naming the option otherwise."""
    levels: list[float | None] = []
    for item in text.split(","):
        item = item.strip()
        if item.lower() == "none":
            levels.append(None)
            continue
        try:
            value = float(item)
        except ValueError:
            value = float("nan")
        if not value > 0 or value == float("inf"):
            raise ConfigError(option, "", f"expected a comma list of positive numbers or none, got {item!r}")
        levels.append(value)
    return levels


def cmd_reproduce(args) -> int:
    began = time.perf_counter()

    def say(step: str) -> None:  # every step is named as it starts: no long silences
        print(f"reproduce [{time.perf_counter() - began:5.1f} s]: {step}", file=sys.stderr, flush=True)

    if args.datasheet is not None:
        from ..report.datasheet_report import write_section

        forces = None if args.force_levels is None else parse_levels(args.force_levels, "--force-levels")
        frequencies = (
            None if args.frequency_levels is None else parse_levels(args.frequency_levels, "--frequency-levels")
        )
        path, _ = write_section(Path(args.datasheet), Path(args.out), forces, frequencies, say)
        print(f"section: {path}")
        return EXIT_OK
    if args.force_levels is not None or args.frequency_levels is not None:
        option = "--force-levels" if args.force_levels is not None else "--frequency-levels"
        raise ConfigError(option, "", "works with --datasheet CONFIG only")
    from ..report.reproduce import reproduce

    path, _ = reproduce(Path(args.out), Path(args.config), say)
    print(f"report: {path}")
    return EXIT_OK


def add_parser(commands) -> None:
    reproduce_cmd = commands.add_parser(
        "reproduce", help="regenerate docs/reproduction.md and its figures (or the data-sheet section)"
    )
    reproduce_cmd.add_argument("--out", default="docs", help="output folder [docs]")
    reproduce_cmd.add_argument("--config", default="configs/paper_fig4.yaml", help="multistart config [paper_fig4]")
    reproduce_cmd.add_argument(
        "--datasheet",
        metavar="CONFIG",
        help="instead: OUT/datasheet.md, the cond(M) optimum of CONFIG (with physics) as its force and frequency "
        "limits tighten, and its figure",
    )
    reproduce_cmd.add_argument(
        "--force-levels", help="with --datasheet: leg-force limits, N, e.g. none,180,165 [none, 1, 0.92 x CONFIG's]"
    )
    reproduce_cmd.add_argument(
        "--frequency-levels",
        help="with --datasheet: first-frequency limits, Hz, e.g. none,110,118 [none, 1, 1.07 x CONFIG's]",
    )
    reproduce_cmd.set_defaults(handler=cmd_reproduce)
