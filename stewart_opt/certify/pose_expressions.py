"""M(p) and dM/dp_k written once as explicit expressions of the pose offsets p (6,), for any arithmetic.

The closed forms (R = Rz Ry Rx and its partials written out, dn_i/dp_k = (dv - n (n . dv)) / |v|)
evaluate float arrays (numpy: the tests' reference for dM at many poses at once) or build
expressions of another arithmetic (codac's, measured in docs/formulation.md): `ops` supplies
cos, sin and sqrt, and the constants (the design's joints, the k_ij coefficients, the rigid rows'
unit edges) are passed in already converted to the arithmetic's constants.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Constants:
    """The design's constants in one arithmetic: base (6 x 3), platform (6 x 3, z = 0), k (6 x 3)
    coefficients of the three points, edges (3 x 2) unit vectors T'_a - T'_b of the rigid rows
    in the platform frame, zp the neutral height."""

    base: list
    platform: list
    k: list
    edges: list
    zp: object


def rotation_terms(p, ops):
    """(R, [dR/droll, dR/dpitch, dR/dyaw]) as 3 x 3 nested lists, R = Rz(yaw) Ry(pitch) Rx(roll)."""
    cr, sr = ops.cos(p[3]), ops.sin(p[3])
    cp, sp = ops.cos(p[4]), ops.sin(p[4])
    cy, sy = ops.cos(p[5]), ops.sin(p[5])
    # Closed forms of Rz Ry Rx and its partials (no products with zero entries).
    R = [
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ]
    d_roll = [
        [None, cy * sp * cr + sy * sr, -cy * sp * sr + sy * cr],
        [None, sy * sp * cr - cy * sr, -sy * sp * sr - cy * cr],
        [None, cp * cr, -cp * sr],
    ]
    d_pitch = [
        [-cy * sp, cy * cp * sr, cy * cp * cr],
        [-sy * sp, sy * cp * sr, sy * cp * cr],
        [-cp, -sp * sr, -sp * cr],
    ]
    d_yaw = [
        [-sy * cp, -sy * sp * sr - cy * cr, -sy * sp * cr + cy * sr],
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [None, None, None],
    ]
    return R, [d_roll, d_pitch, d_yaw]


def _rotate(R, point):
    """R (3 x 3, None = 0) times a platform point (x, y, 0): the z column never enters."""
    out = []
    for r in range(3):
        terms = [R[r][c] * point[c] for c in range(2) if R[r][c] is not None]
        out.append(None if not terms else (terms[0] if len(terms) == 1 else terms[0] + terms[1]))
    return out


def _dot(a, b):
    terms = [x * y for x, y in zip(a, b) if x is not None and y is not None]
    total = terms[0]
    for t in terms[1:]:
        total = total + t
    return total


def pose_terms(p, constants: Constants, ops, axes=range(6)):
    """Expressions at offsets p (6 entries of the arithmetic):

    M: 81 entries (row-major 9 x 9); legs: 6 lengths; vectors: 6 x 3 leg vectors;
    cos_base, cos_platform: 6 cosines of the joint angles; dM: {axis: 81 entries of dM/dp_axis,
    None for a structural zero}, for each axis in `axes`.
    """
    base, platform, k = constants.base, constants.platform, constants.k
    R, dR = rotation_terms(p, ops)
    position = [p[0], p[1], p[2] + constants.zp]
    joints = [_rotate(R, b) for b in platform]
    vectors = [[position[r] + joints[i][r] - base[i][r] for r in range(3)] for i in range(6)]
    legs = [ops.sqrt(_dot(v, v)) for v in vectors]
    units = [[v[r] / legs[i] for r in range(3)] for i, v in enumerate(vectors)]
    rigid = [_rotate(R, e) for e in constants.edges]

    def matrix(unit_rows, edge_cols):
        """The 81 entries of [k_ij n_i^T per leg; the three rigid rows] from units and rotated edges."""
        rows = [[None if u is None else k[i][j] * u for j in range(3) for u in unit_rows[i]] for i in range(6)]
        e0, e1, e2 = edge_cols
        neg = [[None if v is None else -v for v in e] for e in edge_cols]
        zero = [None] * 3
        rows += [e0 + neg[0] + zero, zero + e1 + neg[1], neg[2] + zero + e2]
        return [entry for row in rows for entry in row]

    M = matrix(units, rigid)
    dM = {}
    for axis in axes:
        if axis < 3:
            moves = [[1.0 if r == axis else None for r in range(3)] for _ in range(6)]
        else:
            moves = [_rotate(dR[axis - 3], b) for b in platform]
        d_units = []
        for i in range(6):
            # dn/dp = (dv - n (n . dv)) / |v|
            along = _dot(units[i], moves[i])
            d_units.append(
                [((0 if moves[i][r] is None else moves[i][r]) - units[i][r] * along) / legs[i] for r in range(3)]
            )
        edge_cols = [[None] * 3] * 3 if axis < 3 else [_rotate(dR[axis - 3], e) for e in constants.edges]
        dM[axis] = matrix(d_units, edge_cols)
    normal = [R[r][2] for r in range(3)]
    cos_platform = [_dot(u, normal) for u in units]
    return {
        "M": M,
        "legs": legs,
        "vectors": vectors,
        "cos_base": [u[2] for u in units],
        "cos_platform": cos_platform,
        "dM": dM,
    }
