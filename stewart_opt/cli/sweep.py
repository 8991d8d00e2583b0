"""`stewart-opt sweep`: a grid of config values, every grid point x cost x start one solve."""

from __future__ import annotations

import sys
from pathlib import Path

from .common import EXIT_INTERRUPTED, EXIT_NONE, EXIT_OK, EXIT_PARTIAL, worker_count


def cmd_sweep(args) -> int:
    from ..report.sweep_figures import sweep_figures
    from ..study.config.sweep_file import load_sweep
    from ..study.execution.sweep import run_sweep
    from ..study.records.sweep_log import SOLVES_LOG
    from ..study.records.sweep_tables import naming_the_file

    sweep = load_sweep(args.sweep)
    out_dir = Path(args.out)
    outcome = run_sweep(
        sweep, out_dir, resume=args.resume, workers=args.workers, scheduler=args.scheduler, progress=not args.quiet
    )
    import pandas as pd

    points = pd.read_parquet(outcome.points_path)
    succeeded = sum(1 for r in outcome.records if r.get("success"))
    print(
        f"{sweep.name}: {len(sweep.points)} grid points, {len(outcome.records)} solves ({outcome.skipped} resumed),"
        f" {succeeded} succeeded -> {out_dir}"
    )
    print(best_table(points, sweep.keys))
    print(f"tables: {outcome.solves_path}, {outcome.points_path}")
    if len(points):
        kept = f"the solves are in {outcome.solves_path.parent / SOLVES_LOG} and the tables written"
        with naming_the_file(None, lambda: kept):
            for path in sweep_figures(sweep, points, out_dir):
                print(f"figure: {path}")
    if outcome.interrupted:
        print("interrupted: finished solves are saved; rerun with --resume to complete", file=sys.stderr)
        return EXIT_INTERRUPTED
    if succeeded == len(outcome.records):
        return EXIT_OK
    return EXIT_PARTIAL if succeeded else EXIT_NONE


#: Rows of the per-point table printed at the end of a sweep (the rest are in points.parquet).
TABLE_ROWS = 40


def best_table(points, keys: list[str], rows: int = TABLE_ROWS) -> str:
    """Each grid point's best verified value per cost, as `run` prints its best per cost."""
    if not len(points):
        return "no grid point has a solve yet"
    columns = ["point", *[k for k in keys if k in points.columns], "cost", "best", "succeeded", "solves", "best_start"]
    shown = points[[c for c in columns if c in points.columns]].head(rows)
    text = shown.to_string(index=False, max_colwidth=28, float_format=lambda v: f"{v:.8g}")
    more = len(points) - len(shown)
    note = f"\n... {more} more rows in points.parquet" if more > 0 else ""
    return f"best per grid point and cost (verified successes only; n/a: none succeeded):\n{text}{note}"


def add_parser(commands) -> None:
    command = commands.add_parser("sweep", help="solve a grid of config values (a parameter sweep)")
    command.add_argument("sweep", help="sweep YAML file: base config, grid of dotted keys, optional front")
    command.add_argument("--out", required=True, help="output folder (solves.parquet, points.parquet, figures)")
    command.add_argument("--resume", action="store_true", help="keep the finished solves of the same sweep in DIR")
    command.add_argument(
        "--workers",
        type=worker_count,
        help="local processes, 1 to twice the cores available [all cores from 40 solves on, else 1]",
    )
    command.add_argument(
        "--scheduler",
        help="run every solve on the Dask cluster at this address (tcp://HOST:PORT, or tls://HOST:PORT: certificates"
        " from Dask's config, docs/sweeps-and-clusters.md)",
    )
    command.add_argument("--quiet", action="store_true", help="no progress bar")
    command.set_defaults(handler=cmd_sweep)
