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

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ...model.design import hexagon_radius_squared
from ...model.geometry import semi_regular_joints
from ...model.pose_geometry import cos_limit, pose_geometry, semi_regular_pose_geometry
from ...model.workspace import absolute_pose
from ...model.workspace_indices import evaluate_mapped
from .physics_constraints import physical_rows, physical_violations

LEG_PAIRS: tuple[tuple[int, int], ...] = tuple((i, j) for i in range(6) for j in range(i + 1, 6))
#: Smallest squared leg length the stroke variables admit (keeps the ratio defined).
LENGTH_FLOOR = 1e-12


@dataclass(frozen=True)
class PoseLimits:
    """The constraints over the workspace (lengths in the design's unit, angles in degrees; None: absent)."""

    stroke_ratio: float | None = None
    leg_length: tuple[float, float] | None = None
    joint_angle_deg: tuple[float | None, float | None] | None = None
    base_radius_max: float | None = None
    leg_clearance: float | None = None
    #: the physics and its leg-force and frequency limits (physics_constraints.PhysicalLimits), or None
    physical: object = None

    @classmethod
    def of(cls, constraints, physical=None) -> PoseLimits:
        """From any object with these attribute names (the config's Constraints), or None;
        `physical` a PhysicalLimits (physics_constraints.py) or None."""
        if constraints is None:
            return cls(physical=physical)
        names = ("stroke_ratio", "leg_length", "joint_angle_deg", "base_radius_max", "leg_clearance")
        return cls(**{name: getattr(constraints, name, None) for name in names}, physical=physical)

    @property
    def base_angle(self) -> float | None:
        return None if self.joint_angle_deg is None else self.joint_angle_deg[0]

    @property
    def platform_angle(self) -> float | None:
        return None if self.joint_angle_deg is None else self.joint_angle_deg[1]

    @property
    def base_cos(self) -> float | None:
        """cos of the base joint's angle limit (a leg keeps it iff its cosine is >= it), or None."""
        return cos_limit(self.base_angle)

    @property
    def platform_cos(self) -> float | None:
        """cos of the platform joint's angle limit, or None."""
        return cos_limit(self.platform_angle)

    @property
    def per_pose(self) -> bool:
        """Whether any constraint needs rows at the poses (base radius does not)."""
        return (
            any(v is not None for v in (self.stroke_ratio, self.leg_length, self.base_angle, self.platform_angle))
            or bool(self.leg_clearance)
            or (self.physical is not None and self.physical.per_pose)
        )

    def active(self) -> bool:
        return self.per_pose or self.base_radius_max is not None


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


def constraint_rows(limits: PoseLimits, design, offsets, scale: float) -> ConstraintRows:
    """The rows of `limits` for the symbolic design (5,) at offsets (6, N) (SX parameters or numbers,
    one column per pose, lengths in the NLP's unit), the limits' lengths divided by `scale`."""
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
    if limits.physical is not None and limits.physical.per_pose and count:
        # leg forces and the first natural frequency (physics_constraints.py)
        slack, physical_g, low, high, slack_low, slack_high, start = physical_rows(
            limits.physical, design, offsets, scale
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


def violations(limits: PoseLimits, indices, reference=None, design=None) -> tuple[float, np.ndarray]:
    """(design violation, per-pose violation (N,)) of the limits on WorkspaceIndices `indices`.

    Violations are relative (stroke ratio / rho - 1, (Lmin - l) / Lmin, (d - clearance) / d,
    radius / Rmax - 1) or the cosine gap for angles (cos limit - cos angle); <= 0 where feasible.
    The stroke ratio of a pose is measured against the leg ranges of `reference` (indices of the
    set the ranges come from; default `indices` itself): the pose violates it if it stretches
    a leg's range beyond rho. Leg-force and frequency limits need the `design` (5,) too.
    """
    design_values = design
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
    if limits.physical is not None and limits.physical.per_pose:
        if design_values is None:
            raise ValueError("leg-force and frequency limits are verified with the design: pass design=")
        per_pose = np.maximum(per_pose, physical_violations(limits.physical, design_values, indices.offsets_rad))
    return float(design), per_pose


def total_violation(limits: PoseLimits, indices, design_values=None) -> float:
    """Largest violation of the limits over all poses of `indices` (0 when feasible)."""
    design, per_pose = violations(limits, indices, design=design_values)
    worst = max(design, float(np.max(per_pose)) if per_pose.size else -np.inf)
    return max(0.0, worst)
