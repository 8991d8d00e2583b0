"""Results as tables: one pandas DataFrame row per solve, flat columns.

pandas is an optional dependency (the `tables` extra); it is imported only when a table is
asked for, so the core run does not need it.
"""

from __future__ import annotations

from pathlib import Path

from ..model.design import DESIGN_NAMES
from ..study.results_file import optional_module, read_records

#: A sweep's table of solves (already flat), read as it is.
SWEEP_SOLVES_FILE = "solves.parquet"

#: The leading columns, in this order; every other scalar of a record follows.
LEADING_COLUMNS = (
    "cost",
    "start",
    "status",
    "success",
    "objective",
    "verified_objective",
    *DESIGN_NAMES,
    "cond_M",
    "cond_J",
    "det_M",
    "mean_sigma_M",
    "min_sigma_M",
    "singular",
    "iterations",
    "wall_time_s",
)


def records_frame(records: list[dict]):
    """DataFrame (one row per record) of results.json records; see `load_results` for the columns."""
    pd = optional_module("pandas", "tables")
    rows = []
    for record in records:
        row = {key: value for key, value in record.items() if key not in ("design", "sigma_M", "workspace")}
        row.update(record.get("design") or {})
        # A neutral-pose record is verified by SVD at its one pose: its verified value is its objective.
        row.setdefault("verified_objective", record.get("objective"))
        for index, sigma in enumerate(record.get("sigma_M") or [], 1):
            row[f"sigma_M_{index}"] = sigma
        workspace = record.get("workspace")
        if isinstance(workspace, dict):
            row.update({f"workspace.{key}": value for key, value in workspace.items()})
        rows.append(row)
    frame = pd.json_normalize(rows, sep=".") if rows else pd.DataFrame(columns=list(LEADING_COLUMNS))
    # Flat means scalars only: per-pose arrays stay in results.json.
    listed = [c for c in frame.columns if frame[c].map(lambda v: isinstance(v, list | tuple)).any()]
    frame = frame.drop(columns=listed)
    leading = [c for c in LEADING_COLUMNS if c in frame.columns]
    return frame[leading + [c for c in frame.columns if c not in leading]]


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
