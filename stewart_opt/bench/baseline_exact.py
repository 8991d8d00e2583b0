"""The strongest workspace baseline a user would write: the epigraph NLP of baseline.py for
scipy's SLSQP, fed exact first derivatives instead of finite differences.

Per evaluation, M and dM/dx at every sample pose and the legs' squared lengths and joint-angle
cosines with their gradients come from compiled CasADi Functions mapped over the poses (the
toolbox's, as a CasADi user would write them), then one batched numpy SVD:
d sigma_i / dx_j = u_i^T (dM/dx_j) v_i (simple singular values; a cluster at the extreme gets a
gradient of one of its members, as any script taking numpy's SVD would). Same rows, bounds,
gauge and judging as the finite-difference baseline. Used by the benchmark only.
"""

from __future__ import annotations

import math
import time

import numpy as np

from ..model.design import hexagon_radius_squared, hexagon_radius_squared_gradient
from ..model.three_points import ThreePoints
from ..nlp.formulations import PER_POSE, geometry_derivatives, matrix_derivatives, read_buffers
from ..nlp.problems import pose_matrix
from .baseline import WORKSPACE_VALUES, BaselineResult, hexagon, workspace_value

METHOD = "SLSQP exact gradients (scipy, numpy SVD)"


class _Poses:
    """M, dM/dx, the leg geometry and its gradient at fixed offsets (N, 6), for one design at a time."""

    def __init__(self, offsets: np.ndarray):
        self.count = len(offsets)
        self.offsets = np.ascontiguousarray(offsets, dtype=float).ravel()
        matrix = matrix_derivatives(pose_matrix(ThreePoints(), "M", None), 1)
        self.matrix = matrix.map("baseline_M", "serial", self.count, [0], [])
        self.geometry = geometry_derivatives(1).map("baseline_geometry", "serial", self.count, [0], [])
        self._last: dict = {}

    def __call__(self, design: np.ndarray) -> dict:
        key = design.tobytes()
        if self._last.get("key") == key:
            return self._last
        n, count = 9, self.count
        a, da = read_buffers(self.matrix, [design, self.offsets], (count * n * n, count * 5 * n * n))
        a = a.reshape(count, n, n).transpose(0, 2, 1)
        da = da.reshape(count, 5, n, n).transpose(0, 1, 3, 2)  # [k, j, r, c]
        q, dq = read_buffers(self.geometry, [design, self.offsets], (count * PER_POSE, count * PER_POSE * 5))
        q = q.reshape(count, PER_POSE)
        dq = dq.reshape(count, 5, PER_POSE).transpose(0, 2, 1)  # [k, r, j]
        u, sigma, vt = np.linalg.svd(a)
        # d sigma_i / dx_j = u_i^T dA_j v_i for the largest (0) and the smallest (-1)
        grads = [np.einsum("kr,kjrc,kc->kj", u[:, :, i], da, vt[:, i, :]) for i in (0, -1)]
        self._last = {"key": key, "sigma": sigma, "grad_max": grads[0], "grad_min": grads[1], "q": q, "dq": dq}
        return self._last


def workspace_exact_baseline_solve(
    cost_name: str,
    start,
    offsets: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    gauge: tuple[str, float] | None = ("platform_radius", 1.0),
    stroke_ratio: float | None = None,
    leg_length: tuple[float, float] | None = None,
    joint_angle_deg: tuple[float | None, float | None] | None = None,
    base_radius_max: float | None = None,
) -> BaselineResult:
    """SLSQP with exact gradients on the workspace cost over `offsets` (N, 6) from `start` (5,);
    arguments and result as baseline.workspace_baseline_solve."""
    from scipy.optimize import minimize

    sense = WORKSPACE_VALUES[cost_name][1]
    worst = cost_name != "conditioning_index"
    poses = _Poses(np.asarray(offsets, dtype=float))
    count = poses.count

    def logs(design):
        """log of the per-pose value (N,) and its gradient (N, 5)."""
        p = poses(design)
        s_max, s_min = p["sigma"][:, 0], p["sigma"][:, -1]
        d_max, d_min = p["grad_max"] / s_max[:, None], p["grad_min"] / np.maximum(s_min, 1e-300)[:, None]
        with np.errstate(divide="ignore", invalid="ignore"):
            if cost_name == "worst_min_singular_value":
                return np.log(s_min), d_min
            if cost_name == "worst_condition_number":
                return np.log(s_max / s_min), d_max - d_min
            return np.log(s_min / s_max), d_min - d_max

    def rows_and_jacobian(x):
        design = x[:5]
        width = len(x)
        rows, jac = [], []
        if worst:
            value_logs, grad = logs(design)
            value_logs = np.nan_to_num(value_logs, nan=-1e3, neginf=-1e3, posinf=1e3)
            sign = 1.0 if sense == "minimise" else -1.0
            rows.append(sign * (x[5] - value_logs))
            block = np.zeros((count, width))
            block[:, :5], block[:, 5] = -sign * grad, sign
            jac.append(block)
        p = poses(design)
        squares, base_cos, platform_cos = p["q"][:, :6], p["q"][:, 6:12], p["q"][:, 12:]
        d_squares, d_base, d_platform = p["dq"][:, :6], p["dq"][:, 6:12], p["dq"][:, 12:]
        lengths = np.sqrt(squares)
        d_lengths = d_squares / (2 * lengths[:, :, None])

        def add(values, gradient):
            rows.append(values.ravel())
            block = np.zeros((values.size, width))
            block[:, :5] = gradient.reshape(values.size, 5)
            jac.append(block)

        if stroke_ratio is not None:
            low, high = np.argmin(lengths, axis=0), np.argmax(lengths, axis=0)
            legs = np.arange(6)
            add(
                stroke_ratio * lengths[low, legs] - lengths[high, legs],
                stroke_ratio * d_lengths[low, legs] - d_lengths[high, legs],
            )
        if leg_length is not None:
            add(lengths - leg_length[0], d_lengths)
            add(leg_length[1] - lengths, -d_lengths)
        if joint_angle_deg is not None:
            base, platform = joint_angle_deg
            if base is not None:
                add(base_cos - math.cos(math.radians(base)), d_base)
            if platform is not None:
                add(platform_cos - math.cos(math.radians(platform)), d_platform)
        if base_radius_max is not None:
            a1, a2 = design[0], design[1]
            radius = hexagon(a1, a2)[0]
            gradient = np.zeros(5)
            gradient[:2] = [(2 * a1 + a2) / (6 * radius), (a1 + 2 * a2) / (6 * radius)]
            add(np.array([base_radius_max - radius]), -gradient[None, :])
        return np.concatenate(rows), np.vstack(jac)

    def objective(x):
        if worst:
            return x[5] if sense == "minimise" else -x[5]
        return -np.mean(np.exp(logs(x[:5])[0]))

    def objective_gradient(x):
        gradient = np.zeros(len(x))
        if worst:
            gradient[5] = 1.0 if sense == "minimise" else -1.0
        else:
            value_logs, grad = logs(x[:5])
            gradient[:5] = -np.mean(np.exp(value_logs)[:, None] * grad, axis=0)
        return gradient

    start = np.clip(np.asarray(start, dtype=float), lower, upper)
    bounds = list(zip(lower, upper))
    problem_constraints = [
        {"type": "ineq", "fun": lambda x: rows_and_jacobian(x)[0], "jac": lambda x: rows_and_jacobian(x)[1]}
    ]
    if gauge is not None:
        kind, radius = gauge
        i, j = (2, 3) if kind == "platform_radius" else (0, 1)
        scale = radius / hexagon(start[i], start[j])[0]
        start = np.clip(start * scale, lower, upper)

        def gauge_row(x):
            return np.array([hexagon_radius_squared(x[i], x[j]) - radius**2])

        def gauge_jacobian(x):
            row = np.zeros((1, len(x)))
            row[0, i], row[0, j] = hexagon_radius_squared_gradient(x[i], x[j])
            return row

        problem_constraints.append({"type": "eq", "fun": gauge_row, "jac": gauge_jacobian})
    x0 = start
    if worst:
        start_logs = logs(start)[0]
        x0 = np.append(start, start_logs.max() if sense == "minimise" else start_logs.min())
        bounds.append((None, None))
    began = time.perf_counter()
    result = minimize(
        objective,
        x0,
        jac=objective_gradient,
        method="SLSQP",
        bounds=bounds,
        constraints=problem_constraints,
        options={"ftol": 1e-10, "maxiter": 500},
    )
    wall = time.perf_counter() - began
    design = np.clip(result.x[:5], lower, upper)
    fun = workspace_value(cost_name, poses(design)["sigma"])
    return BaselineResult("SLSQP-exact", fun, design, bool(result.success), int(result.nfev), wall)
