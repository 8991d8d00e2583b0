"""Leg-force and natural-frequency limits at every pose of a workspace, as smooth NLP rows.

With T = diag(I, u I) (u metres per NLP length unit) and J_SI the SI Jacobian:
- leg forces: per pose and load case slack u_f = f / F with J_SI^T u_f = -load / F (six
  bilinear equalities; the forces are determined by the design) and the box bound
  -1 <= u_f <= 1, i.e. |f_i| <= F, no inverse of J;
- first natural frequency >= f_min: lambda_1(K, M_rb) >= (2 pi f_min)^2 iff
  K - lambda M_rb >= 0, written congruence-scaled as T^-1 (K / k - lambda M_rb / k) T^-1 >= 0
  (translational and rotational blocks of one order) with a slack Cholesky factor (psd.py).
Violations from the numeric model (model/workspace_physics.py) verify them.
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np

from ...model.limits import PhysicalLimits
from ...model.physics import Physics, semi_regular_physics
from ...model.workspace_physics import physics_over_poses
from . import factorisation as fz
from .psd import psd_constraint


def pose_physics(physics: Physics, design, offset, scale: float):
    """(J_SI (6, 6), loads (6, C) one column per load case, M_rb (6, 6), T^-1 (6, 6)) as SX of the
    NLP's design (5,) and offset (6,), lengths in the NLP's unit (`scale` user units each)."""
    unit = physics.unit_m * scale  # metres per NLP length unit
    parameters = physics.parameters() | {"unit_m": unit, "com": np.asarray(physics.com) / scale}
    pose = offset + ca.vertcat(0, 0, design[4], 0, 0, 0)
    out = semi_regular_physics()(design=design, pose=pose, wrench=np.zeros(6), **parameters)
    loads = ca.horzcat(*[out["load"] + ca.DM(w) for w in physics.load_cases])
    inverse_t = ca.diag(ca.DM([1, 1, 1, 1 / unit, 1 / unit, 1 / unit]))
    return out["J_SI"], loads, out["M_rb"], inverse_t


def frequency_matrix(physics: Physics, stiffness, mass_matrix, inverse_t, eigenvalue):
    """T^-1 (K - eigenvalue M_rb) T^-1 / k: PSD iff every eigenvalue of (K, M_rb) >= `eigenvalue` ((rad/s)^2)."""
    k = physics.leg_stiffness_N_per_m
    return inverse_t @ (stiffness / k - eigenvalue * mass_matrix / k) @ inverse_t


def psd_start(matrix: np.ndarray) -> np.ndarray:
    """Cholesky slack values of a symmetric matrix made positive definite (a start outside the
    limit is projected: the equality rows are then violated there, IPOPT restores them)."""
    eigenvalues, vectors = np.linalg.eigh(0.5 * (matrix + matrix.T))
    floor = 1e-2 * max(1e-12, float(np.abs(eigenvalues).max()))
    return fz.factor_values((vectors * np.maximum(eigenvalues, floor)) @ vectors.T, True)


def physical_rows(physics: Physics, limits: PhysicalLimits, design, offsets, scale: float):
    """(slack, g, lbg, ubg, slack_lower, slack_upper, initial) of `limits` under `physics` at offsets
    (6, N) (NLP's unit); initial(numeric design (5,), offsets (N, 6)) -> slack start values, both in
    the NLP's unit."""
    count = offsets.shape[1]
    cases = len(physics.load_cases)
    slacks, g, lbg, ubg, lower, upper = [], [], [], [], [], []
    force_max = limits.leg_force_max_N
    eigenvalue = None
    if limits.natural_frequency_min_hz is not None:
        eigenvalue = (2 * math.pi * limits.natural_frequency_min_hz) ** 2
    for k in range(count):
        jacobian, loads, mass_matrix, inverse_t = pose_physics(physics, design, offsets[:, k], scale)
        if force_max is not None:
            scaled = ca.SX.sym(f"force{k}", 6, cases)
            slacks.append(ca.vec(scaled))
            lower.append(np.full(6 * cases, -1.0))
            upper.append(np.full(6 * cases, 1.0))
            residual = jacobian.T @ scaled + loads / force_max
            g.append(ca.vec(residual))
            lbg.append(np.zeros(6 * cases))
            ubg.append(np.zeros(6 * cases))
        if eigenvalue is not None:
            stiffness = physics.leg_stiffness_N_per_m * (jacobian.T @ jacobian)
            matrix = frequency_matrix(physics, stiffness, mass_matrix, inverse_t, eigenvalue)
            constraint = psd_constraint(matrix, None, f"frequency{k}", "cholesky")
            slacks.append(constraint.slack)
            diagonal_lower = np.full(constraint.slack.numel(), -np.inf)
            diagonal_lower[fz.diagonal_indices(6)] = 0.0  # a unique factor (see neutral_costs.Assembly.psd)
            lower.append(diagonal_lower)
            upper.append(np.full(constraint.slack.numel(), np.inf))
            g.append(constraint.g)
            lbg.append(constraint.lbg)
            ubg.append(constraint.ubg)

    def initial(design_value, offset_values):
        if not count:
            return np.zeros(0)
        user_design = np.asarray(design_value, dtype=float) * scale
        user_offsets = np.array(offset_values, dtype=float).reshape(-1, 6)
        user_offsets[:, :3] *= scale
        values = []
        over = physics_over_poses(user_design, user_offsets, physics) if force_max is not None else None
        numeric = None if eigenvalue is None else _numeric_pose_physics(physics, user_design, user_offsets, scale)
        for k in range(count):
            if over is not None:
                forces = np.nan_to_num(over.leg_forces_N[k] / force_max, posinf=1.0, neginf=-1.0)
                values.append(np.clip(forces.T, -1.0, 1.0).ravel(order="F"))  # (6, C) column-major
            if numeric is not None:
                stiffness, mass_matrix, inverse_t = numeric[k]
                values.append(psd_start(frequency_matrix(physics, stiffness, mass_matrix, inverse_t, eigenvalue)))
        return np.concatenate(values) if values else np.zeros(0)

    def cat(parts):
        return np.concatenate(parts) if parts else np.zeros(0)

    return (
        ca.vertcat(*slacks) if slacks else ca.SX(0, 1),
        ca.vertcat(*g) if g else ca.SX(0, 1),
        cat(lbg),
        cat(ubg),
        cat(lower),
        cat(upper),
        initial,
    )


def _numeric_pose_physics(physics: Physics, design, offsets, scale: float):
    """Per offset (K, M_rb in SI, T^-1 of the NLP's unit) for a design (5,) and offsets (N, 6) in user units."""
    inverse_t = np.diag([1, 1, 1, *(3 * [1 / (physics.unit_m * scale)])])
    function = semi_regular_physics()
    result = []
    for offset in offsets:
        pose = offset + np.array([0, 0, design[4], 0, 0, 0])
        out = function(design=design, pose=pose, wrench=np.zeros(6), **physics.parameters())
        result.append((np.array(out["K"]), np.array(out["M_rb"]), inverse_t))
    return result


def physical_violations(physics: Physics, limits: PhysicalLimits, design, offsets) -> np.ndarray:
    """Per-pose violation (N,) of `limits` under `physics` at offsets (N, 6) of a design (5,), user
    units: max |f_i| / F - 1 and (f_min - f_1) / f_min (the larger); <= 0 where feasible; at a
    singular pose inf with a force limit (the forces are unbounded), 1 with a frequency limit
    alone (f_1 = 0 Hz there)."""
    offsets = np.asarray(offsets, dtype=float).reshape(-1, 6)
    violation = np.full(len(offsets), -np.inf)
    if not limits.per_pose or not len(offsets):
        return violation
    over = physics_over_poses(design, offsets, physics)
    if limits.leg_force_max_N is not None:
        violation = np.maximum(violation, over.pose_max_force / limits.leg_force_max_N - 1.0)
    if limits.natural_frequency_min_hz is not None:
        low = limits.natural_frequency_min_hz
        violation = np.maximum(violation, (low - over.first_frequency) / low)
    return np.nan_to_num(violation, nan=np.inf)
