"""Constraints at every pose of a workspace, as smooth NLP rows, and their numeric violations.

All rows are exact and smooth (docs/formulation.md, "Workspace NLPs"):
- leg length: Lmin^2 <= |v_ik|^2 <= Lmax^2 for leg vector v_ik = B_i - A_i at pose k;
- stroke ratio: per leg epigraph variables p_i <= |v_ik|^2 <= q_i over the poses, q_i <= rho^2 p_i;
- joint angles as cosine bounds (no arccos): v_ik . e_z / |v_ik| >= cos(a) at the base joint,
  v_ik . R_k e_z / |v_ik| >= cos(b) at the platform joint;
- base radius: (a1^2 + a1 a2 + a2^2) / 3 <= Rmax^2, a function of the design alone;
- leg clearance: two segments are at least d apart iff a plane separates them with a gap d:
  per pose and leg pair a vector w (|w| <= 1) and offset c with w.x >= c at both ends of one
  leg and w.y <= c - d at both ends of the other (the dual of the segment distance; a linear
  function over a segment is extreme at its ends, so four rows say it for the whole segments).
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import casadi as ca
import numpy as np

from ...model.design import hexagon_radius_squared
from ...model.geometry import semi_regular_joints
from ...model.limits import PhysicalLimits, PoseLimits
from ...model.physics import Physics
from ...model.pose_geometry import pose_geometry, semi_regular_pose_geometry
from ...model.workspace import absolute_pose
from ...model.workspace_indices import evaluate_mapped
from .physics_constraints import physical_rows, physical_violations

LEG_PAIRS: tuple[tuple[int, int], ...] = tuple((i, j) for i in range(6) for j in range(i + 1, 6))
#: Smallest squared leg length the stroke variables admit (keeps the ratio defined).
LENGTH_FLOOR = 1e-12


@dataclass(frozen=True)
class WorkspaceLimits:
    """What a workspace NLP imposes: the pose limits, the run's physics (None: none) and its
    leg-force and frequency limits (which hold only with the physics)."""

    pose: PoseLimits = PoseLimits()
    physics: Physics | None = None
    physical: PhysicalLimits = PhysicalLimits()

    @classmethod
    def of(cls, constraints=None, physics: Physics | None = None, physical=None) -> WorkspaceLimits:
        """From a WorkspaceLimits (as it is), a PoseLimits or any object with its attribute names
        (None: no pose limits), the physics and its PhysicalLimits (None: none)."""
        if isinstance(constraints, cls):
            return constraints
        if not isinstance(constraints, PoseLimits):
            constraints = PoseLimits(**{f.name: getattr(constraints, f.name, None) for f in fields(PoseLimits)})
        return cls(constraints, physics, physical or PhysicalLimits())

    @classmethod
    def of_config(cls, config) -> WorkspaceLimits:
        """From a RunConfig's constraints, physics and physics_limits."""
        return cls.of(
            getattr(config, "constraints", None),
            getattr(config, "physics", None),
            getattr(config, "physics_limits", None),
        )

    @property
    def physical_per_pose(self) -> bool:
        """Whether leg-force or frequency rows are needed at the poses."""
        return self.physics is not None and self.physical.per_pose

    @property
    def per_pose(self) -> bool:
        """Whether any limit needs rows at the poses (base radius does not)."""
        return self.pose.per_pose or self.physical_per_pose

    def active(self) -> bool:
        return self.per_pose or self.pose.base_radius_max is not None


@dataclass(frozen=True)
class ConstraintRows:
    """Slack variables (with bounds) and rows lbg <= g <= ubg of the pose constraints."""

    slack: ca.SX
    g: ca.SX
    lbg: np.ndarray
    ubg: np.ndarray
    slack_lower: np.ndarray
    slack_upper: np.ndarray
    #: (numeric design (5,) in the NLP's unit, offsets (N, 6) in the NLP's unit) -> slack start values
    initial: object


def _cat(parts) -> np.ndarray:
    return np.concatenate([np.atleast_1d(np.asarray(p, dtype=float)) for p in parts]) if parts else np.zeros(0)


def constraint_rows(bundle: WorkspaceLimits | PoseLimits, design, offsets, scale: float) -> ConstraintRows:
    """The rows of `limits` for the symbolic design (5,) at offsets (6, N) (SX parameters or numbers,
    one column per pose, lengths in the NLP's unit), the limits' lengths divided by `scale`."""
    bundle = WorkspaceLimits.of(bundle)
    limits = bundle.pose
    g, lbg, ubg = [], [], []
    slacks, slack_lower, slack_upper = [], [], []
    starts = []  # (design, offsets) -> values, in slack order

    def rows(expression, lower, upper):
        g.append(expression)
        n = expression.numel()
        lbg.append(np.full(n, lower, dtype=float))
        ubg.append(np.full(n, upper, dtype=float))

    if limits.base_radius_max is not None:
        radius = limits.base_radius_max / scale
        rows(hexagon_radius_squared(design[0], design[1]), -np.inf, radius**2)
    squares, base_cos, platform_cos = [], [], []
    per_pose_geometry = []
    count = offsets.shape[1]
    for k in range(count):
        base, geometry = semi_regular_pose_geometry(design, offsets[:, k])
        squares.append(geometry["squares"])
        base_cos.append(geometry["base_cos"])
        platform_cos.append(geometry["platform_cos"])
        per_pose_geometry.append((base, geometry["joints"]))
    if limits.leg_length is not None and count:
        low, high = (v / scale for v in limits.leg_length)
        rows(ca.vertcat(*squares), low**2, high**2)
    if limits.base_angle is not None and count:
        rows(ca.vertcat(*base_cos), limits.base_cos, np.inf)
    if limits.platform_angle is not None and count:
        rows(ca.vertcat(*platform_cos), limits.platform_cos, np.inf)
    if limits.stroke_ratio is not None and count:
        shortest, longest = ca.SX.sym("leg_min_sq", 6), ca.SX.sym("leg_max_sq", 6)
        slacks += [shortest, longest]
        slack_lower += [np.full(12, LENGTH_FLOOR)]
        slack_upper += [np.full(12, np.inf)]
        for square in squares:
            rows(square - shortest, 0.0, np.inf)
            rows(longest - square, 0.0, np.inf)
        rows(limits.stroke_ratio**2 * shortest - longest, 0.0, np.inf)
        starts.append(_stroke_start)
    if limits.leg_clearance and count:
        gap = limits.leg_clearance / scale
        for k, (base, joints) in enumerate(per_pose_geometry):
            for i, j in LEG_PAIRS:
                w, c = ca.SX.sym(f"w{k}_{i}{j}", 3), ca.SX.sym(f"c{k}_{i}{j}")
                slacks += [w, c]
                slack_lower.append(np.full(4, -np.inf))
                slack_upper.append(np.full(4, np.inf))
                rows(ca.vertcat(base[i, :] @ w - c, joints[i, :] @ w - c), 0.0, np.inf)
                rows(ca.vertcat(c - gap - base[j, :] @ w, c - gap - joints[j, :] @ w), 0.0, np.inf)
                rows(w.T @ w, -np.inf, 1.0)
        starts.append(_clearance_start)
    if bundle.physical_per_pose and count:
        # leg forces and the first natural frequency (physics_constraints.py)
        slack, physical_g, low, high, slack_low, slack_high, start = physical_rows(
            bundle.physics, bundle.physical, design, offsets, scale
        )
        slacks.append(slack)
        slack_lower.append(slack_low)
        slack_upper.append(slack_high)
        g.append(physical_g)
        lbg.append(low)
        ubg.append(high)
        starts.append(start)

    def initial(design_value, offset_values):
        values = []
        for start in starts:
            values.append(start(design_value, offset_values))
        return _cat(values)

    return ConstraintRows(
        ca.vertcat(*slacks),
        ca.vertcat(*g) if g else ca.SX(0, 1),
        _cat(lbg),
        _cat(ubg),
        _cat(slack_lower),
        _cat(slack_upper),
        initial,
    )


def numeric_geometry(design, offsets) -> tuple[np.ndarray, np.ndarray]:
    """(base (6, 3), joints (N, 6, 3)) of a numeric design (5,) at offsets (N, 6), one unit of length."""
    offsets = np.atleast_2d(np.asarray(offsets, dtype=float))
    design = np.asarray(design, dtype=float)
    base, platform = (np.array(joints, dtype=float) for joints in semi_regular_joints(design))
    arguments = {"base": base, "platform": platform, "pose": absolute_pose(design[4], offsets)}
    return base, evaluate_mapped(pose_geometry(), arguments, len(offsets))["joints"]


def _stroke_start(design, offsets):
    base, joints = numeric_geometry(design, offsets)
    squares = np.sum((joints - base) ** 2, axis=2)
    return np.concatenate([squares.min(axis=0), squares.max(axis=0)])


def _clearance_start(design, offsets):
    # w along the (approximate) shortest connection of the two segments, c at the near end of leg i
    base, joints = numeric_geometry(design, offsets)
    grid = np.linspace(0.0, 1.0, 11)
    values = []
    for k in range(len(offsets)):
        for i, j in LEG_PAIRS:
            p = base[i] + grid[:, None] * (joints[k, i] - base[i])
            q = base[j] + grid[:, None] * (joints[k, j] - base[j])
            difference = p[:, None, :] - q[None, :, :]
            a, b = np.unravel_index(np.argmin(np.sum(difference**2, axis=2)), difference.shape[:2])
            w = difference[a, b]
            norm = np.linalg.norm(w)
            w = w / norm if norm > 1e-12 else np.array([1.0, 0.0, 0.0])
            c = min(base[i] @ w, joints[k, i] @ w)
            values.append(np.concatenate([w, [c]]))
    return _cat(values)


def violations(bundle: WorkspaceLimits | PoseLimits, indices, reference=None, design=None) -> tuple[float, np.ndarray]:
    """(design violation, per-pose violation (N,)) of the limits on WorkspaceIndices `indices`.

    Violations are relative (stroke ratio / rho - 1, (Lmin - l) / Lmin, (d - clearance) / d,
    radius / Rmax - 1) or the cosine gap for angles (cos limit - cos angle); <= 0 where feasible.
    The stroke ratio of a pose is measured against the leg ranges of `reference` (indices of the
    set the ranges come from; default `indices` itself): the pose violates it if it stretches
    a leg's range beyond rho. Leg-force and frequency limits need the `design` (5,) too.
    """
    bundle = WorkspaceLimits.of(bundle)
    design_values, limits = design, bundle.pose
    count = len(indices.leg_lengths)
    per_pose = np.full(count, -np.inf)
    design = -np.inf
    if limits.base_radius_max is not None:
        design = indices.base_radius / limits.base_radius_max - 1.0
    lengths = indices.leg_lengths
    if limits.leg_length is not None:
        low, high = limits.leg_length
        per_pose = np.maximum(per_pose, np.max(np.maximum((low - lengths) / low, (lengths - high) / high), axis=1))
    for bound, angles in (
        (limits.base_cos, indices.base_angle_deg),
        (limits.platform_cos, indices.platform_angle_deg),
    ):
        if bound is not None:
            per_pose = np.maximum(per_pose, np.max(bound - np.cos(np.radians(angles)), axis=1))
    if limits.stroke_ratio is not None:
        source = indices if reference is None else reference
        low, high = source.leg_lengths.min(axis=0), source.leg_lengths.max(axis=0)
        low, high = np.minimum(low, lengths.min(axis=0)), np.maximum(high, lengths.max(axis=0))
        rho = limits.stroke_ratio
        with np.errstate(divide="ignore", invalid="ignore"):
            stretch = np.maximum(lengths / (rho * low), high / (rho * lengths))
        per_pose = np.maximum(per_pose, np.max(np.nan_to_num(stretch, nan=np.inf), axis=1) - 1.0)
    if limits.leg_clearance:
        per_pose = np.maximum(per_pose, (limits.leg_clearance - indices.clearance) / limits.leg_clearance)
    if bundle.physical_per_pose:
        if design_values is None:
            raise ValueError("leg-force and frequency limits are verified with the design: pass design=")
        physical = physical_violations(bundle.physics, bundle.physical, design_values, indices.offsets_rad)
        per_pose = np.maximum(per_pose, physical)
    return float(design), per_pose


def total_violation(limits: WorkspaceLimits, indices, design_values=None) -> float:
    """Largest violation of the limits over all poses of `indices` (0 when feasible)."""
    design, per_pose = violations(limits, indices, design=design_values)
    worst = max(design, float(np.max(per_pose)) if per_pose.size else -np.inf)
    return max(0.0, worst)
