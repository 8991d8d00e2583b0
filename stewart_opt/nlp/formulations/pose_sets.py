"""Sets of poses as arrays of offsets (N, 6): rows equal to 12 decimals are one pose."""

from __future__ import annotations

import numpy as np


def unique_rows(*arrays) -> np.ndarray:
    """Rows of the arrays, in order, each once (rows equal to 12 decimals are one row)."""
    rows = np.vstack([np.asarray(array, dtype=float).reshape(-1, 6) for array in arrays])
    # one array, not a set of tuples: 10^6 verify poses took 300 MB as Python objects
    _, first = np.unique(np.round(rows, 12) + 0.0, axis=0, return_index=True)
    return rows[np.sort(first)]


def contains(rows: np.ndarray, row: np.ndarray) -> bool:
    return bool(len(rows)) and bool(np.any(np.all(np.abs(rows - row) <= 1e-12, axis=1)))


def row_keys(rows: np.ndarray) -> np.ndarray:
    """One bytes key per row (N, 6), equal for rows equal after rounding to 12 decimals."""
    rounded = np.ascontiguousarray(np.round(np.asarray(rows, dtype=float).reshape(-1, 6), 12) + 0.0)
    return rounded.view(np.dtype((np.void, rounded.dtype.itemsize * 6))).ravel()


def members(pool: np.ndarray, rows: np.ndarray) -> np.ndarray:
    """Whether each row of `pool` (N, 6) is one of `rows` (M, 6) (N,) bool, as unique_rows
    compares them; sorted keys, so memory stays O(N + M) (a broadcast comparison of the 16354
    poses of a 5-level grid against its 15625 samples took 12 GB)."""
    if not len(rows):
        return np.zeros(len(pool), dtype=bool)
    return np.isin(row_keys(pool), row_keys(rows))
