"""The per-pose geometry of the legs: platform joints moved to a pose, leg vectors, the platform
normal R e_z, squared leg lengths and the two joint-angle cosines of each leg.

One CasADi Function (`pose_geometry`) serves the verification (numeric joints, mapped over poses)
and the NLPs (called on SX expressions of the design, which inlines it); the cosines are written
once (`joint_cosines`); the NLPs' rows compare them with cos(limit) (`cos_limit`), the verification
reports their arccos in degrees.
"""

from __future__ import annotations

import math
from functools import cache

import casadi as ca

from .geometry import semi_regular_joints
from .kinematics import platform_joints_in_base
from .pose import split_pose


def joint_cosines(legs, normal, length):
    """(cos base (6, 1), cos platform (6, 1)): each leg vector (6, 3) against the base normal e_z
    at its base joint and against the platform normal R e_z (3, 1) at its platform joint, with
    the legs' lengths (6, 1) (same unit as the legs); SX or MX."""
    return legs[:, 2] / length, (legs @ normal) / length


def cos_limit(angle_deg: float | None) -> float | None:
    """cos of a joint-angle limit in degrees (None: no limit): a leg keeps the limit iff its cosine is >= it."""
    return None if angle_deg is None else math.cos(math.radians(angle_deg))


@cache
def pose_geometry() -> ca.Function:
    """Function(base (6, 3), platform (6, 3), pose (6)) -> joints (6, 3) in the base frame,
    normal (3) = R e_z, squares (6) the squared leg lengths, base_cos (6), platform_cos (6).

    base joints in the base frame, platform joints in the platform frame, pose [x, y, z, roll,
    pitch, yaw] absolute (one unit of length, radians; docs/conventions.md); leg i = joint i - base i.
    """
    base, platform = ca.SX.sym("base", 6, 3), ca.SX.sym("platform", 6, 3)
    pose = ca.SX.sym("pose", 6)
    position, rotation = split_pose(pose)
    joints = platform_joints_in_base(platform, position, rotation)
    normal = rotation[:, 2]
    legs = joints - base
    squares = ca.sum2(legs**2)
    base_cos, platform_cos = joint_cosines(legs, normal, ca.sqrt(squares))
    return ca.Function(
        "pose_geometry",
        [base, platform, pose],
        [joints, normal, squares, base_cos, platform_cos],
        ["base", "platform", "pose"],
        ["joints", "normal", "squares", "base_cos", "platform_cos"],
    )


def semi_regular_pose_geometry(design, offset) -> tuple[object, dict]:
    """(base (6, 3), pose_geometry's outputs by name) of a semi-regular design [a1, a2, b1, b2, zp]
    (5,) at an offset (6) from its neutral pose [0, 0, zp, 0, 0, 0]; SX expressions for SX
    arguments (the NLPs' rows), numbers for numbers."""
    base, platform = semi_regular_joints(design)
    pose = offset + ca.vertcat(0, 0, design[4], 0, 0, 0)
    return base, pose_geometry()(base=base, platform=platform, pose=pose)
