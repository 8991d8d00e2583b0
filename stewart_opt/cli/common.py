"""What every command shares: exit statuses, output that survives a closed pipe, the multistart arguments."""

from __future__ import annotations

import argparse
import math
import os
import re
import sys
from pathlib import Path

from ..model.design import parse_number

#: Exit statuses (README "Exit status"): 0 all solves succeeded; 1 some did not; 2 bad input
#: (config, arguments, a missing optional dependency); 3 no solve succeeded; 4 a file could not
#: be read or written (missing folder, permissions, disk full); 5 another run holds the out
#: directory; 6 the Dask scheduler was lost mid-run (finished solves kept); 7 `evaluate --certify`
#: could not exclude a singular pose (no cond bound); 8 its budget ended short of the gap (the
#: bounds printed hold but are looser); 70 an internal error (a bug: rerun with --debug); 130 interrupted.
EXIT_OK, EXIT_PARTIAL, EXIT_INPUT, EXIT_NONE, EXIT_INTERRUPTED = 0, 1, 2, 3, 130
EXIT_IO, EXIT_BUSY, EXIT_CLUSTER, EXIT_INTERNAL = 4, 5, 6, 70
EXIT_NOT_CERTIFIED, EXIT_CERTIFY_BUDGET = 7, 8


def say(text: str = "") -> None:
    """print() to stdout that ignores a reader who went away (`| head -1`): the command goes on,
    its exit status still tells how the run went."""
    try:
        print(text, flush=True)
    except BrokenPipeError:
        silence_stdout()


def silence_stdout() -> None:
    """Point stdout at /dev/null (after a broken pipe), so that later output and the
    interpreter's final flush are quiet."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
    except (OSError, ValueError):
        pass


#: An integer as a user writes it: int() alone also reads '1_000' as 1000 and non-ASCII digits.
_INTEGER = re.compile(r"[+-]?[0-9]+")


def _plain_int(text: str) -> int | None:
    """The integer `text` writes in plain decimal digits, else None."""
    text = text.strip()
    return int(text) if _INTEGER.fullmatch(text) else None


def positive_int(text: str) -> int:
    """argparse type: an integer >= 1 (a decimal integer as written: no 1_000, no 1e3)."""
    value = _plain_int(text)
    if value is None:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1, got {text[:50]!r}")
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1, got {value}")
    return value


def bounded_int(low: int, high: int):
    """argparse type: an integer in [low, high] (a decimal integer as written: no 1_7, no 1e3)."""

    def parse(text: str) -> int:
        value = _plain_int(text)
        if value is None:
            raise argparse.ArgumentTypeError(f"expected an integer from {low} to {high}, got {text[:50]!r}")
        if not low <= value <= high:
            raise argparse.ArgumentTypeError(f"expected an integer from {low} to {high}, got {value}")
        return value

    return parse


def bounded_float(low: float, high: float):
    """argparse type: a finite number in (low, high], written as a plain decimal (no 0.0_1, no inf;
    1e400, which float() reads as inf, is refused too)."""

    def parse(text: str) -> float:
        expected = f"expected a number in ({low:g}, {high:g}]"
        try:
            value = parse_number(text, "", math.inf)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{expected}, got {text[:50]!r}") from None
        if not (math.isfinite(value) and low < value <= high):
            raise argparse.ArgumentTypeError(f"{expected}, got {text.strip()[:50]}")
        return value

    return parse


def grid_levels(high: int):
    """argparse type: comma-separated grid levels, each an integer from 2 to `high` -> tuple[int, ...]."""

    def parse(text: str) -> tuple[int, ...]:
        levels = tuple(_plain_int(item) for item in text.split(","))
        if not all(level is not None and 2 <= level <= high for level in levels):
            expected = f"expected comma-separated grid levels from 2 to {high}"
            raise argparse.ArgumentTypeError(f"{expected}, got {text[:50]!r}")
        return levels

    return parse


def available_cores() -> int:
    """The cores this process may run on (its CPU affinity), at least 1."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on Linux
        return max(1, os.cpu_count() or 1)


def max_workers() -> int:
    """Most --workers: twice the cores available. More processes only share the cores and
    multiply the memory (64 workers on 2 cores took 5.2 GB)."""
    return 2 * available_cores()


def worker_count(text: str) -> int:
    """argparse type of --workers: 1 to `max_workers()`."""
    return bounded_int(1, max_workers())(text)


def folder_name(text: str) -> str:
    """argparse type of --out: a folder name, not empty (an empty one would mean the default)."""
    if not text.strip():
        raise argparse.ArgumentTypeError("expected a folder name, got an empty one")
    return text


def add_multistart_parser(commands, name: str, description: str) -> argparse.ArgumentParser:
    """A subcommand that runs a config's multistart: CONFIG, --out, --resume, --workers, --quiet."""
    command = commands.add_parser(name, help=description)
    command.add_argument("config", help="YAML config file")
    command.add_argument("--out", type=folder_name, help="output folder [results/<config name>/]")
    command.add_argument(
        "--resume", action="store_true", help="keep the solves already in DIR/runs.jsonl (each checked again)"
    )
    command.add_argument(
        "--force",
        "--force-new",
        dest="force",
        action="store_true",
        help="start over where DIR holds results (with --resume: only another config's); they are moved "
        "to DIR/previous-<UTC time>/, never deleted (else refused)",
    )
    command.add_argument(
        "--retry-failed",
        action="store_true",
        help="resume, and solve again the starts whose solves in DIR/runs.jsonl did not succeed",
    )
    command.add_argument(
        "--workers",
        type=worker_count,
        help="processes, 1 to twice the cores available [all cores from 40 solves on, else 1]",
    )
    command.add_argument("--quiet", action="store_true", help="no progress bar")
    command.add_argument(
        "--scheduler",
        help="run every solve on the Dask cluster at this address (tcp://HOST:PORT, or tls://HOST:PORT: certificates"
        " from Dask's config, docs/sweeps-and-clusters.md)",
    )
    return command


def out_directory(args, config) -> Path:
    """The run's output folder: --out, else results/<config name>."""
    return Path(args.out) if args.out else Path("results") / config.name


def run_config(args, config=None):
    """Load the config (unless given) and run its multistart as the arguments say: (config,
    out_dir, outcome)."""
    from ..study.config.run_config import load_config
    from ..study.execution.multistart import run

    config = load_config(args.config) if config is None else config
    out_dir = out_directory(args, config)
    return config, out_dir, run(config, out_dir, **run_options(args))


def run_options(args) -> dict:
    """multistart.run's options (all but config and out_dir) as the arguments say."""
    return {
        "resume": args.resume or getattr(args, "retry_failed", False),
        "retry_failed": getattr(args, "retry_failed", False),
        "workers": args.workers,
        "progress": not args.quiet,
        "scheduler": getattr(args, "scheduler", None),
        "force": args.force,
    }
