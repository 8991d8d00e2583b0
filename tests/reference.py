"""An independent numpy model of the manipulator, written from CONVENTIONS.md for the tests.

It shares no code with stewart_opt: joint layout, barycentric coefficients, leg lengths and
the rigid distances are computed here from scratch, so tests can check the toolbox against it.
"""

from __future__ import annotations

import numpy as np

DEG = np.pi / 180.0


def hexagon(long_side: float, short_side: float) -> tuple[float, float]:
    """(circumradius, central angle of the short side in rad) of a semi-regular hexagon."""
    radius = np.sqrt((long_side**2 + long_side * short_side + short_side**2) / 3.0)
    # chord = 2 R sin(theta / 2) for the short side
    theta_short = 2 * np.arcsin(min(1.0, short_side / (2 * radius))) if radius > 0 else 120 * DEG
    return radius, theta_short


def joints(design) -> tuple[np.ndarray, np.ndarray]:
    """(base (6, 3), platform (6, 3) in the platform frame) from [a1, a2, b1, b2, zp]."""
    a1, a2, b1, b2, _ = design
    ra, tha2 = hexagon(a1, a2)
    rb, thb2 = hexagon(b1, b2)
    base, platform = [], []
    for k in range(3):
        for phi_a, phi_b in (
            (120 * k * DEG - tha2 / 2, (120 * k - 60) * DEG + thb2 / 2),
            (120 * k * DEG + tha2 / 2, (120 * k + 60) * DEG - thb2 / 2),
        ):
            base.append([ra * np.cos(phi_a), ra * np.sin(phi_a), 0.0])
            platform.append([rb * np.cos(phi_b), rb * np.sin(phi_b), 0.0])
    return np.array(base), np.array(platform)


def rotation(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """Rz(yaw) Ry(pitch) Rx(roll)."""
    cr, sr, cp, sp, cy, sy = np.cos(roll), np.sin(roll), np.cos(pitch), np.sin(pitch), np.cos(yaw), np.sin(yaw)
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return rz @ ry @ rx


def barycentric(platform_xy: np.ndarray, points_xy: np.ndarray) -> np.ndarray:
    """k (6, 3): solve [T1 T2 T3; 1 1 1] k_i = [B_i; 1] for each joint."""
    system = np.vstack([points_xy.T, np.ones(3)])
    return np.linalg.solve(system, np.vstack([platform_xy.T, np.ones(len(platform_xy))])).T


def lengths_map(q: np.ndarray, base: np.ndarray, k: np.ndarray) -> np.ndarray:
    """q = [t1; t2; t3] (9,) -> [lambda_1..6, |t1-t2|, |t2-t3|, |t3-t1|] (9,)."""
    t = q.reshape(3, 3)
    joints_world = k @ t
    legs = np.linalg.norm(joints_world - base, axis=1)
    distances = [np.linalg.norm(t[0] - t[1]), np.linalg.norm(t[1] - t[2]), np.linalg.norm(t[2] - t[0])]
    return np.concatenate([legs, distances])


def finite_difference_jacobian(q: np.ndarray, base: np.ndarray, k: np.ndarray, step: float = 1e-6) -> np.ndarray:
    """Central differences of `lengths_map` at q: (9, 9)."""
    columns = []
    for j in range(9):
        dq = np.zeros(9)
        dq[j] = step
        columns.append((lengths_map(q + dq, base, k) - lengths_map(q - dq, base, k)) / (2 * step))
    return np.array(columns).T


def analytic_M(q: np.ndarray, base: np.ndarray, k: np.ndarray) -> np.ndarray:
    """M by the closed form of CONVENTIONS.md, for the cost checks (independent of stewart_opt)."""
    t = q.reshape(3, 3)
    legs = k @ t - base
    units = legs / np.linalg.norm(legs, axis=1, keepdims=True)
    M = np.zeros((9, 9))
    for i in range(6):
        for j in range(3):
            M[i, 3 * j : 3 * j + 3] = k[i, j] * units[i]
    for row, (a, b) in enumerate(((0, 1), (1, 2), (2, 0))):
        e = (t[a] - t[b]) / np.linalg.norm(t[a] - t[b])
        M[6 + row, 3 * a : 3 * a + 3] = e
        M[6 + row, 3 * b : 3 * b + 3] = -e
    return M


def neutral_M(design, joints_for_points=(1, 3, 5)) -> np.ndarray:
    """M at the neutral pose with T = the given platform joints."""
    base, platform = joints(design)
    points = platform[[j - 1 for j in joints_for_points], :2]
    k = barycentric(platform[:, :2], points)
    q = np.concatenate([[x, y, design[4]] for x, y in points])
    return analytic_M(q, base, k)


def singular_values(design) -> np.ndarray:
    return np.linalg.svd(neutral_M(design), compute_uv=False)


def classical_J(design, length: float) -> np.ndarray:
    """J (6, 6) at the neutral pose: rows [n_i, (b_i x n_i) / L]."""
    base, platform = joints(design)
    world = platform + np.array([0, 0, design[4]])
    legs = world - base
    units = legs / np.linalg.norm(legs, axis=1, keepdims=True)
    return np.hstack([units, np.cross(platform, units) / length])


COST_VALUES = {
    "condition_number": lambda s: s[0] / s[-1],
    "determinant": lambda s: float(np.prod(s)),
    "mean_singular_value": lambda s: float(np.mean(s)),
    "min_singular_value": lambda s: float(s[-1]),
}
MINIMISED = {"condition_number"}
