"""Workspace costs on the physical indices: the worst leg force and the lowest first natural frequency.

Registered in the cost registry (registry.py) under their YAML names. Their per-pose
blocks come from the physics (physics_constraints.pose_physics), not from M or J:
- worst_leg_force: min t over the poses k and load cases c, t = F0 exp(s), with force slacks
  f_kc (in units of F0, a leg's share of the weight) and rows J_k^T f_kc + load_kc / F0 = 0,
  -exp(s) <= f_kc <= exp(s) (the epigraph of max |f_i|);
- lowest_natural_frequency: max lambda = exp(s) ((rad/s)^2) with
  T^-1 (K_k - lambda M_rb) T^-1 / k >= 0 at every pose (slack Cholesky factors), so that
  lambda is the least first eigenvalue of (K, M_rb) over the poses; f = sqrt(lambda) / (2 pi).
The log variable s keeps the objective of order one whatever the units (N or (rad/s)^2).
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np

from ...model.workspace_physics import physics_over_poses
from ..formulations.physics_constraints import pose_physics, psd_start
from .neutral_costs import Assembly, SymbolicBlock
from .registry import REGISTRY, Cost, register
from .workspace_costs import MARGIN, WorkspaceCost, exp_or_inf


def force_blocks(physics, design, offset, scale):
    """Per pose [J_SI^T (6, 6), loads / F0 (6, C), log F0 (1, 1)] as SymbolicBlocks (real), F0 the
    share of the weight on one leg (N): the force slacks and rows are then of order one."""
    jacobian, loads, _, _ = pose_physics(physics, design, offset, scale)
    nominal = nominal_force(physics)
    return [
        SymbolicBlock(jacobian.T, None, 1),
        SymbolicBlock(loads / nominal, None, 1),
        SymbolicBlock(ca.SX(math.log(nominal)), None, 1),
    ]


def nominal_force(physics) -> float:
    weight = physics.mass_kg * physics.gravity_m_s2 / 6
    wrenches = np.abs(physics.load_cases[:, :3]).max() / 6
    return max(weight, wrenches, 1e-6)


def frequency_blocks(physics, design, offset, scale):
    """Per pose [T^-1 K T^-1 / k, T^-1 M_rb T^-1 / k] (6, 6) as SymbolicBlocks (real)."""
    jacobian, _, mass_matrix, inverse_t = pose_physics(physics, design, offset, scale)
    k = physics.leg_stiffness_N_per_m
    stiffness = inverse_t @ (jacobian.T @ jacobian) @ inverse_t
    return [SymbolicBlock(stiffness, None, 1), SymbolicBlock(inverse_t @ mass_matrix @ inverse_t / k, None, 1)]


def _formulate_worst_force(pose_blocks):
    collector = Assembly()
    s = ca.SX.sym("log_force")
    collector.variable(s, -np.inf, np.inf)
    forces = []
    log_nominal = pose_blocks[0][2].re if pose_blocks else 0.0
    for k, (transposed, loads, _) in enumerate(pose_blocks):
        f = ca.SX.sym(f"force{k}", *loads.re.shape)
        collector.variable(ca.vec(f), -np.inf, np.inf)
        forces.append(f)
        residual = ca.vec(transposed.re @ f + loads.re)
        collector.constrain(residual, 0.0, 0.0)
        collector.constrain(ca.vec(f) - ca.exp(s), -np.inf, 0.0)
        collector.constrain(ca.vec(f) + ca.exp(s), 0.0, np.inf)

    def initial(numeric):
        values = [np.linalg.solve(transposed, -loads) for transposed, loads, _ in numeric]
        largest = max(float(np.abs(v).max()) for v in values)  # in units of F0
        return np.concatenate([[math.log((1 + MARGIN) * max(largest, 1e-300))], *[v.ravel(order="F") for v in values]])

    # t = F0 exp(s): the objective log t (N) is s + log F0
    return collector.build(s + log_nominal, initial)


def _formulate_lowest_frequency(pose_blocks):
    collector = Assembly()
    s = ca.SX.sym("log_eigenvalue")
    collector.variable(s, -np.inf, np.inf)
    factors = [
        collector.psd(stiffness.re - ca.exp(s) * mass.re, None, f"frequency{k}", "cholesky", unique_factor=True)
        for k, (stiffness, mass) in enumerate(pose_blocks)
    ]

    def initial(numeric):
        least = min(_least_eigenvalue(stiffness, mass) for stiffness, mass in numeric)
        eigenvalue = (1 - MARGIN) * max(least, 1e-300)
        starts = [
            psd_start(stiffness - eigenvalue * mass) for (stiffness, mass), _ in zip(numeric, factors, strict=True)
        ]
        return np.concatenate([[math.log(eigenvalue)], *starts])

    return collector.build(-s, initial)


def _least_eigenvalue(stiffness: np.ndarray, mass: np.ndarray) -> float:
    """The least eigenvalue of (K, M) for a start value: M^(-1/2) from M's eigenpairs, which exist
    however ill-conditioned M is (a Cholesky factor of a far-off-centre payload's M may not)."""
    moments, axes = np.linalg.eigh(0.5 * (mass + mass.T))
    floor = np.finfo(float).eps * max(float(moments[-1]), np.finfo(float).tiny)
    half = axes / np.sqrt(np.maximum(moments, floor))
    reduced = half.T @ stiffness @ half
    return float(np.linalg.eigvalsh(0.5 * (reduced + reduced.T))[0])


def physical_pose_values(design, offsets, physics) -> tuple[np.ndarray, np.ndarray]:
    """(largest |f_i| over legs and load cases (N,) in N, first natural frequency (N,) in Hz) at offsets (N, 6)."""
    over = physics_over_poses(design, offsets, physics)
    return over.pose_max_force, over.first_frequency


_WORST_FORCE, _LOWEST_FREQUENCY = (
    WorkspaceCost(
        "worst_leg_force",
        "minimise",
        "max over the poses and load cases of |f_i| (N)",
        lambda force, frequency: float(np.max(force)),
        lambda force, frequency: np.asarray(force, dtype=float),
        _formulate_worst_force,
        exp_or_inf,  # f = log t
        pose_blocks=force_blocks,
        pose_values=physical_pose_values,
    ),
    WorkspaceCost(
        "lowest_natural_frequency",
        "maximise",
        "min over the poses of the first natural frequency (Hz)",
        lambda force, frequency: float(np.min(frequency)),
        lambda force, frequency: np.asarray(frequency, dtype=float),
        _formulate_lowest_frequency,
        lambda f: math.sqrt(exp_or_inf(-f)) / (2 * math.pi),  # f = -log lambda
        pose_blocks=frequency_blocks,
        pose_values=physical_pose_values,
    ),
)
_PHYSICS = frozenset({"workspace", "physics"})
# their own per-pose blocks; each cost's limit of the same index is a level set of it (attempts.py)
register(
    Cost.of(_WORST_FORCE, "physical_blocks", _PHYSICS, own_limit="leg_force_max_N", active=True, index="leg_force")
)
register(
    Cost.of(
        _LOWEST_FREQUENCY, "physical_blocks", _PHYSICS, own_limit="natural_frequency_min_hz", active=True,
        index="natural_frequency",
    )
)  # fmt: skip
#: name -> WorkspaceCost of the costs on the physical indices
PHYSICAL_COST_FORMS = {name: c.form for name, c in REGISTRY.items() if c.physical}
