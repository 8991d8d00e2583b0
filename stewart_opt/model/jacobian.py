"""The three-point Jacobian M (9x9, Eq. 11) and the classical 6x6 Jacobian J."""

from __future__ import annotations

import casadi as ca

from .three_points import rigid_distances


def three_point_jacobian(coeffs, units, points):
    """M (9, 9) with Lambda_dot = M q_dot, q = [t1; t2; t3].

    coeffs (6, 3) the k_ij, units (6, 3) the leg unit vectors n_i, points (3, 3) rows t_j.
    Rows 1-6: [k_i1 n_i^T, k_i2 n_i^T, k_i3 n_i^T] (Eq. 10, the seed's n_x typos corrected to n_z);
    rows 7-9: the time derivatives of |t1-t2|, |t2-t3|, |t3-t1| (Eq. 9, corrected).
    """
    leg_rows = [ca.horzcat(*[coeffs[i, j] * units[i, :] for j in range(3)]) for i in range(units.shape[0])]
    distances = rigid_distances(points)
    zero = ca.DM.zeros(1, 3)
    e12 = (points[0, :] - points[1, :]) / distances[0]
    e23 = (points[1, :] - points[2, :]) / distances[1]
    e31 = (points[2, :] - points[0, :]) / distances[2]
    rigid_rows = [
        ca.horzcat(e12, -e12, zero),
        ca.horzcat(zero, e23, -e23),
        ca.horzcat(-e31, zero, e31),
    ]
    return ca.vertcat(*leg_rows, *rigid_rows)


def classical_jacobian(units, rotated_platform, length):
    """J (6, 6): rows [n_i^T, ((R b_i) x n_i)^T / L].

    units (6, 3) leg unit vectors, rotated_platform (6, 3) rows R b_i, length L the
    characteristic length (unit of length), so the angular block is per unit of L.
    """
    rows = [
        ca.horzcat(units[i, :], ca.cross(rotated_platform[i, :], units[i, :]) / length) for i in range(units.shape[0])
    ]
    return ca.vertcat(*rows)
