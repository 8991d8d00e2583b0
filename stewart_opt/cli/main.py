"""The `stewart-opt` command: evaluate a design, run the optimal-design NLPs of a config.

Exit status: 0 success; 1 some solves did not succeed (`run`); 2 bad input (one line on
stderr naming the file, the key and what is expected, or the missing optional dependency);
3 no solve succeeded; 4 a file could not be read or written; 5 another run holds the out
directory; 70 internal error; 130 interrupted (finished solves are in DIR/runs.jsonl and
DIR/results.json). Every error is one line on stderr; --debug (anywhere) adds the traceback.
"""

from __future__ import annotations

import argparse
import errno
import sys
import traceback

from ..study.errors import ConfigError
from ..study.records import DirectoryBusy
from . import bench, compare, evaluate, export, reproduce, run, sweep, view
from .common import EXIT_BUSY, EXIT_INPUT, EXIT_INTERNAL, EXIT_INTERRUPTED, EXIT_IO, EXIT_OK, silence_stdout

# One module per command, each registering its own subparser: a new command is a new module here.
COMMANDS = (evaluate, run, compare, reproduce, bench, sweep, view, export)


#: Optional dependencies by module: the extra that installs them.
EXTRAS = {
    "scipy": "bench",
    "pymoo": "bench",
    "pandas": "tables",
    "pyarrow": "tables",
    "dask": "cluster",
    "distributed": "cluster",
    "plotly": "view",
    "mujoco": "sim",
    "flint": "certify",
}


class _Parser(argparse.ArgumentParser):
    """Argument errors as one line (no usage block), exit status 2."""

    def error(self, message):
        self.exit(EXIT_INPUT, f"error: {self.prog}: {message[:300]} (see {self.prog.split()[0]} --help)\n")


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("stewart_opt")
    except PackageNotFoundError:
        return "unknown (not installed)"


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="stewart-opt", description=__doc__.splitlines()[0])
    parser.add_argument("--debug", action="store_true", help="show tracebacks of errors (anywhere on the line)")
    parser.add_argument("--version", action="version", version=f"stewart-opt {_version()}")
    commands = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    for command in COMMANDS:
        command.add_parser(commands)
    return parser


def _io_message(error: OSError) -> str:
    where = f"{error.filename}: " if error.filename else ""
    if error.errno == errno.ENOSPC:
        return f"{where}no space left on the device; finished solves are in runs.jsonl"
    return f"{where}{error.strerror or error}"


def _internal(error: Exception) -> str:
    text = str(error).splitlines()[0][:200] if str(error) else ""
    return f"internal error {type(error).__name__}: {text} (rerun with --debug for the traceback)"


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    # --debug is accepted anywhere on the line, before or after the subcommand
    debug = "--debug" in argv
    argv = [a for a in argv if a != "--debug"]
    parser = build_parser()
    caught: BaseException | None = None
    try:
        args = parser.parse_args(argv)
        return args.handler(args)
    except (Exception, KeyboardInterrupt) as error:
        caught = error
        status, message = _classify(error)
    if status is None:
        return EXIT_OK
    if debug:
        traceback.print_exception(caught)
    print(f"error: {message}", file=sys.stderr)
    return status


def _classify(error: BaseException) -> tuple[int | None, str]:
    """(exit status, one-line message) of an error; status None: nothing to report."""
    try:
        raise error
    except ConfigError as error:
        status, message = EXIT_INPUT, str(error)
    except DirectoryBusy as error:
        status, message = EXIT_BUSY, f"{error}; wait for it to finish or choose another --out"
    except ModuleNotFoundError as error:
        root = (error.name or "").split(".")[0]
        if root in EXTRAS:
            status = EXIT_INPUT
            message = f'this command needs {root}, which is not installed: pip install -e ".[{EXTRAS[root]}]"'
        else:
            status, message = EXIT_INTERNAL, _internal(error)
    except BrokenPipeError:
        silence_stdout()  # the reader went away (`| head`): nothing more to say
        status, message = None, ""
    except OSError as error:
        status, message = EXIT_IO, _io_message(error)
    except KeyboardInterrupt:
        status, message = EXIT_INTERRUPTED, "interrupted"
    except Exception as error:
        status, message = EXIT_INTERNAL, _internal(error)
    return status, message


if __name__ == "__main__":
    sys.exit(main())
