"""The three points T_1, T_2, T_3 on the platform and the coefficients k_ij (paper, Eq. 2-5)."""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca


@dataclass(frozen=True)
class ThreePoints:
    """Where the three points T lie in the platform plane.

    Either `joints`: three distinct platform joints (1-based), default B_1, B_3, B_5; or
    `coordinates`: three (x, y) points in the platform frame, in units of the platform
    circumradius, so that T scales with the platform and M stays scale invariant.
    """

    joints: tuple[int, int, int] | None = (1, 3, 5)
    coordinates: tuple[tuple[float, float], ...] | None = None

    def __post_init__(self):
        if (self.joints is None) == (self.coordinates is None):
            raise ValueError("three_points needs exactly one of joints or coordinates")
        if self.joints is not None:
            joints = tuple(self.joints)
            if len(joints) != 3 or len(set(joints)) != 3 or not all(isinstance(j, int) and 1 <= j <= 6 for j in joints):
                raise ValueError(f"three_points.joints must be three distinct integers in 1..6, got {list(joints)}")
            object.__setattr__(self, "joints", joints)
        else:
            points = tuple(tuple(float(v) for v in point) for point in self.coordinates)
            if len(points) != 3 or any(len(p) != 2 for p in points):
                raise ValueError("three_points.coordinates must be three [x, y] pairs")
            (x1, y1), (x2, y2), (x3, y3) = points
            area2 = (x1 - x3) * (y2 - y3) - (x2 - x3) * (y1 - y3)
            scale2 = max(1e-300, max((x - x3) ** 2 + (y - y3) ** 2 for x, y in points))
            if abs(area2) <= 1e-9 * scale2:
                raise ValueError(f"three_points.coordinates are collinear: {[list(p) for p in points]}")
            object.__setattr__(self, "coordinates", points)

    def to_config(self) -> dict:
        """The YAML form of this choice."""
        if self.joints is not None:
            return {"joints": list(self.joints)}
        return {"coordinates": [list(p) for p in self.coordinates]}

    def platform_coordinates(self, platform, platform_radius):
        """T_1..T_3 as a (3, 2) matrix in the platform frame (unit of length of `platform`)."""
        if self.joints is not None:
            return ca.vertcat(*[platform[j - 1, 0:2] for j in self.joints])
        return platform_radius * ca.DM(self.coordinates)


def coefficients(platform_xy, points_xy):
    """Barycentric coefficients k (6, 3) with B_i' = sum_j k_ij T_j' and sum_j k_ij = 1 (Eq. 5).

    platform_xy (6, 2) joints in the platform frame, points_xy (3, 2) the points T'.
    """
    e1 = points_xy[0, :] - points_xy[2, :]
    e2 = points_xy[1, :] - points_xy[2, :]
    det = e1[0] * e2[1] - e1[1] * e2[0]
    rows = []
    for i in range(platform_xy.shape[0]):
        r = platform_xy[i, :] - points_xy[2, :]
        # Cramer's rule on r = k1 e1 + k2 e2.
        k1 = (r[0] * e2[1] - r[1] * e2[0]) / det
        k2 = (e1[0] * r[1] - e1[1] * r[0]) / det
        rows.append(ca.horzcat(k1, k2, 1 - k1 - k2))
    return ca.vertcat(*rows)


def world_points(points_xy, position, rotation):
    """t_1..t_3 as rows of a (3, 3) matrix in the base frame: t_j = p + R [T_j', 0]."""
    local = ca.horzcat(points_xy, ca.DM.zeros(3, 1))
    return ca.repmat(position.T, 3, 1) + (rotation @ local.T).T


def rigid_distances(points):
    """k_1 = |t1 - t2|, k_2 = |t2 - t3|, k_3 = |t3 - t1| (Eq. 7), as a (3, 1) vector."""
    return ca.vertcat(*[ca.norm_2(points[a, :] - points[b, :]) for a, b in ((0, 1), (1, 2), (2, 0))])
