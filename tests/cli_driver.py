"""Run `stewart-opt` commands in a subprocess: several commands through the CLI's entry point in
one interpreter (it starts once), each with its own stdout, stderr and exit status."""

from __future__ import annotations

import json
import os
import subprocess
import sys

_DRIVER = """
import contextlib, io, json, sys
from stewart_opt.cli.main import main
done = []
for argv in json.loads(sys.stdin.read()):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            status = main(argv)
        except SystemExit as stop:  # argparse's errors and --help end the interpreter this way
            status = stop.code
    done.append([status, out.getvalue(), err.getvalue()])
sys.__stdout__.write(json.dumps(done))
"""


def cli_many(commands: list[list[str]], timeout: float = 300) -> list[tuple[int, str, str]]:
    """[(exit status, stdout, stderr)] of each command (a list of arguments), in order."""
    env = dict(os.environ, PYTHONDONTWRITEBYTECODE="1")
    finished = subprocess.run(
        [sys.executable, "-c", _DRIVER],
        input=json.dumps(commands),
        capture_output=True,
        text=True,
        timeout=timeout,
        env=env,
    )
    assert finished.returncode == 0, finished.stderr[-2000:]
    return [tuple(entry) for entry in json.loads(finished.stdout)]


def cli(*args: str) -> tuple[int, str, str]:
    """(exit status, stdout, stderr) of one command."""
    return cli_many([list(args)])[0]
