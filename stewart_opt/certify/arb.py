"""python-flint's arb (outward-rounded ball arithmetic), imported once, with a clear message when missing."""

from __future__ import annotations

import numpy as np

MISSING = "certification needs python-flint: pip install -e '.[certify]' (or pip install python-flint)"

try:
    from flint import arb, arb_mat
except ImportError:  # the certify extra is optional; callers check `available()`
    arb = arb_mat = None


def available() -> bool:
    """True when python-flint is installed."""
    return arb is not None


def require() -> None:
    """Raise ModuleNotFoundError (name 'flint', so the CLI names the extra) when python-flint is missing."""
    if arb is None:
        raise ModuleNotFoundError(MISSING, name="flint")


def interval(low: float, high: float):
    """The arb ball enclosing [low, high] (floats, low <= high)."""
    return arb(low).union(arb(high)) if high > low else arb(low)


def upper(value) -> float:
    """A float >= every point of the ball `value` (an arb's upper end is an exact double at 53 bits)."""
    return float(value.upper())


def lower(value) -> float:
    """A float <= every point of the ball `value`."""
    return float(value.lower())


def magnitude(value) -> float:
    """A float >= |x| for every x in the ball `value`."""
    return float(value.abs_upper())


def ball_matrix(values):
    """The arb_mat of a float array (rows, cols), each entry exact (a zero-radius ball)."""
    return arb_mat([[float(v) for v in row] for row in values])


def midpoints(matrix):
    """The centres of an arb_mat's balls as a float array (rows, cols)."""
    return np.array([[float(matrix[r, c].mid()) for c in range(matrix.ncols())] for r in range(matrix.nrows())])


def intersection(a, b):
    """Entrywise intersection of two arb_mat of one shape (both enclose the same set)."""
    return arb_mat([[a[r, c].intersection(b[r, c]) for c in range(a.ncols())] for r in range(a.nrows())])
