"""A sweep's tables: DIR/solves.parquet (one row per solve) and DIR/points.parquet (one row per
grid point and cost: the best verified value and its design), written from its solve records, and
the non-dominated points of two of their columns (the front).
"""

from __future__ import annotations

import contextlib
import errno
import json
import math
import os
from collections.abc import Callable
from pathlib import Path

import numpy as np

from ...model.design import DESIGN_NAMES
from ..config.sweep_file import Sweep
from .sweep_log import solve_key

SOLVES_TABLE, POINTS_TABLE = "solves.parquet", "points.parquet"


def _column_value(value):
    """A grid value as a table cell: scalars as they are, lists and mappings as their JSON text."""
    return value if isinstance(value, (int, float, str, bool)) or value is None else json.dumps(value)


def _sense(cost: str) -> str:
    from ...nlp.costs import COSTS, WORKSPACE_COSTS

    if cost in COSTS:
        return "min" if COSTS[cost].sense == "minimise" else "max"
    return WORKSPACE_COSTS[cost]


def _verified(record: dict):
    verified = record.get("verified_objective")
    return record.get("objective") if verified is None else verified


def solves_frame(sweep: Sweep, records: list[dict]):
    """pandas DataFrame, one row per solve in task order: point, the grid columns, cost, start,
    status, success, objective, verified_objective, a1..zp (design), wall_time_s, then the
    other scalars of the record and, for workspace costs, workspace.* (its indices at the design:
    workspace.worst_cond_M, workspace.max_stroke_ratio, ...)."""
    import pandas as pd

    order = {(p, c, s.name): i for i, (p, c, s) in enumerate(sweep.tasks())}
    rows = []
    for record in sorted(records, key=lambda r: order.get(solve_key(r), len(order))):
        row = {"point": record["point"]}
        row.update({key: _column_value(value) for key, value in record["grid"].items()})
        row.update(
            {
                "cost": record["cost"],
                "start": record["start"],
                "status": record.get("status"),
                "success": bool(record.get("success")),
                "objective": record.get("objective"),
                "verified_objective": _verified(record),
            }
        )
        row.update({name: (record.get("design") or {}).get(name) for name in DESIGN_NAMES})
        row["wall_time_s"] = record.get("wall_time_s")
        for key, value in record.items():
            if key not in row and key not in ("grid", "fingerprint") and isinstance(value, (int, float, str, bool)):
                row[key] = value
        # a workspace solve's indices at its design (worst_cond_M, max_stroke_ratio, ...)
        for key, value in (record.get("workspace") or {}).items():
            if isinstance(value, (int, float, str, bool)):
                row[f"workspace.{key}"] = value
        rows.append(row)
    columns = ["point", *sweep.keys, "cost", "start", "status", "success", "objective", "verified_objective"]
    frame = pd.DataFrame(rows) if rows else pd.DataFrame(columns=[*columns, *DESIGN_NAMES, "wall_time_s"])
    for name in ("objective", "verified_objective", *DESIGN_NAMES, "wall_time_s"):
        frame[name] = pd.to_numeric(frame[name], errors="coerce").astype(float)
    return frame


def points_frame(sweep: Sweep, solves):
    """pandas DataFrame, one row per grid point and cost: point, the grid columns, cost, sense,
    solves, succeeded, best (the best verified value over the successful solves, NaN if none),
    best_start, and the best solve's design a1..zp and other numeric columns.

    Grouped, not filtered per point: time and memory grow with points + solves (a 20,000-point
    grid took a minute per write when each point scanned every solve)."""
    import pandas as pd

    numeric = [c for c in solves.columns if c not in ("point", "success") and pd.api.types.is_numeric_dtype(solves[c])]
    numeric = [c for c in numeric if c not in sweep.keys and c != "verified_objective"]
    senses: dict[str, str] = {}
    rows = []
    for point in sweep.points:
        grid = {k: _column_value(v) for k, v in point.values.items()}
        for cost in point.config.costs:
            sense = senses.setdefault(cost, _sense(cost))
            rows.append({"point": point.index, **grid, "cost": cost, "sense": sense})
    frame = pd.DataFrame(rows)
    if not len(solves):
        return frame.assign(solves=0, succeeded=0, best=math.nan, best_start=None)
    keys = ["point", "cost"]
    success = solves["success"].astype(bool)
    counts = pd.DataFrame(
        {"solves": solves.groupby(keys).size(), "succeeded": success.groupby([solves["point"], solves["cost"]]).sum()}
    ).reset_index()
    good = solves[success & solves["verified_objective"].notna()]
    picks = []
    for sense, part in good.groupby(good["cost"].map(lambda c: senses.get(c) or _sense(c))):
        values = part.groupby(keys, sort=False)["verified_objective"]
        # the first best solve of each point and cost, in task order (as idxmin/idxmax give)
        picks.append(part.loc[values.idxmin() if sense == "min" else values.idxmax()])
    best_columns = ["best", "best_start", *numeric]
    if picks:
        best = pd.concat(picks)[[*keys, "verified_objective", "start", *numeric]]
        best = best.rename(columns={"verified_objective": "best", "start": "best_start"})
    else:
        best = pd.DataFrame(columns=[*keys, *best_columns])
    frame = frame.merge(counts, on=keys, how="left").merge(best, on=keys, how="left")
    frame["solves"] = frame["solves"].fillna(0).astype(int)
    frame["succeeded"] = frame["succeeded"].fillna(0).astype(int)
    frame["best"] = frame["best"].astype(float)
    return frame


def non_dominated(values, senses) -> np.ndarray:
    """Mask (n,) of the rows of `values` (n, k) that no other row dominates; senses: k of min/max.

    A row dominates another when it is at least as good in every column and better in one.
    NaN rows are never on the front.
    """
    values = np.asarray(values, dtype=float)
    signs = np.array([1.0 if s == "min" else -1.0 for s in senses])
    costs = values * signs
    finite = np.all(np.isfinite(costs), axis=1)
    mask = finite.copy()
    for i in np.flatnonzero(finite):
        others = costs[finite]
        dominated = np.all(others <= costs[i], axis=1) & np.any(others < costs[i], axis=1)
        mask[i] = not dominated.any()
    return mask


@contextlib.contextmanager
def naming_the_file(path: Path | None, kept: Callable[[], str] | None = None):
    """An OSError in the block names `path` when it names no file (a failed write() does not),
    reads as ENOSPC when its text says so (pyarrow's errors), and carries a note saying where
    the finished solves are (`kept()`)."""
    try:
        yield
    except OSError as error:
        code = error.errno or (errno.ENOSPC if "No space left" in str(error) else None)
        if (error.filename is None and path is not None) or code != error.errno:
            named = OSError(code, error.strerror or str(error), str(path) if path else error.filename)
            named.__notes__ = list(getattr(error, "__notes__", []))
            error = named
        if kept is not None and not getattr(error, "__notes__", None):
            error.add_note(kept())
        raise error from None


def write_tables(sweep: Sweep, records: list[dict], out_dir: Path) -> tuple[Path, Path]:
    """Write DIR/solves.parquet and DIR/points.parquet (each atomically); their paths."""
    solves = solves_frame(sweep, records)
    points = points_frame(sweep, solves)
    paths = []
    for frame, name in ((solves, SOLVES_TABLE), (points, POINTS_TABLE)):
        path = Path(out_dir) / name
        temporary = path.with_name(f".{name}.tmp")
        with naming_the_file(path):
            try:
                frame.to_parquet(temporary, index=False)
                os.replace(temporary, path)
            except BaseException:
                with contextlib.suppress(OSError):
                    temporary.unlink()  # a torn temporary file is no table
                raise
        paths.append(path)
    return paths[0], paths[1]
