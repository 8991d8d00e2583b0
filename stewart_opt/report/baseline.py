"""The baseline a user would write without this toolbox: M from the conventions in plain
numpy, its cost by numpy's SVD, minimised by scipy (SLSQP with finite differences, or
Nelder-Mead). Used by the benchmark only."""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from ..nlp.costs import get_cost

SIXTY = np.pi / 3


def _hexagon(long_side: float, short_side: float) -> tuple[float, float]:
    radius = np.sqrt((long_side**2 + long_side * short_side + short_side**2) / 3.0)
    theta_long = 2 * np.arctan2(long_side * np.sin(SIXTY), short_side + long_side * np.cos(SIXTY))
    return radius, 2 * np.pi / 3 - theta_long


def numpy_M(design: np.ndarray) -> np.ndarray:
    """M (9, 9) at the neutral pose, T = B1, B3, B5, in plain numpy."""
    a1, a2, b1, b2, zp = design
    ra, tha2 = _hexagon(a1, a2)
    rb, thb2 = _hexagon(b1, b2)
    k = np.arange(3) * 2 * np.pi / 3
    base_angles = np.ravel(np.column_stack([k - tha2 / 2, k + tha2 / 2]))
    platform_angles = np.ravel(np.column_stack([k - SIXTY + thb2 / 2, k + SIXTY - thb2 / 2]))
    base = np.column_stack([ra * np.cos(base_angles), ra * np.sin(base_angles), np.zeros(6)])
    platform = np.column_stack([rb * np.cos(platform_angles), rb * np.sin(platform_angles), np.full(6, zp)])
    points = platform[[0, 2, 4]]
    system = np.vstack([points[:, :2].T, np.ones(3)])
    coeffs = np.linalg.solve(system, np.vstack([platform[:, :2].T, np.ones(6)])).T
    legs = platform - base
    units = legs / np.linalg.norm(legs, axis=1, keepdims=True)
    M = np.zeros((9, 9))
    M[:6] = (coeffs[:, :, None] * units[:, None, :]).reshape(6, 9)
    for row, (i, j) in enumerate(((0, 1), (1, 2), (2, 0))):
        edge = points[i] - points[j]
        edge /= np.linalg.norm(edge)
        M[6 + row, 3 * i : 3 * i + 3] = edge
        M[6 + row, 3 * j : 3 * j + 3] = -edge
    return M


@dataclass(frozen=True)
class BaselineResult:
    method: str
    fun: float
    x: np.ndarray
    success: bool
    nfev: int
    wall_time_s: float


def baseline_solve(cost_name: str, start, method: str, upper: float = 10.0) -> BaselineResult:
    """Minimise the SVD cost with scipy from `start` (5,), bounds [0, upper], platform radius 1."""
    from scipy.optimize import minimize

    cost = get_cost(cost_name)
    sign = 1.0 if cost.sense == "minimise" else -1.0

    def objective(x):
        sigma = np.linalg.svd(numpy_M(x), compute_uv=False)
        if not np.all(np.isfinite(sigma)) or sigma[-1] <= 1e-14 * sigma[0]:
            return 1e6
        return sign * cost.value(sigma)

    start = np.asarray(start, dtype=float)
    start = start / _hexagon(start[2], start[3])[0]  # the same gauge as the toolbox's default
    bounds = [(0.0, upper)] * 5
    began = time.perf_counter()
    if method == "SLSQP":
        gauge = {"type": "eq", "fun": lambda x: (x[2] ** 2 + x[2] * x[3] + x[3] ** 2) / 3 - 1.0}
        result = minimize(
            objective,
            np.clip(start, 0, upper),
            method="SLSQP",
            bounds=bounds,
            constraints=[gauge],
            options={"ftol": 1e-10, "maxiter": 500},
        )
        x = result.x
    elif method == "Nelder-Mead":
        # M is scale invariant, so the gauge can be applied after the search
        result = minimize(
            objective,
            np.clip(start, 0, upper),
            method="Nelder-Mead",
            bounds=bounds,
            options={"xatol": 1e-8, "fatol": 1e-10, "maxiter": 5000, "maxfev": 10000, "adaptive": True},
        )
        radius = _hexagon(result.x[2], result.x[3])[0]
        x = result.x / radius if radius > 0 else result.x
    else:
        raise ValueError(f"unknown baseline method '{method}'; valid: SLSQP, Nelder-Mead")
    wall = time.perf_counter() - began
    sigma = np.linalg.svd(numpy_M(x), compute_uv=False)
    return BaselineResult(method, cost.value(sigma), x, bool(result.success), int(result.nfev), wall)
