"""Statics and dynamics of the platform in SI units: leg forces, stiffness, mass matrix, modes.

Conventions (docs/conventions.md): J_SI (6, 6) has rows [n_i, (R b_i) x n_i] with lengths in
metres; it maps the twist [v; w] of the platform centre (m/s, rad/s) to leg rates (m/s). Leg
forces f (6,) in N solve J_SI^T f = -[F; tau] for the load (F, tau) on the platform about its
centre; f_i > 0 pushes the platform away from A_i (compression). K = k J_SI^T J_SI, the
rigid-body mass matrix about the centre is
M_rb = [[m I, -m [r]x], [m [r]x, R I_c R^T + m [r]x^T [r]x]] with r = R c, and the natural
frequencies are sqrt(eig(K, M_rb)) / (2 pi): massless legs, no preload (geometric) term.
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
PHYSICS_OUTPUTS = ("J_SI", "load", "leg_forces", "K", "M_rb")


def _physics_expressions(base, platform, pose, unit_m, gravity, mass, com, inertia, wrench, stiffness):
    position, rotation = split_pose(pose)
    _, _, units = legs(base * unit_m, platform * unit_m, position * unit_m, rotation)
    arms = (rotation @ (platform * unit_m).T).T
    jacobian = ca.horzcat(units, ca.vertcat(*[ca.cross(arms[i, :], units[i, :]) for i in range(6)]))
    arm = rotation @ com * unit_m  # r = R c (m)
    weight = ca.vertcat(0, 0, -mass * gravity)
    load = ca.vertcat(weight, ca.cross(arm, weight)) + wrench
    forces = ca.solve(jacobian.T, -load)
    stiffness_matrix = stiffness * (jacobian.T @ jacobian)
    cross = skew(arm)
    rotational = rotation @ inertia @ rotation.T + mass * (cross.T @ cross)
    mass_matrix = ca.vertcat(
        ca.horzcat(mass * ca.DM.eye(3), -mass * cross),
        ca.horzcat(mass * cross, rotational),
    )
    # dense outputs: numpy buffers of mapped evaluations hold every entry, structural zeros too
    return tuple(ca.densify(e) for e in (jacobian, load, forces, stiffness_matrix, mass_matrix))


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
    wrench (6), stiffness) -> J_SI (6,6), load (6) = -J_SI^T f, leg_forces (6) N, K (6,6) SI, M_rb (6,6) SI.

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
    alone), stiffness_SI (6, 6) K, mass_matrix (6, 6) M_rb, natural_frequencies_hz (6,) ascending
    (inf where M_rb is singular, nan where J_SI is), least stiffness along x, y, z (N/m, 1 / (K^-1)_ii)."""

    jacobian_SI: np.ndarray
    leg_forces_N: np.ndarray
    stiffness_SI: np.ndarray
    mass_matrix: np.ndarray
    natural_frequencies_hz: np.ndarray
    translational_stiffness_N_per_m: np.ndarray

    def to_json(self) -> dict:
        return {
            "leg_forces_N": _json(self.leg_forces_N),
            "stiffness_SI": _json(self.stiffness_SI),
            "mass_matrix_SI": _json(self.mass_matrix),
            "natural_frequencies_hz": _json(self.natural_frequencies_hz),
            "translational_stiffness_N_per_m": _json(self.translational_stiffness_N_per_m),
        }


def _json(array: np.ndarray):
    """A numpy array as nested lists of floats; non-finite entries as None (JSON null)."""
    if np.ndim(array) == 0:
        value = float(array)
        return value if math.isfinite(value) else None
    return [_json(item) for item in array]


#: J_SI counts as singular below this ratio of its singular values: leg forces and the
#: translational stiffness are then not defined (inf / 0).
SINGULAR_RTOL = 1e-12


def natural_frequencies(stiffness: np.ndarray, mass_matrix: np.ndarray) -> np.ndarray:
    """sqrt(eig(K, M_rb)) / (2 pi), Hz, ascending; K (..., 6, 6) symmetric PSD, M_rb (..., 6, 6) symmetric PD."""
    # M_rb = L L^T (Cholesky) turns K v = lambda M_rb v into the symmetric L^-1 K L^-T
    lower = np.linalg.cholesky(mass_matrix)
    half = np.linalg.solve(lower, stiffness)
    reduced = np.linalg.solve(lower, np.swapaxes(half, -1, -2))
    eigenvalues = np.linalg.eigvalsh(0.5 * (reduced + np.swapaxes(reduced, -1, -2)))
    return np.sqrt(np.clip(eigenvalues, 0.0, None)) / (2.0 * math.pi)


def _regular(matrices: np.ndarray, rtol: float) -> np.ndarray:
    """(N,) whether each of the stack (N, n, n) is finite with sigma_min > rtol sigma_max."""
    finite = np.all(np.isfinite(matrices), axis=(1, 2))
    regular = np.zeros(len(matrices), dtype=bool)
    if finite.any():
        sigma = np.linalg.svd(matrices[finite], compute_uv=False)
        regular[finite] = sigma[:, -1] > rtol * sigma[:, 0]
    return regular


def indices_from_stacks(jacobians, weight_loads, mass_matrices, physics: Physics) -> dict[str, np.ndarray]:
    """Leg forces (N, C, 6), K (N, 6, 6), frequencies (N, 6), translational stiffness (N, 3) from
    J_SI (N, 6, 6), the weight's load (N, 6) and M_rb (N, 6, 6) at N poses. Where J_SI is singular:
    forces inf and stiffness 0; where K or M_rb is not finite: frequencies nan."""
    jacobians, weight_loads = np.asarray(jacobians), np.asarray(weight_loads)
    count = len(jacobians)
    loads = weight_loads[:, None, :] + physics.load_cases[None, :, :]
    forces = np.full(loads.shape, math.inf)
    regular = _regular(jacobians, SINGULAR_RTOL)
    if regular.any():
        transposed = np.swapaxes(jacobians[regular], 1, 2)
        forces[regular] = np.swapaxes(np.linalg.solve(transposed, -np.swapaxes(loads[regular], 1, 2)), 1, 2)
    stiffness = physics.leg_stiffness_N_per_m * np.swapaxes(jacobians, 1, 2) @ jacobians
    frequencies = np.full((count, 6), math.nan)
    usable = np.all(np.isfinite(stiffness), axis=(1, 2)) & np.all(np.isfinite(mass_matrices), axis=(1, 2))
    if usable.any():
        frequencies[usable] = natural_frequencies(stiffness[usable], np.asarray(mass_matrices)[usable])
    translational = np.zeros((count, 3))
    if regular.any():
        compliance = np.linalg.inv(stiffness[regular])
        translational[regular] = 1.0 / np.diagonal(compliance, axis1=1, axis2=2)[:, :3]
    return {
        "leg_forces": forces,
        "stiffness": stiffness,
        "frequencies": frequencies,
        "translational_stiffness": translational,
    }


def _pose_physics(outputs: dict, physics: Physics, row: int = 0) -> PosePhysics:
    jacobian, load, mass_matrix = (np.asarray(outputs[n])[row : row + 1] for n in ("J_SI", "load", "M_rb"))
    stacks = indices_from_stacks(jacobian, load.reshape(1, 6), mass_matrix, physics)
    return PosePhysics(
        jacobian[0],
        stacks["leg_forces"][0],
        stacks["stiffness"][0],
        mass_matrix[0],
        stacks["frequencies"][0],
        stacks["translational_stiffness"][0],
    )


def evaluate_physics(base: np.ndarray, platform: np.ndarray, pose, physics: Physics) -> PosePhysics:
    """Indices at an absolute pose (6,) (design units, radians) of a 6-6 architecture:
    base (6, 3), platform (6, 3) in design units."""
    out = general_physics()(
        base=base, platform=platform, pose=np.asarray(pose, dtype=float), wrench=np.zeros(6), **physics.parameters()
    )
    return _pose_physics({name: np.array(value)[None] for name, value in out.items()}, physics)


def evaluate_design_physics(design, pose, physics: Physics) -> PosePhysics:
    """`evaluate_physics` for a semi-regular design (5,) at an absolute pose (6,)."""
    out = semi_regular_physics()(
        design=np.asarray(design, dtype=float),
        pose=np.asarray(pose, dtype=float),
        wrench=np.zeros(6),
        **physics.parameters(),
    )
    return _pose_physics({name: np.array(value)[None] for name, value in out.items()}, physics)
