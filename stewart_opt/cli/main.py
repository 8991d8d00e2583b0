"""The `stewart-opt` command: evaluate a design, run the optimal-design NLPs of a config.

Exit status: 0 success; 1 some solves did not succeed (`run`); 2 bad input (one line on
stderr naming the file, the key and what is expected); 3 no solve succeeded; 130 interrupted
(finished solves are in DIR/runs.jsonl and DIR/results.json).
"""

from __future__ import annotations

import argparse
import sys
import traceback

from ..study.errors import ConfigError
from . import bench, compare, evaluate, export, reproduce, run, sweep, view
from .common import EXIT_INPUT

# One module per command, each registering its own subparser: a new command is a new module here.
COMMANDS = (evaluate, run, compare, reproduce, bench, sweep, view, export)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="stewart-opt", description=__doc__.splitlines()[0])
    parser.add_argument("--debug", action="store_true", help="show tracebacks of input errors")
    commands = parser.add_subparsers(dest="command", required=True)
    for command in COMMANDS:
        command.add_parser(commands)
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
