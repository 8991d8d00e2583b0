"""Statics and dynamics of the platform in SI units: leg forces, stiffness, mass matrix, modes.

Conventions (docs/conventions.md): J_SI (6, 6) has rows [n_i, (R b_i) x n_i] with lengths in
metres; it maps the twist [v; w] of the platform centre (m/s, rad/s) to leg rates (m/s). Leg
forces f (6,) in N solve J_SI^T f = -[F; tau] for the load (F, tau) on the platform about its
centre; f_i > 0 pushes the platform away from A_i (compression). K = k J_SI^T J_SI, the
rigid-body mass matrix about the centre is
M_rb = [[m I, -m [r]x], [m [r]x, R I_c R^T + m [r]x^T [r]x]] with r = R c, and the natural
frequencies are sqrt(eig(K, M_rb)) / (2 pi): massless legs, no preload (geometric) term.

Numerics: everything is computed in design units, free of unit_m, k and m except through the
ratios that matter. With J (6, 6) = [n_i, (R b_i) x n_i] in design units (J_SI = J diag(I, u I)),
the leg forces solve J^T f = -[F; tau / u]; with J_c = [n_i, ((b_i - c) x R^T n_i)] (about the
com, platform axes) and W = (I_c / (m u^2))^(-1/2) (the inverse radius of gyration, design
units), eig(K, M_rb) = (k / m) sigma(G)^2 for G = [J_c,t, J_c,r W], since
M_rb = X^T diag(m I, R I_c R^T) X with X the shift of the twist to the com. An SVD of G gives
every frequency to eps sigma_max(G) / sigma_min(G) relative, and a singular pose (sigma_min(J)
<= SINGULAR_RTOL sigma_max(J)) is a result: leg forces inf, compliance inf (stiffness 0) along
the axes the null space reaches, first frequency 0 Hz (a mode without stiffness). No Cholesky
factor and no inverse of K are formed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cache

import casadi as ca
import numpy as np

from .geometry import semi_regular_joints
from .kinematics import legs
from .pose import split_pose


@dataclass(frozen=True)
class Physics:
    """Physical data of a hexapod and its payload.

    unit_m: metres per design unit; gravity_m_s2: along -z of the base frame; mass_kg: the
    moving mass (payload and platform plate together; legs massless); com (3,): centre of mass
    in the platform frame, design units; inertia_kgm2 (3, 3): about the centre of mass along the
    platform axes; wrenches: load cases [fx, fy, fz, mx, my, mz] (N, N m, base frame, at the
    platform centre), each added to the weight; leg_stiffness_N_per_m: axial stiffness of a leg.
    """

    unit_m: float = 1.0
    gravity_m_s2: float = 9.81
    mass_kg: float = 1.0
    com: tuple[float, float, float] = (0.0, 0.0, 0.0)
    inertia_kgm2: tuple[tuple[float, ...], ...] = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))
    wrenches: tuple[tuple[float, ...], ...] = field(default=())
    leg_stiffness_N_per_m: float = 1.0

    @property
    def load_cases(self) -> np.ndarray:
        """Extra wrenches (C, 6) of the load cases: case 0 is the weight alone (a zero wrench)."""
        return np.vstack([np.zeros((1, 6)), np.asarray(self.wrenches, dtype=float).reshape(-1, 6)])

    def parameters(self) -> dict[str, np.ndarray | float]:
        """The Functions' physical inputs by name (all but the wrench)."""
        return {
            "unit_m": self.unit_m,
            "gravity": self.gravity_m_s2,
            "mass": self.mass_kg,
            "com": np.asarray(self.com, dtype=float),
            "inertia": np.asarray(self.inertia_kgm2, dtype=float),
            "stiffness": self.leg_stiffness_N_per_m,
        }

    def to_config(self) -> dict:
        """The YAML form (JSON-safe)."""
        return {
            "unit_m": self.unit_m,
            "gravity_m_s2": self.gravity_m_s2,
            "payload": {
                "mass_kg": self.mass_kg,
                "com": list(self.com),
                "inertia_kgm2": [list(row) for row in self.inertia_kgm2],
            },
            "wrenches": [list(w) for w in self.wrenches],
            "leg_stiffness_N_per_m": self.leg_stiffness_N_per_m,
        }


def skew(vector):
    """[v]x (3, 3) with [v]x u = v x u; vector (3, 1) SX/DM."""
    return ca.vertcat(
        ca.horzcat(0, -vector[2], vector[1]),
        ca.horzcat(vector[2], 0, -vector[0]),
        ca.horzcat(-vector[1], vector[0], 0),
    )


PHYSICS_INPUTS = ("base", "platform", "pose", "unit_m", "gravity", "mass", "com", "inertia", "wrench", "stiffness")
PHYSICS_OUTPUTS = ("J_SI", "load", "leg_forces", "K", "M_rb", "J", "J_com", "load_scaled")


def _physics_expressions(base, platform, pose, unit_m, gravity, mass, com, inertia, wrench, stiffness):
    position, rotation = split_pose(pose)
    # the leg directions in design units: unit vectors do not depend on the unit of length
    _, _, units = legs(base, platform, position, rotation)
    arms = (rotation @ platform.T).T
    scaled = ca.horzcat(units, ca.vertcat(*[ca.cross(arms[i, :], units[i, :]) for i in range(6)]))
    jacobian = ca.horzcat(scaled[:, :3], scaled[:, 3:] * unit_m)
    # about the com in the platform axes: rows [n_i, (b_i - c) x R^T n_i] (design units)
    local = (rotation.T @ units.T).T
    about_com = ca.horzcat(units, ca.vertcat(*[ca.cross(platform[i, :] - com.T, local[i, :]) for i in range(6)]))
    arm = rotation @ com * unit_m  # r = R c (m)
    weight = ca.vertcat(0, 0, -mass * gravity)
    load = ca.vertcat(weight, ca.cross(arm, weight)) + wrench
    # T^-1 load = [F; tau / u]: the torque of the weight in N times design units, no unit_m
    load_scaled = ca.vertcat(weight, ca.cross(rotation @ com, weight)) + ca.vertcat(wrench[:3], wrench[3:] / unit_m)
    forces = ca.solve(jacobian.T, -load)
    stiffness_matrix = stiffness * (jacobian.T @ jacobian)
    cross = skew(arm)
    rotational = rotation @ inertia @ rotation.T + mass * (cross.T @ cross)
    mass_matrix = ca.vertcat(
        ca.horzcat(mass * ca.DM.eye(3), -mass * cross),
        ca.horzcat(mass * cross, rotational),
    )
    outputs = (jacobian, load, forces, stiffness_matrix, mass_matrix, scaled, about_com, load_scaled)
    # dense outputs: numpy buffers of mapped evaluations hold every entry, structural zeros too
    return tuple(ca.densify(e) for e in outputs)


def _symbols():
    return {
        "base": ca.SX.sym("base", 6, 3),
        "platform": ca.SX.sym("platform", 6, 3),
        "pose": ca.SX.sym("pose", 6),
        "unit_m": ca.SX.sym("unit_m"),
        "gravity": ca.SX.sym("gravity"),
        "mass": ca.SX.sym("mass"),
        "com": ca.SX.sym("com", 3),
        "inertia": ca.SX.sym("inertia", 3, 3),
        "wrench": ca.SX.sym("wrench", 6),
        "stiffness": ca.SX.sym("stiffness"),
    }


@cache
def general_physics() -> ca.Function:
    """Function(base (6,3), platform (6,3), pose (6), unit_m, gravity, mass, com (3), inertia (3,3),
    wrench (6), stiffness) -> J_SI (6,6), load (6) = -J_SI^T f, leg_forces (6) N, K (6,6) SI, M_rb (6,6) SI,
    J (6,6) and J_com (6,6) in design units (module docstring), load_scaled (6) = [F; tau / unit_m].

    Joints, pose position and com in design units (times unit_m: metres); the load is the weight
    at the com plus `wrench` (N, N m at the platform centre, base frame).
    """
    symbols = _symbols()
    outputs = _physics_expressions(*(symbols[name] for name in PHYSICS_INPUTS))
    return ca.Function(
        "general_physics", [symbols[n] for n in PHYSICS_INPUTS], list(outputs), list(PHYSICS_INPUTS), PHYSICS_OUTPUTS
    )


@cache
def semi_regular_physics() -> ca.Function:
    """As `general_physics` with design (5) = [a1, a2, b1, b2, zp] in place of base and platform."""
    symbols = _symbols()
    design = ca.SX.sym("design", 5)
    symbols["base"], symbols["platform"] = semi_regular_joints(design)
    outputs = _physics_expressions(*(symbols[name] for name in PHYSICS_INPUTS))
    names = ("design",) + PHYSICS_INPUTS[2:]
    inputs = [design] + [symbols[n] for n in PHYSICS_INPUTS[2:]]
    return ca.Function("semi_regular_physics", inputs, list(outputs), list(names), PHYSICS_OUTPUTS)


@dataclass(frozen=True)
class PosePhysics:
    """SI indices at one pose: J_SI (6, 6), leg_forces_N (C, 6) per load case (case 0 the weight
    alone), stiffness_SI (6, 6) K, mass_matrix (6, 6) M_rb, natural_frequencies_hz (6,) ascending,
    least stiffness along x, y, z (N/m, 1 / (K^-1)_ii). singular: J_SI is singular at the pose
    (forces inf, stiffness 0 along the axes of infinite compliance, first frequency 0 Hz)."""

    jacobian_SI: np.ndarray
    leg_forces_N: np.ndarray
    stiffness_SI: np.ndarray
    mass_matrix: np.ndarray
    natural_frequencies_hz: np.ndarray
    translational_stiffness_N_per_m: np.ndarray
    singular: bool = False

    def to_json(self) -> dict:
        """The indices as lists of floats; non-finite ones stay inf / nan (the caller's JSON writer
        nulls and names them) and `physics_singular` says why."""
        return {
            "physics_singular": self.singular,
            "leg_forces_N": self.leg_forces_N.tolist(),
            "stiffness_SI": self.stiffness_SI.tolist(),
            "mass_matrix_SI": self.mass_matrix.tolist(),
            "natural_frequencies_hz": self.natural_frequencies_hz.tolist(),
            "translational_stiffness_N_per_m": self.translational_stiffness_N_per_m.tolist(),
        }


#: J counts as singular at or below this ratio of its singular values (as model.indices for M):
#: leg forces are then not defined (inf), the compliance is infinite along the null directions.
SINGULAR_RTOL = 1e-12
#: A null direction of J reaches an axis x, y or z when its component there exceeds this.
NULL_REACH = 1e-8


def inverse_gyration(physics: Physics) -> np.ndarray:
    """W (3, 3) = (I_c / (m unit_m^2))^(-1/2): the inverse radii of gyration about the com along
    the platform axes, 1 / design unit (symmetric; the config admits moments that keep it finite)."""
    ratio = np.asarray(physics.inertia_kgm2, dtype=float) / physics.mass_kg / physics.unit_m**2
    moments, axes = np.linalg.eigh(0.5 * (ratio + ratio.T))
    return (axes / np.sqrt(moments)) @ axes.T


def indices_from_outputs(out: dict[str, np.ndarray], physics: Physics) -> dict[str, np.ndarray]:
    """Leg forces (N, C, 6), K (N, 6, 6), frequencies (N, 6), translational stiffness (N, 3) and
    singular (N,) from the physics Function's outputs at N poses (name -> (N, rows, cols)), by the
    scaled forms of the module docstring. A pose whose J is not finite gets nan throughout."""
    scaled, about_com = np.asarray(out["J"]), np.asarray(out["J_com"])
    count = len(scaled)
    cases = physics.load_cases.copy()
    cases[:, 3:] /= physics.unit_m
    loads = np.asarray(out["load_scaled"]).reshape(count, 1, 6) + cases[None, :, :]
    finite = np.all(np.isfinite(scaled), axis=(1, 2)) & np.all(np.isfinite(about_com), axis=(1, 2))
    forces = np.full(loads.shape, math.nan)
    frequencies = np.full((count, 6), math.nan)
    translational = np.full((count, 3), math.nan)
    singular = ~finite
    if finite.any():
        _, sigma, vt = np.linalg.svd(scaled[finite])
        null = sigma <= SINGULAR_RTOL * sigma[:, :1]
        singular[finite] = null[:, -1]
        # (K^-1)_ii k = sum_j (V_ij / sigma_j)^2 (J = U S V^T); a null direction counts as sigma_j = 0
        # where it reaches axis i, and not at all where it does not
        reach = np.abs(vt[:, :, :3]) > NULL_REACH
        with np.errstate(divide="ignore", over="ignore", invalid="ignore"):
            shares = (vt[:, :, :3] / sigma[:, :, None]) ** 2
        shares = np.where(null[:, :, None], np.where(reach, math.inf, 0.0), shares)
        compliance = shares.sum(axis=1)
        translational[finite] = physics.leg_stiffness_N_per_m / compliance
        frequencies[finite] = _frequencies(about_com[finite], physics)
        rows = np.flatnonzero(finite)
        # each free motion (a null direction of J, and so of G) is a mode without stiffness: 0 Hz
        frequencies[finite] = np.where(np.arange(6) < null.sum(axis=1)[:, None], 0.0, frequencies[finite])
        forces[rows[null[:, -1]]] = math.inf
        regular = rows[~null[:, -1]]
        if len(regular):
            transposed = np.swapaxes(scaled[regular], 1, 2)
            forces[regular] = np.swapaxes(np.linalg.solve(transposed, -np.swapaxes(loads[regular], 1, 2)), 1, 2)
    si = np.asarray(out["J_SI"])
    stiffness = physics.leg_stiffness_N_per_m * np.swapaxes(si, 1, 2) @ si
    return {
        "leg_forces": forces,
        "stiffness": stiffness,
        "frequencies": frequencies,
        "translational_stiffness": translational,
        "singular": singular,
    }


def _frequencies(about_com: np.ndarray, physics: Physics) -> np.ndarray:
    """(N, 6) natural frequencies (Hz, ascending) sqrt(k / m) sigma(G) / (2 pi) from J_com (N, 6, 6)."""
    weighted = np.concatenate([about_com[:, :, :3], about_com[:, :, 3:] @ inverse_gyration(physics)], axis=2)
    sigma = np.linalg.svd(weighted, compute_uv=False)[:, ::-1]
    return math.sqrt(physics.leg_stiffness_N_per_m / physics.mass_kg) * sigma / (2.0 * math.pi)


def _pose_physics(out: dict, physics: Physics) -> PosePhysics:
    """The PosePhysics of one pose from the Function's outputs there (DM)."""
    stacked = {name: np.array(value)[None] for name, value in out.items()}
    stacks = indices_from_outputs(stacked, physics)
    return PosePhysics(
        stacked["J_SI"][0],
        stacks["leg_forces"][0],
        stacks["stiffness"][0],
        stacked["M_rb"][0],
        stacks["frequencies"][0],
        stacks["translational_stiffness"][0],
        bool(stacks["singular"][0]),
    )


def evaluate_physics(base: np.ndarray, platform: np.ndarray, pose, physics: Physics) -> PosePhysics:
    """Indices at an absolute pose (6,) (design units, radians) of a 6-6 architecture:
    base (6, 3), platform (6, 3) in design units."""
    out = general_physics()(
        base=base, platform=platform, pose=np.asarray(pose, dtype=float), wrench=np.zeros(6), **physics.parameters()
    )
    return _pose_physics(out, physics)


def evaluate_design_physics(design, pose, physics: Physics) -> PosePhysics:
    """`evaluate_physics` for a semi-regular design (5,) at an absolute pose (6,)."""
    out = semi_regular_physics()(
        design=np.asarray(design, dtype=float),
        pose=np.asarray(pose, dtype=float),
        wrench=np.zeros(6),
        **physics.parameters(),
    )
    return _pose_physics(out, physics)
