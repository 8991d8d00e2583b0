"""`stewart-opt reproduce`: regenerate docs/reproduction.md and its figures."""

from __future__ import annotations

import sys
import time
from pathlib import Path

from .common import EXIT_OK


def cmd_reproduce(args) -> int:
    from ..report.reproduce import reproduce

    began = time.perf_counter()

    def say(step: str) -> None:  # every step is named as it starts: no long silences
        print(f"reproduce [{time.perf_counter() - began:5.1f} s]: {step}", file=sys.stderr, flush=True)

    path, _ = reproduce(Path(args.out), Path(args.config), say)
    print(f"report: {path}")
    return EXIT_OK


def add_parser(commands) -> None:
    reproduce_cmd = commands.add_parser("reproduce", help="regenerate docs/reproduction.md and its figures")
    reproduce_cmd.add_argument("--out", default="docs", help="output folder [docs]")
    reproduce_cmd.add_argument("--config", default="configs/paper_fig4.yaml", help="multistart config [paper_fig4]")
    reproduce_cmd.set_defaults(handler=cmd_reproduce)
