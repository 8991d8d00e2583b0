"""The pose constraints of pose_constraints.py as rows on numeric per-pose geometry, for the MX
NLPs of the rows form: the same rows in the same order, but each pose's squared leg lengths and
joint-angle cosines (18 numbers) with their exact Jacobian and Hessian in the design come from
one compiled, disk-cached CasADi Function mapped over the poses (a Callback), instead of an SX
graph that grows with the poses and is interpreted at every iteration. Slack variables (the
stroke's leg ranges) enter linearly. Leg clearance keeps the SX rows (pose_constraints.py).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import casadi as ca
import numpy as np

from ...model.design import hexagon_radius_squared
from ...model.limits import PoseLimits
from ...model.pose_geometry import semi_regular_pose_geometry
from ..compiled import compiled_function
from .extreme_rows import RowsCallback, read_buffers
from .pose_constraints import LENGTH_FLOOR

#: per pose: squared leg lengths (6), cos of the leg vs the base normal (6), vs the platform normal (6)
PER_POSE = 18


@cache
def geometry_derivatives(order: int = 2) -> ca.Function:
    """Function(design (5), offset (6)) -> q (18), (order >= 1) dq/d design (18, 5) and (order 2)
    d vec(dq/d design) / d design (90, 5), dense; compiled and cached when possible. q is
    model.pose_geometry's squares, base_cos and platform_cos, inlined."""
    design, offset = ca.SX.sym("design", 5), ca.SX.sym("offset", 6)
    _, geometry = semi_regular_pose_geometry(design, offset)
    q = ca.vertcat(geometry["squares"], geometry["base_cos"], geometry["platform_cos"])
    outputs = [q, ca.jacobian(q, design)][: order + 1]
    if order == 2:
        outputs.append(ca.jacobian(ca.vec(outputs[1]), design))
    outputs = [ca.densify(ca.cse(m)) for m in outputs]
    return compiled_function(ca.Function(f"pose_geometry_derivatives{order}", [design, offset], outputs))


class GeometryRows:
    """q at P poses (18 P,), pose-major, as an MX expression of the design with exact derivatives."""

    def __init__(self, poses: int, name: str, order: int = 2):
        self.poses, self.order = poses, order  # order: what one pass at a new point computes
        self._functions: dict[int, ca.Function] = {}  # by order
        self._mapped(order)  # the order used at every point built now, with the NLP
        self._last: dict = {}
        self.callback = RowsCallback(self._evaluate, PER_POSE * poses, poses, 0, name)

    def _mapped(self, order: int) -> ca.Function:
        """q and its derivatives to `order` (1 or 2) mapped over the P poses for one design."""
        order = 1 if order < 2 else 2
        if order not in self._functions:
            self._functions[order] = geometry_derivatives(order).map(
                f"geometry_over_poses{order}", "serial", self.poses, [0], []
            )
        return self._functions[order]

    def _evaluate(self, design: np.ndarray, offsets: np.ndarray, order: int = 2):
        """[q (18 P, 1), dq/d design (18 P, 5), its d vec / d design (90 P, 5)], the last None below order 2."""
        key = design.tobytes() + offsets.tobytes()
        if self._last.get("key") != key or self._last["order"] < order:
            order = 2 if max(order, self.order) >= 2 else 1
            p, r = self.poses, PER_POSE
            sizes = (p * r, p * r * 5, p * r * 25)[: order + 1]
            q, first, *second = read_buffers(self._mapped(order), [design, offsets], sizes)
            # column-major: q (18, P) is [k, r]; dq (18, 5 P) is [k, j, r]; its Jacobian (90, 5 P),
            # row r + 18 j, column 5 k + l, is [k, l, j, r]
            gradient = first.reshape(p, 5, r).transpose(0, 2, 1).reshape(p * r, 5)
            # d vec(J) / d design for J (18 P, 5): row j (18 P) + 18 k + r, column l
            hessian = second[0].reshape(p, 5, 5, r).transpose(2, 0, 3, 1).reshape(5 * p * r, 5) if second else None
            self._last.update(key=key, order=order, value=[q.reshape(-1, 1), gradient, hessian])
        return self._last["value"]


@dataclass(frozen=True)
class MXConstraintRows:
    """As pose_constraints.ConstraintRows, with MX rows g of (design, constraint offsets, slack)."""

    slack: ca.MX
    g: ca.MX
    lbg: np.ndarray
    ubg: np.ndarray
    slack_lower: np.ndarray
    slack_upper: np.ndarray
    geometry: GeometryRows | None


def mx_constraint_rows(
    limits: PoseLimits, design: ca.MX, offsets: ca.MX, poses: int, scale: float, name: str, order: int = 2
):
    """The rows of `limits` (no leg clearance) for the MX design (5) at `poses` offsets (6 P, MX,
    pose-major, in the NLP's unit), the limits' lengths divided by `scale`: the rows and slacks
    of pose_constraints.constraint_rows, in its order; order as GeometryRows'."""
    if limits.leg_clearance:
        raise ValueError("leg clearance has no geometry rows; use pose_constraints.constraint_rows")
    g, lbg, ubg = [], [], []

    def rows(expression, lower, upper):
        g.append(expression)
        lbg.append(np.full(expression.numel(), lower, dtype=float))
        ubg.append(np.full(expression.numel(), upper, dtype=float))

    if limits.base_radius_max is not None:
        radius = limits.base_radius_max / scale
        rows(hexagon_radius_squared(design[0], design[1]), -np.inf, radius**2)
    geometry = None
    slack = ca.MX(0, 1)
    slack_lower, slack_upper = np.zeros(0), np.zeros(0)
    if poses and limits.per_pose:
        geometry = GeometryRows(poses, name, order)
        _alive.append(geometry)
        q = ca.reshape(geometry.callback(design, offsets), PER_POSE, poses)  # column k: pose k
        squares, base_cos, platform_cos = q[0:6, :], q[6:12, :], q[12:18, :]
        if limits.leg_length is not None:
            low, high = (v / scale for v in limits.leg_length)
            rows(ca.vec(squares), low**2, high**2)
        if limits.base_angle is not None:
            rows(ca.vec(base_cos), limits.base_cos, np.inf)
        if limits.platform_angle is not None:
            rows(ca.vec(platform_cos), limits.platform_cos, np.inf)
        if limits.stroke_ratio is not None:
            shortest, longest = ca.MX.sym("leg_min_sq", 6), ca.MX.sym("leg_max_sq", 6)
            slack = ca.vertcat(shortest, longest)
            slack_lower, slack_upper = np.full(12, LENGTH_FLOOR), np.full(12, np.inf)
            for k in range(poses):
                rows(squares[:, k] - shortest, 0.0, np.inf)
                rows(longest - squares[:, k], 0.0, np.inf)
            rows(limits.stroke_ratio**2 * shortest - longest, 0.0, np.inf)
    empty = np.zeros(0)
    return MXConstraintRows(
        slack,
        ca.vertcat(*g) if g else ca.MX(0, 1),
        np.concatenate(lbg) if lbg else empty,
        np.concatenate(ubg) if ubg else empty,
        slack_lower,
        slack_upper,
        geometry,
    )


#: GeometryRows of built NLPs, kept alive with the process (CasADi holds only references to Callbacks).
_alive: list = []
