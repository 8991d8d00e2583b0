"""Derivative-free searches on the SVD cost of the independent model (tests/reference.py)."""

from __future__ import annotations

import math

import numpy as np
import reference
from scipy.optimize import minimize

UPPER = 10.0
OPTIONS = {"xatol": 1e-10, "fatol": 1e-13, "maxiter": 6000, "maxfev": 12000, "adaptive": True}


def objective(cost: str):
    """u (5,) -> signed cost (minimised) of the design |u| scaled to platform circumradius 1."""
    sign = 1.0 if cost in reference.MINIMISED else -1.0
    value = reference.COST_VALUES[cost]

    def f(u):
        design = np.abs(u)  # Eq. 16 by reflection; M does not see the scale, so gauge after
        radius = reference.hexagon(design[2], design[3])[0]
        if radius <= 1e-9:
            return 1e6
        design = design / radius
        if np.any(design > UPPER) or design[4] <= 1e-9:
            return 1e6
        sigma = np.linalg.svd(reference.neutral_M(design), compute_uv=False)
        return 1e6 if sigma[-1] <= 1e-14 * sigma[0] else sign * value(sigma)

    return f, sign


def gauged(u) -> np.ndarray:
    design = np.abs(np.asarray(u, dtype=float))
    return design / reference.hexagon(design[2], design[3])[0]


def local_search(cost: str, start, initial_step: float = 1e-2) -> tuple[float, np.ndarray]:
    """Nelder-Mead from `start` with a small initial simplex; (cost value, gauged design)."""
    f, sign = objective(cost)
    start = np.asarray(start, dtype=float)
    simplex = [start] + [start + initial_step * np.eye(5)[i] * max(1.0, abs(start[i])) for i in range(5)]
    result = minimize(f, start, method="Nelder-Mead", options=OPTIONS | {"initial_simplex": np.array(simplex)})
    result = minimize(f, result.x, method="Nelder-Mead", options=OPTIONS)  # restart the simplex
    return sign * result.fun, gauged(result.x)


def multistart(cost: str, seeds=(1, 2, 3), per_seed: int = 2) -> tuple[float, np.ndarray]:
    """Best (value, gauged design) of Nelder-Mead from seeded random starts in [0.2, 3]^5."""
    f, sign = objective(cost)
    best, best_x = math.inf, None
    for seed in seeds:
        for start in np.random.default_rng(seed).uniform(0.2, 3.0, (per_seed, 5)):
            result = minimize(f, start, method="Nelder-Mead", options=OPTIONS)
            result = minimize(f, result.x, method="Nelder-Mead", options=OPTIONS)
            if result.fun < best:
                best, best_x = result.fun, result.x
    return sign * best, gauged(best_x)
