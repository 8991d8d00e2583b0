"""`stewart-opt reproduce`: regenerate docs/reproduction.md and its figures, or (`--datasheet CONFIG`)
the data-sheet section docs/datasheet.md and its figure."""

from __future__ import annotations

import sys
import time
from pathlib import Path

from ..model.design import parse_number
from ..study.config.physics_config import MAX_VALUE
from ..study.errors import ConfigError
from .common import EXIT_NONE, EXIT_OK, EXIT_PARTIAL
from .option_checks import check_output_folder, refused

#: The multistart config of the reproduction report when --config is left out.
DEFAULT_CONFIG = "configs/paper_fig4.yaml"


def parse_levels(text: str, option: str) -> list[float | None]:
    """'none,180,165' -> [None, 180.0, 165.0]: each a plain decimal in (0, MAX_VALUE] (a config's
    own limit) or none; ConfigError naming the option otherwise."""
    levels: list[float | None] = []
    for item in text.split(","):
        item = item.strip()
        if item.lower() == "none":
            levels.append(None)
            continue
        try:
            value = parse_number(item, option, MAX_VALUE)
        except ValueError:
            value = float("nan")
        if not value > 0:
            raise ConfigError(
                option, "", f"expected a comma list of numbers in (0, {MAX_VALUE:g}] or none, got {item[:50]!r}"
            )
        levels.append(value)
    return levels


def datasheet_status(points) -> int:
    """0 when every pair of limits has a verified optimum; else 1 (3 when no pair has one), and a
    line on stderr naming the pairs whose rows are n/a."""
    missing = [p for p in points if p.verified == 0]
    if not missing:
        return EXIT_OK
    pairs = "; ".join(
        f"|f_i| <= {_level(p.leg_force_max_N, 'N')}, frequency >= {_level(p.frequency_min_hz, 'Hz')}" for p in missing
    )
    print(
        f"datasheet: {len(missing)} of {len(points)} pairs of limits without a verified optimum (their rows are n/a): "
        f"{pairs}",
        file=sys.stderr,
    )
    return EXIT_NONE if len(missing) == len(points) else EXIT_PARTIAL


def _level(value: float | None, unit: str) -> str:
    return "none" if value is None else f"{value:g} {unit}"


def cmd_reproduce(args) -> int:
    began = time.perf_counter()

    def say(step: str) -> None:  # every step is named as it starts: no long silences
        print(f"reproduce [{time.perf_counter() - began:5.1f} s]: {step}", file=sys.stderr, flush=True)

    # every option checked before anything is solved: a refusal after minutes of solves loses them
    check_output_folder(args.out, "--out")
    if args.datasheet is not None:
        from ..report.datasheet_report import write_section

        if args.config is not None:
            raise refused("config", "--datasheet", "the reproduction report (the data sheet's is --datasheet CONFIG)")
        forces = None if args.force_levels is None else parse_levels(args.force_levels, "--force-levels")
        frequencies = (
            None if args.frequency_levels is None else parse_levels(args.frequency_levels, "--frequency-levels")
        )
        path, points = write_section(Path(args.datasheet), Path(args.out), forces, frequencies, say)
        print(f"section: {path}")
        return datasheet_status(points)
    for dest in ("force_levels", "frequency_levels"):
        if getattr(args, dest) is not None:
            raise refused(dest, "the reproduction report", "--datasheet CONFIG")
    from ..report.reproduce import reproduce

    path, _ = reproduce(Path(args.out), Path(args.config or DEFAULT_CONFIG), say)
    print(f"report: {path}")
    return EXIT_OK


def add_parser(commands) -> None:
    reproduce_cmd = commands.add_parser(
        "reproduce", help="regenerate docs/reproduction.md and its figures (or the data-sheet section)"
    )
    reproduce_cmd.add_argument("--out", default="docs", help="output folder [docs]")
    reproduce_cmd.add_argument(
        "--config", help=f"multistart config of the reproduction report (not with --datasheet) [{DEFAULT_CONFIG}]"
    )
    reproduce_cmd.add_argument(
        "--datasheet",
        metavar="CONFIG",
        help="instead: OUT/datasheet.md, the cond(M) optimum of CONFIG (with physics) as its force and frequency "
        "limits tighten, and its figure",
    )
    reproduce_cmd.add_argument(
        "--force-levels",
        help="with --datasheet: leg-force limits, N, each in (0, 1e12] or none, e.g. none,180,165 "
        "[none, 1, 0.92 x CONFIG's]",
    )
    reproduce_cmd.add_argument(
        "--frequency-levels",
        help="with --datasheet: first-frequency limits, Hz, each in (0, 1e12] or none, e.g. none,110,118 "
        "[none, 1, 1.07 x CONFIG's]",
    )
    reproduce_cmd.set_defaults(handler=cmd_reproduce)
