"""The symbolic model: CasADi Functions from architecture and pose to M and J.

One definition serves both uses: the NLP builder calls these Functions on SX symbols
(which inlines the expressions), numeric code calls them on numbers.
"""

from __future__ import annotations

from functools import cache

import casadi as ca

from .geometry import hexagon_radius_expr, semi_regular_joints
from .jacobian import classical_jacobian, three_point_jacobian
from .kinematics import legs
from .pose import split_pose
from .three_points import ThreePoints, coefficients, rigid_distances, world_points

MODEL_OUTPUTS = ("M", "J", "leg_lengths", "k", "t", "distances")


def _expressions(base, platform, points_xy, pose, length):
    position, rotation = split_pose(pose)
    _, leg_lengths, units = legs(base, platform, position, rotation)
    coeffs = coefficients(platform[:, 0:2], points_xy)
    points = world_points(points_xy, position, rotation)
    rotated_platform = (rotation @ platform.T).T
    return {
        "M": three_point_jacobian(coeffs, units, points),
        "J": classical_jacobian(units, rotated_platform, length),
        "leg_lengths": leg_lengths,
        "k": coeffs,
        "t": points,
        "distances": rigid_distances(points),
    }


@cache
def general_model() -> ca.Function:
    """Function(base (6,3), platform (6,3), points (3,2), pose (6), length) -> M, J, ...

    General 6-6 architecture from explicit joints: base joints in the base frame (z = 0),
    platform joints in the platform frame (z = 0), the points T' in the platform frame,
    all in one unit of length; pose as in `pose.POSE_NAMES`; length is the classical
    Jacobian's characteristic length L.
    """
    base = ca.SX.sym("base", 6, 3)
    platform = ca.SX.sym("platform", 6, 3)
    points_xy = ca.SX.sym("points", 3, 2)
    pose = ca.SX.sym("pose", 6)
    length = ca.SX.sym("length")
    out = _expressions(base, platform, points_xy, pose, length)
    return ca.Function(
        "general_model",
        [base, platform, points_xy, pose, length],
        [out[name] for name in MODEL_OUTPUTS],
        ["base", "platform", "points", "pose", "length"],
        list(MODEL_OUTPUTS),
    )


@cache
def semi_regular_model(three_points: ThreePoints = ThreePoints()) -> ca.Function:
    """Function(design (5), pose (6), length) -> M, J, ..., base, platform, radii.

    design = [a1, a2, b1, b2, zp] (lengths), pose as in `pose.POSE_NAMES`, length the
    characteristic length L of J. zp enters only through the pose.
    """
    design = ca.SX.sym("design", 5)
    pose = ca.SX.sym("pose", 6)
    length = ca.SX.sym("length")
    base, platform = semi_regular_joints(design)
    platform_radius = hexagon_radius_expr(design[2], design[3])
    points_xy = three_points.platform_coordinates(platform, platform_radius)
    out = _expressions(base, platform, points_xy, pose, length)
    out.update(
        base=base,
        platform=platform,
        points_xy=points_xy,
        platform_radius=platform_radius,
        base_radius=hexagon_radius_expr(design[0], design[1]),
    )
    names = list(MODEL_OUTPUTS) + ["base", "platform", "points_xy", "platform_radius", "base_radius"]
    return ca.Function(
        "semi_regular_model", [design, pose, length], [out[n] for n in names], ["design", "pose", "length"], names
    )


def neutral_jacobian(design, three_points: ThreePoints = ThreePoints()):
    """M (9, 9) at the neutral pose of `design` (5,) as a CasADi expression (SX in, SX out)."""
    model = semi_regular_model(three_points)
    pose = ca.vertcat(0, 0, design[4], 0, 0, 0)
    return model(design=design, pose=pose, length=1.0)["M"]


def neutral_classical_jacobian(design, length=None):
    """J (6, 6) at the neutral pose; length L defaults to the platform circumradius (then J,
    like M, does not change under a uniform scaling of the design)."""
    model = semi_regular_model()
    pose = ca.vertcat(0, 0, design[4], 0, 0, 0)
    if length is None:
        length = hexagon_radius_expr(design[2], design[3])
    return model(design=design, pose=pose, length=length)["J"]
