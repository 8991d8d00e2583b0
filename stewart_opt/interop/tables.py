"""Results as tables: one pandas DataFrame row per solve, flat columns.

pandas is an optional dependency (the `tables` extra); it is imported only when a table is
asked for, so the core run does not need it.
"""

from __future__ import annotations

from pathlib import Path

from ..nlp.solvers import records_frame
from ..study.records.results_file import optional_module, read_records

#: A sweep's table of solves (already flat), read as it is.
SWEEP_SOLVES_FILE = "solves.parquet"


def load_results(directory: str | Path):
    """pandas DataFrame of a results directory, one row per solve, flat columns.

    A run directory (results.json or runs.jsonl): columns cost, start, status, success,
    objective, verified_objective, a1, a2, b1, b2, zp (design, in its unit), cond_M, cond_J,
    det_M, mean_sigma_M, min_sigma_M, singular, iterations, wall_time_s, then every other
    scalar of the records (sigma_M_1..9, start_design.a1.., workspace.* indices, ...).
    A sweep directory (DIR/solves.parquet) is read as written, with the same column names.
    Needs pandas (`pip install -e ".[tables]"`).
    """
    pd = optional_module("pandas", "tables")
    path = Path(directory)
    if path.is_dir() and (path / SWEEP_SOLVES_FILE).is_file():
        return pd.read_parquet(path / SWEEP_SOLVES_FILE)
    _, records = read_records(path)
    return records_frame(records)
