"""An independent numpy model of the manipulator, written from CONVENTIONS.md for the tests.

It shares no code with stewart_opt: joint layout, barycentric coefficients, leg lengths and
the rigid distances are computed here from scratch, so tests can check the toolbox against it.
"""

from __future__ import annotations

import itertools

import numpy as np
from scipy.optimize import minimize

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


# --- arbitrary poses and general 6-6 architectures ---------------------------------------


def world_joints(platform: np.ndarray, pose) -> np.ndarray:
    """Platform joints (6, 3) in the base frame at pose [x, y, z, roll, pitch, yaw] (radians)."""
    return np.asarray(pose[:3]) + platform @ rotation(*pose[3:]).T


def leg_vectors(base: np.ndarray, platform: np.ndarray, pose) -> np.ndarray:
    """B_i - A_i (6, 3) in the base frame."""
    return world_joints(platform, pose) - base


def pose_M(base: np.ndarray, platform: np.ndarray, points_xy: np.ndarray, pose) -> np.ndarray:
    """M (9, 9) at any pose; the points T' lie in the platform joints' plane z = platform[0, 2]."""
    points = np.hstack([points_xy, np.full((3, 1), platform[0, 2])])
    q = world_joints(points, pose).ravel()
    return analytic_M(q, base, barycentric(platform[:, :2], points_xy))


def pose_q_and_k(base: np.ndarray, platform: np.ndarray, points_xy: np.ndarray, pose):
    """(q (9,), k (6, 3)) for `finite_difference_jacobian`, T' in the joints' plane."""
    points = np.hstack([points_xy, np.full((3, 1), platform[0, 2])])
    return world_joints(points, pose).ravel(), barycentric(platform[:, :2], points_xy)


def pose_J(base: np.ndarray, platform: np.ndarray, pose, length: float) -> np.ndarray:
    """J (6, 6) at any pose: rows [n_i, ((R b_i) x n_i) / L]."""
    legs = leg_vectors(base, platform, pose)
    units = legs / np.linalg.norm(legs, axis=1, keepdims=True)
    arms = platform @ rotation(*pose[3:]).T
    return np.hstack([units, np.cross(arms, units) / length])


def joint_angles_deg(base: np.ndarray, platform: np.ndarray, pose) -> tuple[np.ndarray, np.ndarray]:
    """(angle of each leg to the base z axis, angle to the platform normal R e_z), degrees (6,)."""
    legs = leg_vectors(base, platform, pose)
    lengths = np.linalg.norm(legs, axis=1)
    normal = rotation(*pose[3:])[:, 2]
    return np.degrees(np.arccos(legs[:, 2] / lengths)), np.degrees(np.arccos(legs @ normal / lengths))


def general_architecture() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """An irregular 6-6 example: (base (6, 3), platform (6, 3), points T' (3, 2)), no symmetry."""
    base_azimuths = np.radians([-17.0, 23.0, 101.0, 139.0, 222.0, 268.0])
    base_radii = np.array([2.1, 1.9, 2.3, 2.0, 1.8, 2.2])
    platform_azimuths = np.radians([-55.0, 61.0, 70.0, 176.0, 190.0, 302.0])
    platform_radii = np.array([1.0, 1.2, 0.9, 1.1, 1.05, 0.95])
    base = np.column_stack([base_radii * np.cos(base_azimuths), base_radii * np.sin(base_azimuths), np.zeros(6)])
    platform = np.column_stack(
        [platform_radii * np.cos(platform_azimuths), platform_radii * np.sin(platform_azimuths), np.zeros(6)]
    )
    points = np.array([[0.3, -0.5], [0.4, 0.6], [-0.7, 0.1]])
    return base, platform, points


def cubic_configuration(edge: float) -> tuple[np.ndarray, np.ndarray, float]:
    """The cubic hexapod: legs along six edges of a cube of edge D, its diagonal vertical.

    Returns (base (6, 3), platform (6, 3) in a platform frame at the cube centre, height of
    the cube centre above the base plane). The base joints are the three cube vertices next
    to the lowest one, the platform joints the three next to the highest; each leg is an
    edge joining the two sets, so the legs are mutually orthogonal in pairs of parallel ones.
    """
    # rows: an orthonormal frame with the cube diagonal (1, 1, 1) as its z axis
    frame = np.array([[1, -1, 0] / np.sqrt(2), [1, 1, -2] / np.sqrt(6), [1, 1, 1] / np.sqrt(3)])
    d = edge
    lower = {"x": np.array([d, 0, 0]), "y": np.array([0, d, 0]), "z": np.array([0, 0, d])}
    upper = {"xy": np.array([d, d, 0]), "xz": np.array([d, 0, d]), "yz": np.array([0, d, d])}
    legs = [("x", "xy"), ("x", "xz"), ("y", "yz"), ("y", "xy"), ("z", "xz"), ("z", "yz")]
    base_origin = sum(lower.values()) / 3
    centre = np.full(3, d / 2)
    base = np.array([frame @ (lower[a] - base_origin) for a, _ in legs])
    platform = np.array([frame @ (upper[b] - centre) for _, b in legs])
    return base, platform, float((frame @ (centre - base_origin))[2])


def segment_distance_sampled(p0, p1, q0, q1, count: int = 2001) -> float:
    """Least distance between two segments over a dense grid of points on each (an upper bound
    that converges to the exact distance as count grows)."""
    s = np.linspace(0.0, 1.0, count)[:, None]
    first = p0 + s * (np.asarray(p1) - p0)
    second = q0 + s * (np.asarray(q1) - q0)
    best = np.inf
    for chunk in np.array_split(first, 20):
        best = min(best, float(np.sqrt(((chunk[:, None, :] - second[None, :, :]) ** 2).sum(-1)).min()))
    return best


# --- statics and dynamics in SI units ---------------------------------------------------------


def _leg_lengths_complex(base, platform, position, rotation_matrix):
    """Leg lengths (6,) for complex-valued position (3,) and rotation (3, 3) (complex-step use)."""
    legs = position + platform @ rotation_matrix.T - base
    return np.sqrt(np.sum(legs * legs, axis=1))  # no abs: complex-step differentiable


def twist_jacobian_complex_step(base, platform, pose, step: float = 1e-30) -> np.ndarray:
    """d(leg lengths) / d(twist [v; w] of the platform centre) (6, 6) by complex steps.

    A translation moves the centre; a rotation w eps turns the platform about its centre,
    R -> (I + eps [w]x) R to first order. Exact to rounding, sharing nothing with J's formula.
    """
    position, rot = np.asarray(pose[:3], dtype=complex), rotation(*pose[3:]).astype(complex)
    columns = []
    for j in range(6):
        p, r = position.copy(), rot.copy()
        if j < 3:
            p[j] += 1j * step
        else:
            axis = np.zeros(3)
            axis[j - 3] = 1.0
            r = (np.eye(3) + 1j * step * _skew(axis)) @ rot
        columns.append(_leg_lengths_complex(base, platform, p, r).imag / step)
    return np.array(columns).T


def _skew(v) -> np.ndarray:
    return np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])


def rigid_body_mass_matrix(mass: float, arm: np.ndarray, inertia_base: np.ndarray) -> np.ndarray:
    """M_rb (6, 6) as the Hessian of the kinetic energy in the twist of the platform centre:
    T = m |v + w x r|^2 / 2 + w^T I w / 2 (r the centre-to-com arm, I about the com, base axes),
    a quadratic form recovered by polarisation."""

    def energy(twist):
        v, w = twist[:3], twist[3:]
        velocity = v + np.cross(w, arm)
        return 0.5 * mass * velocity @ velocity + 0.5 * w @ inertia_base @ w

    eye = np.eye(6)
    hessian = np.zeros((6, 6))
    for i in range(6):
        for j in range(6):
            hessian[i, j] = energy(eye[i] + eye[j]) - energy(eye[i]) - energy(eye[j])
    # T(e_i + e_j) - T(e_i) - T(e_j) = e_i^T M e_j for a quadratic form T = x^T M x / 2
    return hessian


def physics_reference(base, platform, pose, unit, gravity, mass, com, inertia, wrenches, stiffness):
    """(leg forces (C, 6), K (6, 6), M_rb (6, 6), frequencies (6,) Hz) in SI units.

    Lengths (base, platform, pose position, com) in design units times `unit` metres. Forces
    from equilibrium of the platform with the legs' axial forces: sum f_i n_i + F = 0 and
    sum (R b_i) x f_i n_i + tau = 0, with the leg directions from the complex-step Jacobian.
    """
    pose = np.asarray(pose, dtype=float)
    si_pose = np.concatenate([pose[:3] * unit, pose[3:]])
    jac = twist_jacobian_complex_step(base * unit, platform * unit, si_pose)
    rot = rotation(*pose[3:])
    arm = rot @ np.asarray(com) * unit
    weight = np.array([0.0, 0.0, -mass * gravity])
    forces = []
    for extra in [np.zeros(6)] + [np.asarray(w, dtype=float) for w in wrenches]:
        load = np.concatenate([weight, np.cross(arm, weight)]) + extra
        forces.append(np.linalg.lstsq(jac.T, -load, rcond=None)[0])
    stiffness_matrix = stiffness * jac.T @ jac
    mass_matrix = rigid_body_mass_matrix(mass, arm, rot @ np.asarray(inertia) @ rot.T)
    eigenvalues = np.linalg.eigvals(np.linalg.solve(mass_matrix, stiffness_matrix))
    frequencies = np.sort(np.sqrt(np.abs(eigenvalues.real))) / (2 * np.pi)
    return np.array(forces), stiffness_matrix, mass_matrix, frequencies


#: A run config's physics block for the small physics tests: a 40 kg payload above the platform,
#: one load case and stiff legs, in a unit of 0.1 m.
PHYSICS_BLOCK = {
    "unit_m": 0.1,
    "payload": {"mass_kg": 40, "com": [0, 0, 0.3], "inertia_kgm2": [0.4, 0.4, 0.6]},
    "wrenches": [[0, 60, -100, 2, 0, 0]],
    "leg_stiffness_N_per_m": 2.0e7,
}


def physics_of(base, platform, pose, physics):
    """`physics_reference` with its SI inputs read off a physics block (any object with unit_m,
    gravity_m_s2, mass_kg, com, inertia_kgm2, wrenches and leg_stiffness_N_per_m)."""
    return physics_reference(
        base,
        platform,
        pose,
        physics.unit_m,
        physics.gravity_m_s2,
        physics.mass_kg,
        physics.com,
        physics.inertia_kgm2,
        physics.wrenches,
        physics.leg_stiffness_N_per_m,
    )


def pose_singular_values(design, offset) -> np.ndarray:
    """Singular values of M at an offset (6,) from the design's neutral pose (T at B_1, B_3, B_5)."""
    base, platform = joints(design)
    pose = np.asarray(offset, dtype=float) + [0, 0, design[4], 0, 0, 0]
    return np.linalg.svd(pose_M(base, platform, platform[[0, 2, 4], :2], pose), compute_uv=False)


def sampled_M_extremes(design, low, high, count=1500, seed=11) -> dict:
    """Extremes of the reference model at the vertices and random poses, cond also after local maximisation."""
    low, high = np.asarray(low, float), np.asarray(high, float)
    vertices = np.array(list(itertools.product(*[sorted({a, b}) for a, b in zip(low, high)])))
    poses = np.vstack([vertices, np.random.default_rng(seed).uniform(low, high, size=(count, 6))])
    sigma = np.array([pose_singular_values(design, p) for p in poses])
    cond = sigma[:, 0] / sigma[:, -1]
    active = high > low

    def negative_cond(x):
        offset = low.copy()
        offset[active] = x
        s = pose_singular_values(design, offset)
        return -s[0] / s[-1]

    worst = cond.max()
    for start in poses[np.argsort(cond)[-2:]]:
        found = minimize(negative_cond, start[active], method="L-BFGS-B", bounds=list(zip(low[active], high[active])))
        worst = max(worst, -found.fun)
    return {"sigma_max": sigma[:, 0].max(), "sigma_min": sigma[:, -1].min(), "cond": worst}
