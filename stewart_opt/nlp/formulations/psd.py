"""Smooth, exact constraints "H >= 0" (positive semidefinite) for a Hermitian block H = re + i im.

- Blocks up to 3x3 (the symmetric case, see model/symmetry.py): Sylvester's criterion for
  semidefiniteness, every principal minor >= 0: 7 polynomial inequalities, no extra variables.
  At a design where the smallest eigenvalue is simple, the active minor (the determinant) has
  a non-zero gradient, so the constraint qualification holds.
- Larger blocks (no symmetry, the 9x9 X itself; 511 minors would be too many): a slack
  Cholesky factor, H - L L^H = 0 (see factorisation.py).
"""

from __future__ import annotations

import itertools
from collections.abc import Callable
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from . import factorisation as fz

MINOR_LIMIT = 3


@dataclass(frozen=True)
class PsdConstraint:
    """g(x, slack) in [lbg, ubg] iff H >= 0; `initial` maps the numeric H at the start to slack values."""

    slack: ca.SX
    g: ca.SX
    lbg: np.ndarray
    ubg: np.ndarray
    initial: Callable[[np.ndarray], np.ndarray]
    #: the slack factor's diagonal entries (SX), in slack order; empty for the minors form
    diagonal: list = field(default_factory=list)


def _entry(re, im, i, j):
    return re[i, j], (0 if im is None else im[i, j])


def hermitian_det(re, im):
    """Determinant (real) of a Hermitian 1x1, 2x2 or 3x3 matrix given by its parts."""
    n = re.shape[0]
    if n == 1:
        return re[0, 0]
    if n == 2:
        a, b = _entry(re, im, 0, 1)
        return re[0, 0] * re[1, 1] - (a**2 + b**2)
    if n != 3:
        raise ValueError(f"closed-form determinant only up to 3x3, got {n}x{n}")
    (x01, y01), (x12, y12), (x20, y20) = _entry(re, im, 0, 1), _entry(re, im, 1, 2), _entry(re, im, 2, 0)
    # Re(h01 h12 h20), the cyclic product that appears twice in the 3x3 Hermitian determinant
    cyclic = (x01 * x12 - y01 * y12) * x20 - (x01 * y12 + y01 * x12) * y20
    return (
        re[0, 0] * re[1, 1] * re[2, 2]
        + 2 * cyclic
        - re[0, 0] * (x12**2 + y12**2)
        - re[1, 1] * (x20**2 + y20**2)
        - re[2, 2] * (x01**2 + y01**2)
    )


def principal_minors(re, im):
    """All principal minors of a Hermitian block up to 3x3, as an SX vector."""
    n = re.shape[0]
    minors = []
    for size in range(1, n + 1):
        for subset in itertools.combinations(range(n), size):
            index = list(subset)
            minors.append(hermitian_det(re[index, index], None if im is None else im[index, index]))
    return ca.vertcat(*minors)


PSD_METHODS = ("minors", "cholesky")


def psd_constraint(re, im, name: str, method: str = "minors") -> PsdConstraint:
    """The constraint H = re + i im >= 0 (im None for a real block).

    method "minors" uses Sylvester's criterion where the block is small enough (<= 3x3) and
    the slack Cholesky factor otherwise; "cholesky" always uses the slack factor.
    """
    if method not in PSD_METHODS:
        raise ValueError(f"unknown psd method '{method}'; valid: {', '.join(PSD_METHODS)}")
    n = re.shape[0]
    if method == "minors" and n <= MINOR_LIMIT:
        g = principal_minors(re, im)
        return PsdConstraint(ca.SX(0, 1), g, np.zeros(g.numel()), np.full(g.numel(), np.inf), lambda h: np.zeros(0))
    real = im is None
    vector, lr, li = fz.factor_symbols(name, n, real)
    g = fz.gram_residual(re, im, lr, li)
    return PsdConstraint(
        vector,
        g,
        np.zeros(g.numel()),
        np.zeros(g.numel()),
        lambda h: fz.factor_values(h, real),
        [lr[i, i] for i in range(n)],
    )
