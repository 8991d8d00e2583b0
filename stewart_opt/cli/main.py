"""The `stewart-opt` command: evaluate a design, run the optimal-design NLPs of a config.

Exit status: 0 success; 1 some solves did not succeed (`run`); 2 bad input (one line on
stderr naming the file, the key and what is expected, or the missing optional dependency);
3 no solve succeeded; 4 a file could not be read or written; 5 another run holds the out
directory; 6 the Dask scheduler was lost mid-run; 70 internal error; 130 interrupted
(finished solves are in DIR/runs.jsonl and DIR/results.json, or DIR/solves.jsonl of a sweep).
Every error is one line on stderr; --debug (anywhere) adds the traceback.
"""

from __future__ import annotations

import argparse
import errno
import sys
import traceback

from ..study.errors import ConfigError
from ..study.execution.backends import ClusterLost
from ..study.records.run_records import DirectoryBusy
from . import bench, compare, datasheet, evaluate, export, reproduce, run, sweep, view
from .common import (
    EXIT_BUSY,
    EXIT_CLUSTER,
    EXIT_INPUT,
    EXIT_INTERNAL,
    EXIT_INTERRUPTED,
    EXIT_IO,
    EXIT_OK,
    silence_stdout,
)

# One module per command, each registering its own subparser: a new command is a new module here.
COMMANDS = (evaluate, run, compare, reproduce, bench, sweep, view, export, datasheet)


#: Optional dependencies by module: the extra that installs them.
EXTRAS = {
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


#: After a full disk, where each command's finished work is (None: the command keeps none).
KEPT_ON_ENOSPC = {
    "run": "finished solves are in the out folder's runs.jsonl",
    "reproduce": "finished solves are in the out folder's runs.jsonl",
    "sweep": "finished solves are in DIR/solves.jsonl",
    "view": "a previous file of that name is unchanged",
    "export": "a previous file of that name is unchanged",
}


def _io_message(error: OSError, command: str | None = None) -> str:
    where = f"{error.filename}: " if error.filename else ""
    notes = getattr(error, "__notes__", None)
    if error.errno == errno.ENOSPC:
        # the command's own note first (a sweep names its file), else where this command keeps its work
        kept = notes[0] if notes else KEPT_ON_ENOSPC.get(command or "")
        return f"{where}no space left on the device" + (f"; {kept}" if kept else "")
    if notes:
        return f"{where}{error.strerror or error}; {notes[0]}"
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
    args = None
    try:
        args = parser.parse_args(argv)
        return args.handler(args)
    except (Exception, KeyboardInterrupt) as error:
        caught = error
        status, message = _classify(error, getattr(args, "command", None))
    if status is None:
        return EXIT_OK
    if debug:
        traceback.print_exception(caught)
    print(f"error: {message}", file=sys.stderr)
    return status


def _classify(error: BaseException, command: str | None = None) -> tuple[int | None, str]:
    """(exit status, one-line message) of an error in `command`; status None: nothing to report."""
    try:
        raise error
    except ConfigError as error:
        status, message = EXIT_INPUT, str(error)
    except DirectoryBusy as error:
        status, message = EXIT_BUSY, f"{error}; wait for it to finish or choose another --out"
    except ClusterLost as error:
        status, message = EXIT_CLUSTER, str(error)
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
        status, message = EXIT_IO, _io_message(error, command)
    except KeyboardInterrupt:
        status, message = EXIT_INTERRUPTED, "interrupted"
    except Exception as error:
        status, message = EXIT_INTERNAL, _internal(error)
    return status, message


if __name__ == "__main__":
    sys.exit(main())
