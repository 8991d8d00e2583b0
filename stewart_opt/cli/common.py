"""What every command shares: exit statuses and the multistart arguments."""

from __future__ import annotations

import argparse
from pathlib import Path

EXIT_OK, EXIT_PARTIAL, EXIT_INPUT, EXIT_NONE, EXIT_INTERRUPTED = 0, 1, 2, 3, 130


def add_multistart_parser(commands, name: str, description: str) -> argparse.ArgumentParser:
    """A subcommand that runs a config's multistart: CONFIG, --out, --resume, --workers, --quiet."""
    command = commands.add_parser(name, help=description)
    command.add_argument("config", help="YAML config file")
    command.add_argument("--out", help="output folder [results/<config name>/]")
    command.add_argument("--resume", action="store_true", help="keep the solves already in DIR/runs.jsonl")
    command.add_argument("--workers", type=int, help="processes [all cores from 40 solves on, else 1]")
    command.add_argument("--quiet", action="store_true", help="no progress bar")
    command.add_argument("--scheduler", help="run every solve on the Dask cluster at this address (tcp://HOST:PORT)")
    return command


def run_config(args):
    """Load the config and run its multistart as the arguments say: (config, out_dir, outcome)."""
    from ..study.config import load_config
    from ..study.multistart import run

    config = load_config(args.config)
    out_dir = Path(args.out) if args.out else Path("results") / config.name
    return config, out_dir, run(
        config,
        out_dir,
        resume=args.resume,
        workers=args.workers,
        progress=not args.quiet,
        scheduler=getattr(args, "scheduler", None),
    )
