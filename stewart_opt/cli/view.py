"""`stewart-opt view`: an interactive 3-D view (one self-contained HTML file) of designs."""

from __future__ import annotations

import sys
from pathlib import Path

from ..model.design import parse_design
from ..study.errors import ConfigError
from ..study.records.results_file import MissingExtra
from .common import EXIT_INPUT, EXIT_OK


def cmd_view(args) -> int:
    from ..interop.view import view, write_view

    if (args.directory is None) == (not args.design):
        raise ConfigError("view", "", "give a results directory DIR or --design (not both)")
    if args.workspace and not args.design:
        raise ConfigError("--workspace", "", "goes with --design (a run's view takes the run's workspace)")
    if args.directory is not None and not Path(args.directory).is_dir():
        raise ConfigError(args.directory, "", "expected a results directory (holding results.json)")
    out = Path(args.out) if args.out else (Path(args.directory) / "view.html" if args.directory else None)
    if out is None:
        raise ConfigError("--out", "", "expected the HTML file to write (e.g. --out view.html)")
    try:
        if args.design:
            designs = []
            for text in args.design:
                try:
                    designs.append(parse_design(text))
                except ValueError as error:
                    raise ConfigError("--design", "", str(error)) from None
            workspace, three_points = None, None
            if args.workspace:
                from ..study.config.architecture_file import load_workspace_file

                spec = load_workspace_file(args.workspace)
                workspace, three_points = spec.workspace, spec.three_points
            try:
                figure = view(designs=designs, workspace=workspace, three_points=three_points)
            except ValueError as error:
                raise ConfigError("--design", "", str(error)) from None
        else:
            try:
                figure = view(args.directory, cost=args.cost)
            except ValueError as error:
                # messages of the run's own files already start with their path
                source = "" if str(error).startswith(args.directory) else args.directory
                raise ConfigError(source, "--cost" if args.cost else "", str(error)) from None
    except MissingExtra as error:
        print(f"error: {error}", file=sys.stderr)
        return EXIT_INPUT
    print(f"view: {write_view(figure, out)}")
    return EXIT_OK


def add_parser(commands) -> None:
    command = commands.add_parser("view", help="interactive 3-D view of designs as one self-contained HTML file")
    command.add_argument("directory", nargs="?", help="results directory: the verified best design of each cost")
    command.add_argument("--design", action="append", help="a design instead (repeat for several): a1=..,a2=..,...")
    command.add_argument("--workspace", metavar="CONFIG", help="with --design: a slider through CONFIG's workspace")
    command.add_argument("--cost", help="only this cost's best design (with DIR)")
    command.add_argument("--out", help="HTML file to write [DIR/view.html]")
    command.set_defaults(handler=cmd_view)
