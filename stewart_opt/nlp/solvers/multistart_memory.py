"""Many starts of one solver in memory: `solve_many` and its list of results with `to_frame()`.

Workers are processes forked from the caller, each solving on its own copy of the solver
(threads gain nothing: CasADi holds the GIL while IPOPT iterates, and one solver's solves run
one at a time). Each start's result is the one a serial `solve` gives: a solve depends only on
its problem and start. Where processes cannot be forked, the starts are solved serially.
"""

from __future__ import annotations

import math
import multiprocessing
from collections.abc import Callable, Mapping
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from ...model.design import DESIGN_NAMES
from ...model.indices import SCALAR_INDEX_NAMES

#: The leading columns of a results table (`SolveResults.to_frame()`, `load_results`), in this order;
#: every other scalar of a record follows.
LEADING_COLUMNS = (
    "cost",
    "start",
    "status",
    "success",
    "objective",
    "verified_objective",
    *DESIGN_NAMES,
    *SCALAR_INDEX_NAMES,
    "iterations",
    "wall_time_s",
)


def records_frame(records: list[dict]):
    """pandas DataFrame of results.json records, one row per record, flat columns: the design
    as a1..zp, sigma_M as sigma_M_1..9, the workspace summary as workspace.<key>, nested
    mappings as <key>.<name>; per-pose lists are left out. Needs pandas (the `tables` extra)."""
    try:
        import pandas as pd
    except ImportError:
        raise ImportError('a results table needs pandas: pip install -e ".[tables]"') from None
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


class SolveResults(list):
    """The results of `solve_many`, one per start in the starts' order (a list)."""

    def to_frame(self):
        """pandas DataFrame, one row per start, the columns of `load_results` (flat: a1..zp,
        sigma_M_1..9, workspace.<index>, ...). Needs pandas (the `tables` extra)."""
        return records_frame([result.to_json() for result in self])

    @property
    def successes(self) -> list:
        """The verified successes, in the starts' order."""
        return [result for result in self if result.success]

    def best(self, sense: str | None = None):
        """The verified success of least (sense 'minimise') or greatest ('maximise') objective, or
        None; sense defaults to the cost's own (cond minimised, sigma_min maximised, ...)."""
        good = [r for r in self.successes if r.objective is not None and math.isfinite(r.objective)]
        if sense is None and good:
            from ..costs.workspace_costs import lookup_cost  # here: the cost registries import the solvers' modules

            sense = lookup_cost(good[0].cost).sense
        if sense not in ("minimise", "maximise", None):
            raise ValueError(f"sense must be 'minimise' or 'maximise', got {sense!r}")
        if not good:
            return None
        return (min if sense == "minimise" else max)(good, key=lambda r: r.objective)

    def __repr__(self) -> str:
        costs = sorted({r.cost for r in self})
        return f"SolveResults({len(self)} starts, {len(self.successes)} verified successes, costs {', '.join(costs)})"


def random_starts(count: int, seed, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """`count` starts (count, 5) uniform in [lower, upper] per design variable (finite bounds)."""
    if isinstance(count, bool) or not isinstance(count, int | np.integer) or count < 1:
        raise ValueError(f"the number of starts must be an integer >= 1, got {count!r}")
    return np.random.default_rng(seed).uniform(lower, upper, size=(int(count), len(DESIGN_NAMES)))


def start_rows(starts, seed, lower: np.ndarray, upper: np.ndarray) -> list:
    """The starts of `solve_many` as a list: an integer n gives n random starts (seeded) within
    the bounds; a 2-D array (N, 5), a list of designs (sequences, mappings, results) or a
    DataFrame with columns a1..zp is taken row by row."""
    if isinstance(starts, int | np.integer) and not isinstance(starts, bool):
        return list(random_starts(int(starts), seed, lower, upper))
    columns = getattr(starts, "columns", None)
    if columns is not None:
        missing = [name for name in DESIGN_NAMES if name not in columns]
        if missing:
            raise ValueError(f"starts table lacks the columns {', '.join(missing)}; it needs {', '.join(DESIGN_NAMES)}")
        return list(starts[list(DESIGN_NAMES)].to_numpy(dtype=float))
    if isinstance(starts, Mapping | str | bytes) or hasattr(starts, "design"):
        raise TypeError("starts must be a number of starts, an array (N, 5) or a list of designs; for one use solve()")
    rows = list(starts)
    if not rows:
        raise ValueError("starts is empty: give at least one start or a number of random starts")
    return rows


def bounds_of(variables: Mapping, scale: float) -> tuple[np.ndarray, np.ndarray]:
    """(lower, upper) (5,) of random starts: each variable's bounds, an infinite upper bound
    replaced by `scale` times 2 (the NLP's reference length)."""
    lower = np.array([variables[name].lower for name in DESIGN_NAMES], dtype=float)
    upper = np.array([variables[name].upper for name in DESIGN_NAMES], dtype=float)
    upper = np.where(np.isfinite(upper), upper, np.maximum(lower, 0.0) + 2.0 * scale)
    return lower, upper


def solve_many(solver, problem, check: Callable, starts, seed, workers: int, names) -> SolveResults:
    """Solve every start (see `start_rows`) with `solver`, in `workers` forked processes when
    more than one; results in the starts' order.

    problem: the solver's (variables, scale: the random starts' bounds); check(start, problem):
    the start as an array (5,) or ValueError. names: None (start 0, start 1, ...) or one string
    per start. Every start is checked before any is solved, so a bad one raises ValueError
    naming its row and nothing is lost.
    """
    lower, upper = bounds_of(problem.variables, problem.scale)
    rows = start_rows(starts, seed, lower, upper)
    if names is None:
        names = [f"start {index}" for index in range(len(rows))]
    names = list(names)
    if len(names) != len(rows) or not all(isinstance(name, str) for name in names):
        raise ValueError(f"names must be {len(rows)} strings, one per start")
    if isinstance(workers, bool) or not isinstance(workers, int | np.integer) or workers < 1:
        raise ValueError(f"workers must be an integer >= 1, got {workers!r}")
    checked = []
    for index, row in enumerate(rows):
        try:
            checked.append(check(row, problem))
        except ValueError as error:
            raise ValueError(f"starts row {index}: {error}") from None
    workers = min(int(workers), len(checked))
    if workers == 1 or "fork" not in multiprocessing.get_all_start_methods():
        return SolveResults(solver.solve(start, name) for start, name in zip(checked, names))
    global _FORKED
    _FORKED = solver  # each forked worker solves on its own copy of this solver's memory
    chunks = [list(range(worker, len(checked), workers)) for worker in range(workers)]
    tasks = [[(checked[i], names[i]) for i in chunk] for chunk in chunks]
    results: list = [None] * len(checked)
    try:
        context = multiprocessing.get_context("fork")
        with ProcessPoolExecutor(workers, mp_context=context) as pool:
            for chunk, done in zip(chunks, pool.map(_solve_forked, tasks)):
                for index, result in zip(chunk, done):
                    results[index] = result
    finally:
        _FORKED = None
    return SolveResults(results)


#: The solver a forked worker process solves with (set in the parent just before the fork).
_FORKED = None


def _solve_forked(tasks: list) -> list:
    """In a worker process: the results of (start, name) pairs on the inherited solver."""
    return [_FORKED.solve(start, name) for start, name in tasks]
