"""Platform pose: position (length) and orientation (roll-pitch-yaw, radians)."""

from __future__ import annotations

import casadi as ca

#: Pose vector layout: [x, y, z, roll, pitch, yaw]; R = Rz(yaw) Ry(pitch) Rx(roll)
#: (rotations about the fixed base axes x, then y, then z).
POSE_NAMES: tuple[str, ...] = ("x", "y", "z", "roll", "pitch", "yaw")


def rotation_matrix(roll, pitch, yaw):
    """Rotation (3, 3) from the platform frame to the base frame, R = Rz(yaw) Ry(pitch) Rx(roll)."""
    cr, sr = ca.cos(roll), ca.sin(roll)
    cp, sp = ca.cos(pitch), ca.sin(pitch)
    cy, sy = ca.cos(yaw), ca.sin(yaw)
    rx = ca.vertcat(ca.horzcat(1, 0, 0), ca.horzcat(0, cr, -sr), ca.horzcat(0, sr, cr))
    ry = ca.vertcat(ca.horzcat(cp, 0, sp), ca.horzcat(0, 1, 0), ca.horzcat(-sp, 0, cp))
    rz = ca.vertcat(ca.horzcat(cy, -sy, 0), ca.horzcat(sy, cy, 0), ca.horzcat(0, 0, 1))
    return rz @ ry @ rx


def split_pose(pose):
    """Pose (6,) -> (position (3, 1), rotation (3, 3))."""
    return pose[0:3], rotation_matrix(pose[3], pose[4], pose[5])


def neutral_pose(height):
    """Neutral pose of the paper: centre at (0, 0, zp), orientation equal to the base's."""
    return ca.vertcat(0, 0, height, 0, 0, 0)
