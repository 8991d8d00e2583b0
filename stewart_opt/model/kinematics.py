"""Inverse kinematics of a 6-6 parallel manipulator: leg vectors, lengths and unit vectors."""

from __future__ import annotations

import casadi as ca


def platform_joints_in_base(platform, position, rotation):
    """Platform joints (6, 3) in the base frame: OB_i = p + R b_i."""
    return ca.repmat(position.T, platform.shape[0], 1) + (rotation @ platform.T).T


def legs(base, platform, position, rotation):
    """Leg vectors, lengths and unit vectors.

    base (6, 3), platform (6, 3) platform frame, position (3, 1), rotation (3, 3).
    Returns (vectors (6, 3), lengths (6, 1), units (6, 3)); vector i = OB_i - OA_i.
    """
    vectors = platform_joints_in_base(platform, position, rotation) - base
    lengths = ca.sqrt(ca.sum2(vectors**2))
    units = vectors / ca.repmat(lengths, 1, 3)
    return vectors, lengths, units
