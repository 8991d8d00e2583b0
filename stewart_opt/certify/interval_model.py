"""Interval model of a hexapod over a box of poses: M, J, leg lengths and joint-angle cosines.

Everything is arb ball arithmetic (outward rounded). Over a box P of offsets with centre c,
each quantity f gets two enclosures, both containing f(p) for every p in P, and keeps their
intersection:

- the centred (mean-value) form f(c) + sum_k [df/dp_k](P) (P_k - c_k), with the derivatives
  enclosed over the whole box; its width shrinks quadratically with the box;
- the natural extension f(P), the same formulas evaluated on the box's intervals.

The joint coordinates, the three points and L are the design's floating-point values, taken
as exact.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model.design import design_vector, hexagon_radius
from ..model.functions import semi_regular_model
from ..model.three_points import ThreePoints
from . import arb as arb_support
from .arb import arb, arb_mat, intersection, interval

#: Pose columns: x, y, z (length), roll, pitch, yaw (radians); translations first.
TRANSLATIONS = (0, 1, 2)


@dataclass(frozen=True)
class Geometry:
    """A 6-6 platform as floats: base (6, 3), platform (6, 3) in the platform frame (z = 0),
    the points T' (3, 2) in the platform frame, the neutral height zp, the length L of J (or
    None: no J), the platform radius (length)."""

    base: np.ndarray
    platform: np.ndarray
    points: np.ndarray
    zp: float
    length: float | None
    platform_radius: float


def design_geometry(design, three_points: ThreePoints = ThreePoints(), length: float | None = None) -> Geometry:
    """Geometry of a semi-regular design [a1, a2, b1, b2, zp] (5,) from the model's Functions."""
    vector = design_vector(design)
    out = semi_regular_model(three_points)(design=vector, pose=[0, 0, vector[4], 0, 0, 0], length=1.0)
    return Geometry(
        base=np.array(out["base"], dtype=float),
        platform=np.array(out["platform"], dtype=float),
        points=np.array(out["points_xy"], dtype=float),
        zp=float(vector[4]),
        length=length,
        platform_radius=hexagon_radius(vector[2], vector[3]),
    )


def rotation_balls(roll, pitch, yaw, derivatives: bool):
    """R = Rz Ry Rx as arb_mat (3, 3), and with derivatives [dR/droll, dR/dpitch, dR/dyaw]."""
    cr, sr, cp, sp, cy, sy = roll.cos(), roll.sin(), pitch.cos(), pitch.sin(), yaw.cos(), yaw.sin()
    rx = arb_mat([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    ry = arb_mat([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rz = arb_mat([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    rotation = rz * ry * rx
    if not derivatives:
        return rotation, None
    drx = arb_mat([[0, 0, 0], [0, -sr, -cr], [0, cr, -sr]])
    dry = arb_mat([[-sp, 0, cp], [0, 0, 0], [-cp, 0, -sp]])
    drz = arb_mat([[-sy, -cy, 0], [cy, -sy, 0], [0, 0, 0]])
    return rotation, [rz * ry * drx, rz * dry * rx, drz * ry * rx]


def _dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _cross(a, b):
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def _columns(matrix, count: int):
    """arb_mat (3, count) -> list of count 3-lists."""
    return [[matrix[r, c] for r in range(3)] for c in range(count)]


@dataclass
class PointValues:
    """Enclosures (tiny balls) at one pose: M (9, 9) and J (6, 6) or None as arb_mat, legs
    (6 arb), leg vectors (6 x 3 arb), cosines of the base and platform joint angles (6 arb)."""

    M: object
    J: object
    legs: list
    vectors: list
    cos_base: list
    cos_platform: list


@dataclass
class BoxValues:
    """Enclosures over a box of poses: every field as in PointValues (as balls containing the
    value at every pose of the box) plus the centre's PointValues, the displacement bound of
    each leg vector (6 floats, |v_i(p) - v_i(c)| over the box), a per-axis split weight, and for
    each non-degenerate axis k its deviation ball P_k - c_k and the enclosures over the box of
    dM/dp_k (arb_mat 9 x 9) and dJ/dp_k (6 x 6, or None)."""

    centre: PointValues
    centre_offset: np.ndarray
    M: object
    J: object
    legs: list
    cos_base: list
    cos_platform: list
    displacement: np.ndarray
    split_weight: np.ndarray
    deviations: list
    dM: list
    dJ: list | None


class IntervalModel:
    """Interval evaluation of one geometry at poses and over boxes of offsets (6,) about the neutral pose."""

    def __init__(self, geometry: Geometry):
        arb_support.require()
        self.geometry = geometry
        self._base = [[arb(float(v)) for v in row] for row in geometry.base]
        self._platform_matrix = arb_mat([[float(v) for v in geometry.platform[:, r]] for r in range(3)])
        points = [[arb(float(v)) for v in row] for row in geometry.points]
        self._k = [self._coefficients(points, row) for row in geometry.platform]
        # Rigid rows of M: R (T'_a - T'_b) / |T'_a - T'_b| for (a, b) = (1, 2), (2, 3), (3, 1).
        edges = []
        for a, b in ((0, 1), (1, 2), (2, 0)):
            dx, dy = points[a][0] - points[b][0], points[a][1] - points[b][1]
            norm = (dx * dx + dy * dy).sqrt()
            edges.append([dx / norm, dy / norm, arb(0)])
        self._edges = arb_mat([[edges[c][r] for c in range(3)] for r in range(3)])
        self._length = None if geometry.length is None else arb(float(geometry.length))

    @staticmethod
    def _coefficients(points, joint):
        """k_i1, k_i2, k_i3 of one platform joint (Cramer's rule, as model.three_points)."""
        e1 = [points[0][0] - points[2][0], points[0][1] - points[2][1]]
        e2 = [points[1][0] - points[2][0], points[1][1] - points[2][1]]
        r = [arb(float(joint[0])) - points[2][0], arb(float(joint[1])) - points[2][1]]
        det = e1[0] * e2[1] - e1[1] * e2[0]
        k1 = (r[0] * e2[1] - r[1] * e2[0]) / det
        k2 = (e1[0] * r[1] - e1[1] * r[0]) / det
        return [k1, k2, 1 - k1 - k2]

    def _pose(self, values):
        """Absolute pose balls from offset balls (6 arb): z + zp."""
        return [values[0], values[1], values[2] + self.geometry.zp, *values[3:]]

    def _legs(self, pose, rotation):
        rotated = rotation * self._platform_matrix
        joints = _columns(rotated, 6)
        vectors = [[pose[r] + joints[i][r] - self._base[i][r] for r in range(3)] for i in range(6)]
        return joints, vectors

    def _assemble(self, units, rotation, joints):
        """M (9, 9) and J (6, 6) arb_mat from leg unit vectors, R and the rotated joints R b_i."""
        rows = [[self._k[i][j] * units[i][m] for j in range(3) for m in range(3)] for i in range(6)]
        edges = _columns(rotation * self._edges, 3)
        zero = [arb(0)] * 3
        rows.append(edges[0] + [-v for v in edges[0]] + zero)
        rows.append(zero + edges[1] + [-v for v in edges[1]])
        rows.append([-v for v in edges[2]] + zero + edges[2])
        M = arb_mat(rows)
        J = None
        if self._length is not None:
            J = arb_mat([units[i] + [v / self._length for v in _cross(joints[i], units[i])] for i in range(6)])
        return M, J

    def at(self, offset) -> PointValues:
        """Enclosures at one offset (6,) (length, radians)."""
        pose = self._pose([arb(float(v)) for v in offset])
        rotation, _ = rotation_balls(pose[3], pose[4], pose[5], derivatives=False)
        joints, vectors = self._legs(pose, rotation)
        legs = [_dot(v, v).sqrt() for v in vectors]
        units = [[v[r] / legs[i] for r in range(3)] for i, v in enumerate(vectors)]
        M, J = self._assemble(units, rotation, joints)
        normal = [rotation[r, 2] for r in range(3)]
        return PointValues(M, J, legs, vectors, [u[2] for u in units], [_dot(u, normal) for u in units])

    def over(self, low, high) -> BoxValues:
        """Enclosures over the box of offsets low <= p <= high (6,) (length, radians)."""
        low, high = np.asarray(low, dtype=float), np.asarray(high, dtype=float)
        balls = [interval(lo, hi) for lo, hi in zip(low, high)]
        active = [k for k in range(6) if high[k] > low[k]]
        centre_offset = low.copy()
        for k in active:
            centre_offset[k] = float(balls[k].mid())
        deviation = {k: balls[k] - centre_offset[k] for k in active}
        centre = self.at(centre_offset)

        pose = self._pose(balls)
        rotation, d_rotation = rotation_balls(pose[3], pose[4], pose[5], derivatives=True)
        joints, vectors = self._legs(pose, rotation)
        legs = [_dot(v, v).sqrt() for v in vectors]
        units = [[v[r] / legs[i] for r in range(3)] for i, v in enumerate(vectors)]
        normal = [rotation[r, 2] for r in range(3)]

        # Derivatives over the box of the joints R b_i (rotation axes; translations move p only).
        d_joints = {k: _columns(d_rotation[k - 3] * self._platform_matrix, 6) for k in active if k >= 3}
        zero, one = arb(0), arb(1)
        unit_axes = {k: [one if r == k else zero for r in range(3)] for k in TRANSLATIONS}
        shift_units, shift_legs, shift_vectors, shift_cross, shift_platform = [], [], [], [], []
        split_weight = np.zeros(6)
        d_units = {k: [] for k in active}
        d_crosses = {k: [] for k in active}
        for i in range(6):
            n, length = units[i], legs[i]
            du_sum, dl_sum, dv_sum = [zero] * 3, zero, [zero] * 3
            dc_sum, dp_sum = [zero] * 3, zero
            for k in active:
                dv = unit_axes[k] if k < 3 else d_joints[k][i]
                along = _dot(n, dv)
                dn = [(dv[r] - n[r] * along) / length for r in range(3)]
                d_units[k].append(dn)
                step = deviation[k]
                du_sum = [du_sum[r] + dn[r] * step for r in range(3)]
                dl_sum = dl_sum + along * step
                dv_sum = [dv_sum[r] + dv[r] * step for r in range(3)]
                d_normal = [zero] * 3 if k < 3 else [d_rotation[k - 3][r, 2] for r in range(3)]
                dp_sum = dp_sum + (_dot(dn, normal) + _dot(n, d_normal)) * step
                if self._length is not None:
                    d_joint = [zero] * 3 if k < 3 else d_joints[k][i]
                    dcross = [a + b for a, b in zip(_cross(d_joint, n), _cross(joints[i], dn))]
                    dc_sum = [dc_sum[r] + dcross[r] * step for r in range(3)]
                    d_crosses[k].append(dcross)
                split_weight[k] += sum(float(v.abs_upper()) for v in dn) * float(step.abs_upper())
            shift_units.append(du_sum)
            shift_legs.append(dl_sum)
            shift_vectors.append(dv_sum)
            shift_cross.append(dc_sum)
            shift_platform.append(dp_sum)

        centred_units = [
            [centre_unit + shift for centre_unit, shift in zip(c, s)]
            for c, s in zip(
                [[v[r] / centre.legs[i] for r in range(3)] for i, v in enumerate(centre.vectors)], shift_units
            )
        ]
        units_box = [[a.intersection(b) for a, b in zip(u, c)] for u, c in zip(units, centred_units)]
        M_box, J_box = self._assemble(units_box, rotation, joints)
        M = intersection(M_box, centre.M + self._rigid_shift(d_rotation, deviation, active, shift_units))
        J = None
        if self._length is not None:
            centre_J = centre.J
            rows = [shift_units[i] + [v / self._length for v in shift_cross[i]] for i in range(6)]
            J = intersection(J_box, centre_J + arb_mat(rows))
        leg_box = [a.intersection(c + s) for a, c, s in zip(legs, centre.legs, shift_legs)]
        # dM/dp_k again from the tighter unit vectors and lengths (both enclosures hold; keep their meet).
        for i in range(6):
            n, length = units_box[i], leg_box[i]
            for k in active:
                dv = unit_axes[k] if k < 3 else d_joints[k][i]
                along = _dot(n, dv)
                tight = [(dv[r] - n[r] * along) / length for r in range(3)]
                d_units[k][i] = [a.intersection(b) for a, b in zip(d_units[k][i], tight)]
        cos_base = [u[2] for u in units_box]
        cos_platform = [
            _dot(u, normal).intersection(c + s) for u, c, s in zip(units_box, centre.cos_platform, shift_platform)
        ]
        displacement = np.zeros(6)
        for i in range(6):
            natural = [vectors[i][r] - centre.vectors[i][r] for r in range(3)]
            parts = [a.intersection(b) for a, b in zip(natural, shift_vectors[i])]
            squares = [arb(float(p.abs_upper())) * arb(float(p.abs_upper())) for p in parts]
            displacement[i] = float((squares[0] + squares[1] + squares[2]).sqrt().upper())
        dM = [self._derivative(d_units[k], None if k < 3 else d_rotation[k - 3]) for k in active]
        dJ = None
        if self._length is not None:
            dJ = [
                arb_mat([d_units[k][i] + [v / self._length for v in d_crosses[k][i]] for i in range(6)]) for k in active
            ]
        return BoxValues(
            centre,
            centre_offset,
            M,
            J,
            leg_box,
            cos_base,
            cos_platform,
            displacement,
            split_weight,
            [deviation[k] for k in active],
            dM,
            dJ,
        )

    def _derivative(self, d_units, d_rotation):
        """dM/dp_k (arb_mat 9 x 9) from the leg units' derivatives and dR/dp_k (None: a translation)."""
        zero = arb(0)
        rows = [[self._k[i][j] * d_units[i][m] for j in range(3) for m in range(3)] for i in range(6)]
        if d_rotation is None:
            rows += [[zero] * 9 for _ in range(3)]
            return arb_mat(rows)
        edges = _columns(d_rotation * self._edges, 3)
        empty = [zero] * 3
        rows.append(edges[0] + [-v for v in edges[0]] + empty)
        rows.append(empty + edges[1] + [-v for v in edges[1]])
        rows.append([-v for v in edges[2]] + empty + edges[2])
        return arb_mat(rows)

    def _rigid_shift(self, d_rotation, deviation, active, shift_units):
        """arb_mat (9, 9): the centred form's shift of M, rows 1-6 k_ij dn_i, rows 7-9 dR e_ab."""
        zero = arb(0)
        shift = arb_mat(3, 3)
        for k in active:
            if k >= 3:
                shift = shift + d_rotation[k - 3] * deviation[k]
        rows = [[self._k[i][j] * shift_units[i][m] for j in range(3) for m in range(3)] for i in range(6)]
        edges = _columns(shift * self._edges, 3)
        empty = [zero] * 3
        rows.append(edges[0] + [-v for v in edges[0]] + empty)
        rows.append(empty + edges[1] + [-v for v in edges[1]])
        rows.append([-v for v in edges[2]] + empty + edges[2])
        return arb_mat(rows)
