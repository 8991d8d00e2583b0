"""A search for a singular pose inside a box: the least sigma_min(M) / sigma_max(M), then its zero.

Where a box's bound cannot exclude sigma_min = 0 the box may hold a singular pose; splitting alone
only says so to a resolution. This local search names one: scipy's L-BFGS-B minimises the
relative least singular value (numpy SVD) over the box from each start, and Newton steps on the
signed least singular value, sign(det M) sigma_min (smooth across a simple singularity, where
sigma_min itself has a kink), take the best point onto the singular surface. A pose is returned
only when numpy's SVD of M there gives sigma_min <= SINGULAR_RTOL sigma_max (model.indices' test):
a found pose, never a proof that none exists.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ..model.indices import SINGULAR_RTOL

#: Newton steps on the signed least singular value after the minimisation.
NEWTON_STEPS = 30
#: L-BFGS-B iterations per start.
MAX_ITERATIONS = 200


def relative_sigma_min(matrices: np.ndarray) -> np.ndarray:
    """sigma_min / sigma_max (B,) of matrices (B, n, n) by numpy's SVD; 0 where an entry is not finite
    (a leg of zero length: M undefined there, the pose degenerate)."""
    finite = np.all(np.isfinite(matrices), axis=(1, 2))
    out = np.zeros(len(matrices))
    if np.any(finite):
        sigma = np.linalg.svd(matrices[finite], compute_uv=False)
        out[finite] = sigma[:, -1] / np.maximum(sigma[:, 0], np.finfo(float).tiny)
    return out


def is_singular(matrix: np.ndarray) -> bool:
    """True when numpy's SVD of matrix (n, n) finds sigma_min <= SINGULAR_RTOL sigma_max, or it is not finite."""
    return bool(relative_sigma_min(matrix[None])[0] <= SINGULAR_RTOL)


def find_singular(
    matrices: Callable[[np.ndarray], np.ndarray], low: np.ndarray, high: np.ndarray, starts: np.ndarray
) -> np.ndarray | None:
    """A singular offset (6,) inside [low, high] (6,), or None when the search finds none.

    matrices: offsets (B, 6) -> M (B, 9, 9) in floats; starts (S, 6): where the local searches
    begin (a box's best vertex and its centre). Only the active axes (high > low) move."""
    low, high = np.asarray(low, dtype=float), np.asarray(high, dtype=float)
    active = np.flatnonzero(high > low)
    starts = np.clip(np.atleast_2d(np.asarray(starts, dtype=float)), low, high)
    for start in starts:
        if is_singular(matrices(start[None])[0]):
            return start
    if active.size == 0:
        return None
    from scipy.optimize import minimize  # only where a bound cannot leave zero: not at every import

    width = high[active] - low[active]

    def pose(u: np.ndarray) -> np.ndarray:
        # the active axes scaled to [0, 1], so that lengths and radians weigh alike; the others are fixed
        offset = low.copy()
        offset[active] = low[active] + np.clip(u, 0.0, 1.0) * width
        return offset

    def objective(u: np.ndarray) -> float:
        return float(relative_sigma_min(matrices(pose(u)[None]))[0])

    best_u, best_value = None, np.inf
    for start in starts:
        found = minimize(objective, (start[active] - low[active]) / width, method="L-BFGS-B",
                         bounds=[(0.0, 1.0)] * active.size, options={"maxiter": MAX_ITERATIONS})  # fmt: skip
        if found.fun < best_value:
            best_u, best_value = found.x, float(found.fun)
    offset = pose(_newton(matrices, pose, best_u))
    return offset if is_singular(matrices(offset[None])[0]) else None


def _signed(matrix: np.ndarray) -> float:
    """sign(det M) sigma_min / sigma_max of one matrix (n, n); 0 when not finite."""
    if not np.all(np.isfinite(matrix)):
        return 0.0
    sign, _ = np.linalg.slogdet(matrix)
    return float(sign) * float(relative_sigma_min(matrix[None])[0])


def _newton(matrices, pose, u: np.ndarray) -> np.ndarray:
    """Newton steps u <- u - s(u) grad s / |grad s|^2 on s, the signed relative sigma_min, in the unit box;
    stops at a singular point, or when a step no longer lowers |s|."""
    u = np.clip(u, 0.0, 1.0)
    value = _signed(matrices(pose(u)[None])[0])
    for _ in range(NEWTON_STEPS):
        if abs(value) <= SINGULAR_RTOL:
            break
        step = 1e-7
        gradient = np.empty(u.size)
        for k in range(u.size):
            probe = u.copy()
            # a central difference where the box allows it, one-sided at its faces
            lo, hi = max(0.0, u[k] - step), min(1.0, u[k] + step)
            probe[k] = hi
            upper = _signed(matrices(pose(probe)[None])[0])
            probe[k] = lo
            lower = _signed(matrices(pose(probe)[None])[0])
            gradient[k] = (upper - lower) / (hi - lo)
        norm = float(gradient @ gradient)
        if not norm > 0:
            break
        trial = np.clip(u - value * gradient / norm, 0.0, 1.0)
        trial_value = _signed(matrices(pose(trial)[None])[0])
        if not abs(trial_value) < abs(value):
            break
        u, value = trial, trial_value
    return u
