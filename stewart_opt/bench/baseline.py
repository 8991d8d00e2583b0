"""The baseline a user would write without this toolbox: M from the conventions in plain
numpy, its cost by numpy's SVD, minimised by scipy (SLSQP with finite differences, or
Nelder-Mead). Used by the benchmark only."""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from ..model.design import hexagon_radius_squared
from ..nlp.costs import get_cost

SIXTY = np.pi / 3


def hexagon(long_side: float, short_side: float) -> tuple[float, float]:
    radius = np.sqrt(hexagon_radius_squared(long_side, short_side))
    theta_long = 2 * np.arctan2(long_side * np.sin(SIXTY), short_side + long_side * np.cos(SIXTY))
    return radius, 2 * np.pi / 3 - theta_long


def numpy_M(design: np.ndarray) -> np.ndarray:
    """M (9, 9) at the neutral pose, T = B1, B3, B5, in plain numpy."""
    a1, a2, b1, b2, zp = design
    ra, tha2 = hexagon(a1, a2)
    rb, thb2 = hexagon(b1, b2)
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
    start = start / hexagon(start[2], start[3])[0]  # the same gauge as the toolbox's default
    bounds = [(0.0, upper)] * 5
    began = time.perf_counter()
    if method == "SLSQP":
        gauge = {"type": "eq", "fun": lambda x: hexagon_radius_squared(x[2], x[3]) - 1.0}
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
        radius = hexagon(result.x[2], result.x[3])[0]
        x = result.x / radius if radius > 0 else result.x
    else:
        raise ValueError(f"unknown baseline method '{method}'; valid: SLSQP, Nelder-Mead")
    wall = time.perf_counter() - began
    sigma = np.linalg.svd(numpy_M(x), compute_uv=False)
    return BaselineResult(method, cost.value(sigma), x, bool(result.success), int(result.nfev), wall)


# The workspace baseline: M at every sample pose in numpy, an epigraph NLP for scipy's SLSQP
# with finite differences (min t s.t. log cond_k <= t, or max t s.t. log sigma_min_k >= t), and
# the stroke, leg-length, joint-angle and base-radius constraints, the way a user would write it.


def _rotations(angles: np.ndarray) -> np.ndarray:
    """R = Rz(yaw) Ry(pitch) Rx(roll) for rows [roll, pitch, yaw] (N, 3) -> (N, 3, 3)."""
    roll, pitch, yaw = angles.T
    cr, sr, cp, sp, cy, sy = np.cos(roll), np.sin(roll), np.cos(pitch), np.sin(pitch), np.cos(yaw), np.sin(yaw)
    return np.stack(
        [
            np.stack([cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr], axis=-1),
            np.stack([sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr], axis=-1),
            np.stack([-sp, cp * sr, cp * cr], axis=-1),
        ],
        axis=-2,
    )


def _joints(design: np.ndarray, offsets: np.ndarray):
    """base joints (6, 3), platform joints in the platform frame (6, 3), rotations (N, 3, 3) and
    the platform joints in the base frame (N, 6, 3) at the poses [0, 0, zp, 0, 0, 0] + offsets."""
    a1, a2, b1, b2, zp = design
    ra, tha2 = hexagon(a1, a2)
    rb, thb2 = hexagon(b1, b2)
    k = np.arange(3) * 2 * np.pi / 3
    base_angles = np.ravel(np.column_stack([k - tha2 / 2, k + tha2 / 2]))
    platform_angles = np.ravel(np.column_stack([k - SIXTY + thb2 / 2, k + SIXTY - thb2 / 2]))
    base = np.column_stack([ra * np.cos(base_angles), ra * np.sin(base_angles), np.zeros(6)])
    local = np.column_stack([rb * np.cos(platform_angles), rb * np.sin(platform_angles), np.zeros(6)])
    rotations = _rotations(offsets[:, 3:])
    centres = offsets[:, :3] + np.array([0.0, 0.0, zp])
    return base, local, rotations, centres[:, None, :] + np.einsum("nij,kj->nki", rotations, local)


def numpy_poses(design: np.ndarray, offsets: np.ndarray):
    """M (N, 9, 9), leg vectors (N, 6, 3) and platform normals (N, 3) at the poses
    [0, 0, zp, 0, 0, 0] + offsets (N, 6), T = B1, B3, B5, in plain numpy."""
    base, local, rotations, joints = _joints(design, offsets)
    # barycentric coefficients in the platform frame (unchanged by the motion)
    system = np.vstack([local[[0, 2, 4], :2].T, np.ones(3)])
    coeffs = np.linalg.solve(system, np.vstack([local[:, :2].T, np.ones(6)])).T
    legs = joints - base[None]
    units = legs / np.linalg.norm(legs, axis=2, keepdims=True)
    count = len(offsets)
    M = np.zeros((count, 9, 9))
    M[:, :6] = (coeffs[None, :, :, None] * units[:, :, None, :]).reshape(count, 6, 9)
    points = joints[:, [0, 2, 4]]
    for row, (i, j) in enumerate(((0, 1), (1, 2), (2, 0))):
        edge = points[:, i] - points[:, j]
        edge = edge / np.linalg.norm(edge, axis=1, keepdims=True)
        M[:, 6 + row, 3 * i : 3 * i + 3] = edge
        M[:, 6 + row, 3 * j : 3 * j + 3] = -edge
    return M, legs, rotations[:, :, 2]


def numpy_physics(design: np.ndarray, offsets: np.ndarray, physics) -> tuple[np.ndarray, np.ndarray]:
    """(leg forces (N, C, 6) N per load case, first natural frequency (N,) Hz) at the poses, in
    plain numpy and design units: J = [n_i, (R b_i) x n_i], J^T f = -[F; tau / u] with the weight
    at the com plus each case's wrench; the frequencies sqrt(k / m) sigma(G) / (2 pi) with
    G = [n_i, ((b_i - c) x R^T n_i) W], W the inverse radii of gyration (docs/conventions.md)."""
    base, local, rotations, joints = _joints(design, offsets)
    legs = joints - base[None]
    units = legs / np.linalg.norm(legs, axis=2, keepdims=True)
    arms = joints - (offsets[:, :3] + np.array([0.0, 0.0, design[4]]))[:, None, :]
    jacobian = np.concatenate([units, np.cross(arms, units)], axis=2)
    unit, com = physics.unit_m, np.asarray(physics.com, dtype=float)
    weight = np.array([0.0, 0.0, -physics.mass_kg * physics.gravity_m_s2])
    torque = np.cross(rotations @ com, weight)
    cases = np.vstack([np.zeros((1, 6)), np.asarray(physics.wrenches, dtype=float).reshape(-1, 6)])
    cases[:, 3:] /= unit
    loads = np.concatenate([np.broadcast_to(weight, torque.shape), torque], axis=1)[:, None, :] + cases[None]
    try:
        forces = np.swapaxes(np.linalg.solve(np.swapaxes(jacobian, 1, 2), -np.swapaxes(loads, 1, 2)), 1, 2)
    except np.linalg.LinAlgError:  # a singular pose: no forces hold the load
        forces = np.full(loads.shape, np.inf)
    moments, axes = np.linalg.eigh(np.asarray(physics.inertia_kgm2, dtype=float) / (physics.mass_kg * unit**2))
    gyration = (axes / np.sqrt(moments)) @ axes.T
    local_units = np.einsum("nji,nkj->nki", rotations, units)  # R^T n_i
    weighted = np.concatenate([units, np.cross(local - com, local_units) @ gyration], axis=2)
    sigma = np.linalg.svd(weighted, compute_uv=False)[:, -1]
    return forces, np.sqrt(physics.leg_stiffness_N_per_m / physics.mass_kg) * sigma / (2 * np.pi)


#: cost -> (pose value from the singular values (N, 9), sense); the epigraph works on its log
WORKSPACE_VALUES = {
    "worst_condition_number": (lambda s: s[:, 0] / np.maximum(s[:, -1], 1e-300), "minimise"),
    "worst_min_singular_value": (lambda s: s[:, -1], "maximise"),
    "conditioning_index": (lambda s: s[:, -1] / s[:, 0], "maximise"),
}
#: the costs on the physical indices (numpy_physics): worst |f_i| (N) minimised, lowest first frequency (Hz) maximised
_PHYSICAL_SENSES = {"worst_leg_force": "minimise", "lowest_natural_frequency": "maximise"}
WORKSPACE_BASELINE_COSTS = tuple(WORKSPACE_VALUES) + tuple(_PHYSICAL_SENSES)


def workspace_value(cost_name: str, sigma: np.ndarray) -> float:
    """The workspace cost from the singular values (N, 9) of M at its poses: the worst pose's
    value for a worst-case cost, the mean for the conditioning index."""
    value, sense = WORKSPACE_VALUES[cost_name]
    per_pose = value(sigma)
    if cost_name == "conditioning_index":
        return float(np.mean(per_pose))
    return float(per_pose.max() if sense == "minimise" else per_pose.min())


def workspace_baseline_solve(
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
    physics=None,
    leg_force_max: float | None = None,
    frequency_min: float | None = None,
) -> BaselineResult:
    """SLSQP with finite differences on the workspace cost over `offsets` (N, 6) from `start`
    (5,): an epigraph variable t for the worst-case costs (conditioning_index, a mean, is
    smooth as it is), bounds lower/upper (5,), the gauge equality and the constraints (None:
    absent); with `physics` (model.physics.Physics) the costs worst_leg_force (t >= +-f_i / F0,
    F0 a leg's share of the weight) and lowest_natural_frequency (log f_1 >= t) and the limits
    |f_i| <= leg_force_max (N), f_1 >= frequency_min (Hz) at every pose and load case. fun: the
    cost at the returned design over the offsets (by SVD, or numpy_physics)."""
    from scipy.optimize import minimize

    physical = cost_name in _PHYSICAL_SENSES
    value, sense = (None, _PHYSICAL_SENSES[cost_name]) if physical else WORKSPACE_VALUES[cost_name]
    worst = cost_name != "conditioning_index"
    offsets = np.asarray(offsets, dtype=float)
    nominal = None if physics is None else physics.mass_kg * physics.gravity_m_s2 / 6
    with_physics = physical or leg_force_max is not None or frequency_min is not None

    def evaluate(design):
        M, legs, normals = numpy_poses(design, offsets)
        forces = frequency = None
        if with_physics:
            forces, frequency = numpy_physics(design, offsets, physics)
        with np.errstate(divide="ignore", invalid="ignore"):
            if cost_name == "worst_leg_force":  # the cost rows' numbers: +-f_i / F0
                logs = np.concatenate([forces, -forces], axis=1).ravel() / nominal
            elif physical:
                logs = np.log(frequency)
            else:
                logs = np.log(value(np.linalg.svd(M, compute_uv=False)))
        return np.nan_to_num(logs, nan=-1e3, neginf=-1e3, posinf=1e3), legs, normals, forces, frequency

    def constraints(x):
        design = x[:5]
        logs, legs, normals, forces, frequency = evaluate(design)
        rows = []
        if worst:
            rows.append(x[5] - logs if sense == "minimise" else logs - x[5])
        if leg_force_max is not None:
            rows.append(np.nan_to_num(1.0 - np.abs(forces).ravel() / leg_force_max, nan=-1e3, neginf=-1e3))
        if frequency_min is not None:
            with np.errstate(divide="ignore"):
                rows.append(np.nan_to_num(np.log(frequency / frequency_min), nan=-1e3, neginf=-1e3))
        lengths = np.linalg.norm(legs, axis=2)
        if stroke_ratio is not None:
            rows.append(stroke_ratio * lengths.min(axis=0) - lengths.max(axis=0))
        if leg_length is not None:
            rows += [(lengths - leg_length[0]).ravel(), (leg_length[1] - lengths).ravel()]
        if joint_angle_deg is not None:
            base, platform = joint_angle_deg
            if base is not None:
                rows.append((legs[:, :, 2] / lengths - np.cos(np.radians(base))).ravel())
            if platform is not None:
                cosine = np.einsum("nki,ni->nk", legs, normals) / lengths
                rows.append((cosine - np.cos(np.radians(platform))).ravel())
        if base_radius_max is not None:
            rows.append([base_radius_max - hexagon(design[0], design[1])[0]])
        return np.concatenate(rows) if rows else np.zeros(0)

    def objective(x):
        if worst:
            return x[5] if sense == "minimise" else -x[5]
        return -np.mean(np.exp(evaluate(x[:5])[0]))

    start = np.clip(np.asarray(start, dtype=float), lower, upper)
    bounds = list(zip(lower, upper))
    problem_constraints = [{"type": "ineq", "fun": constraints}]
    if gauge is not None:
        kind, radius = gauge
        sides = (2, 3) if kind == "platform_radius" else (0, 1)
        start = np.clip(start * radius / hexagon(start[sides[0]], start[sides[1]])[0], lower, upper)
        problem_constraints.append(
            {"type": "eq", "fun": lambda x: hexagon(x[sides[0]], x[sides[1]])[0] ** 2 - radius**2}
        )
    x0 = start
    if worst:
        logs = evaluate(start)[0]
        x0 = np.append(start, logs.max() if sense == "minimise" else logs.min())
        bounds.append((None, None))
    began = time.perf_counter()
    result = minimize(
        objective,
        x0,
        method="SLSQP",
        bounds=bounds,
        constraints=problem_constraints,
        options={"ftol": 1e-10, "maxiter": 500},
    )
    wall = time.perf_counter() - began
    design = np.clip(result.x[:5], lower, upper)
    if physical:
        forces, frequency = numpy_physics(design, offsets, physics)
        fun = float(np.abs(forces).max() if cost_name == "worst_leg_force" else frequency.min())
    else:
        fun = workspace_value(cost_name, np.linalg.svd(numpy_poses(design, offsets)[0], compute_uv=False))
    return BaselineResult("SLSQP", fun, design, bool(result.success), int(result.nfev), wall)
