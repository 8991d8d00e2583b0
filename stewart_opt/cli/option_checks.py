"""Checks made before a command computes anything: options given without the mode that reads them,
and output paths that could not be written (a folder where a file is expected, a missing folder).

An option a mode reads is defined with default None, so that one given on the command line can
be told from one left out; `given_options` then fills the defaults in.
"""

from __future__ import annotations

import argparse
import errno
import os
from pathlib import Path

from ..study.errors import ConfigError


def flag(dest: str) -> str:
    """The command-line spelling of an argparse dest: scaling_grids -> --scaling-grids."""
    return "--" + dest.replace("_", "-")


def given_options(args, defaults: dict[str, object]) -> set[str]:
    """The dests of `defaults` given on the command line (parsed to something other than None or
    False); each one left out is set to its default in `args`."""
    given = {dest for dest in defaults if getattr(args, dest) is not None and getattr(args, dest) is not False}
    for dest in defaults.keys() - given:
        setattr(args, dest, defaults[dest])
    return given


def refused(dest: str, running: str, works_with: str) -> ConfigError:
    """The error (exit 2) for option `dest` given to `running`, which does not read it."""
    return ConfigError(flag(dest), "", f"not read by {running}; it works with {works_with}")


def parsed(dest: str, text: str, parse):
    """`parse(text)` (an argparse type function); its refusal as a ConfigError naming the option."""
    try:
        return parse(text)
    except argparse.ArgumentTypeError as error:
        raise ConfigError(flag(dest), "", str(error)) from None


def _refused(error: OSError, note: str) -> OSError:
    error.add_note(note)  # the CLI prints it after the reason (main._io_message)
    return error


def check_output_file(path: str | Path, option: str) -> Path:
    """`path` as a file to write later, checked now: not a folder, in a folder that exists and
    may be written; else the OSError (exit 4) the write would raise at the end, naming `option`."""
    path = Path(path)
    folder = path.parent
    note = f"{option} expects a file to write"
    if path.is_dir():
        raise _refused(IsADirectoryError(errno.EISDIR, "is a folder, expected a file name", str(path)), note)
    if not folder.is_dir():
        raise _refused(FileNotFoundError(errno.ENOENT, "no such folder", str(folder)), note)
    if not os.access(folder, os.W_OK | os.X_OK):
        raise _refused(PermissionError(errno.EACCES, "permission denied", str(folder)), note)
    return path


def check_output_folder(path: str | Path, option: str) -> Path:
    """`path` as a folder to write into later (made if missing), checked now: no file in its place
    or above it, and its nearest existing folder may be written; else the OSError (exit 4)."""
    path = Path(path)
    note = f"{option} expects a folder to write into"
    for part in (path, *path.parents):
        if not part.exists():
            continue
        if not part.is_dir():
            raise _refused(NotADirectoryError(errno.ENOTDIR, "not a directory", str(part)), note)
        if not os.access(part, os.W_OK | os.X_OK):
            raise _refused(PermissionError(errno.EACCES, "permission denied", str(part)), note)
        break
    return path
