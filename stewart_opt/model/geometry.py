"""Joint positions of the semi-regular hexagon architecture (CONVENTIONS.md, paper Fig. 3).

All functions take CasADi SX (or plain floats) and return CasADi expressions, so the same
definition serves the NLP and numeric evaluation through `casadi.Function`.
"""

from __future__ import annotations

import math

import casadi as ca

from .design import hexagon_radius_squared

SIXTY_DEG = math.pi / 3.0
TWO_THIRDS_PI = 2.0 * math.pi / 3.0


def hexagon_angles(long_side, short_side):
    """Central angles (radians) subtended by the long and short sides; they sum to 120 deg."""
    # tan(th_long/2) = s1 sin60 / (s2 + s1 cos60); atan2 keeps s2 = 0 (triangle) smooth.
    theta_long = 2.0 * ca.atan2(long_side * math.sin(SIXTY_DEG), short_side + long_side * math.cos(SIXTY_DEG))
    return theta_long, TWO_THIRDS_PI - theta_long


def hexagon_radius_expr(long_side, short_side):
    """Circumradius of the semi-regular hexagon (same unit as the sides), a CasADi expression."""
    return ca.sqrt(hexagon_radius_squared(long_side, short_side))


def _circle_points(radius, azimuths, z=0.0):
    """Rows [R cos(phi), R sin(phi), z] for each azimuth phi, as a (n, 3) SX matrix."""
    return ca.vertcat(*[ca.horzcat(radius * ca.cos(phi), radius * ca.sin(phi), z) for phi in azimuths])


def base_azimuths(theta_short):
    """Azimuths (rad) of A_1..A_6: base short sides centred at 0, 120, 240 deg."""
    azimuths = []
    for k in range(3):
        centre = k * TWO_THIRDS_PI
        azimuths += [centre - theta_short / 2.0, centre + theta_short / 2.0]
    return azimuths


def platform_azimuths(theta_short):
    """Azimuths (rad) of B_1..B_6: leg 2k+1 goes to 120k - 60 + thb2/2, leg 2k+2 to 120k + 60 - thb2/2."""
    azimuths = []
    for k in range(3):
        centre = k * TWO_THIRDS_PI
        azimuths += [centre - SIXTY_DEG + theta_short / 2.0, centre + SIXTY_DEG - theta_short / 2.0]
    return azimuths


def semi_regular_joints(design):
    """Joints of a semi-regular design [a1, a2, b1, b2, zp] (5,).

    Returns (base (6, 3) in the base frame, z = 0; platform (6, 3) in the platform frame, z = 0),
    both in the unit of the design. Row i is joint i + 1; leg i joins base row i to platform row i.
    """
    a1, a2, b1, b2 = design[0], design[1], design[2], design[3]
    _, theta_a2 = hexagon_angles(a1, a2)
    _, theta_b2 = hexagon_angles(b1, b2)
    base = _circle_points(hexagon_radius_expr(a1, a2), base_azimuths(theta_a2))
    platform = _circle_points(hexagon_radius_expr(b1, b2), platform_azimuths(theta_b2))
    return base, platform
