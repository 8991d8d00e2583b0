"""The interval model of M over a box of poses in outward-rounded numpy intervals (float_intervals.py).

The same enclosures as IntervalModel (interval_model.py: natural extension and centred form,
intersected; dM/dp_k from the tighter unit vectors and lengths), computed a whole array at a
time and returned as numpy (mid, rad) arrays, which the singular-value bounds take directly.
sin and cos of the three angles come from arb (python-flint). J is not modelled here (the arb
model serves cond(J) and the physical indices).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import arb as arb_support
from .arb import arb, interval
from .float_intervals import Intervals, matmul
from .interval_model import Geometry, IntervalModel

#: Rigid rows of M: the edges (a, b) = (1, 2), (2, 3), (3, 1) of the three points.
_EDGES = ((0, 1), (1, 2), (2, 0))


def _from_ball(ball) -> tuple[float, float]:
    """Float ends (one float outward) of an arb ball."""
    return float(np.nextafter(float(ball.lower()), -np.inf)), float(np.nextafter(float(ball.upper()), np.inf))


def _angle_terms(balls):
    """cos and sin Intervals (3,) of the roll, pitch, yaw balls (arb), from arb's outward-rounded functions."""
    ends = [_from_ball(f(b)) for b in balls for f in (arb.cos, arb.sin)]
    lo, hi = np.array(ends).T
    return Intervals(lo[0::2], hi[0::2]), Intervals(lo[1::2], hi[1::2])


#: R = Rz(yaw) Ry(pitch) Rx(roll) and its partials along roll, pitch, yaw, entry by entry (row-major),
#: as sums of signed products of cr, sr, cp, sp, cy, sy ("0": a structural zero).
_ROTATION_TERMS = (
    ("cy cp", "cy sp sr - sy cr", "cy sp cr + sy sr",
     "sy cp", "sy sp sr + cy cr", "sy sp cr - cy sr",
     "- sp", "cp sr", "cp cr"),
    ("0", "cy sp cr + sy sr", "sy cr - cy sp sr",
     "0", "sy sp cr - cy sr", "- sy sp sr - cy cr",
     "0", "cp cr", "- cp sr"),
    ("- cy sp", "cy cp sr", "cy cp cr",
     "- sy sp", "sy cp sr", "sy cp cr",
     "- cp", "- sp sr", "- sp cr"),
    ("- sy cp", "- sy sp sr - cy cr", "cy sr - sy sp cr",
     "cy cp", "cy sp sr - sy cr", "cy sp cr + sy sr",
     "0", "0", "0"),
)  # fmt: skip
_FACTORS = ("cr", "sr", "cp", "sp", "cy", "sy", "1")


def _monomial_tables():
    """(index (4 * 9, 2, 3) into [cos, sin, 1] factors, sign (4 * 9, 2)) of _ROTATION_TERMS: two
    monomials of three factors per entry, padded with the factor 1 and sign 0."""
    index = np.full((36, 2, 3), 6)
    sign = np.zeros((36, 2))
    for e, text in enumerate(term for matrix in _ROTATION_TERMS for term in matrix):
        if text == "0":
            continue
        tokens = text.replace("- ", "-").replace("+ ", "+").split()
        monomials, current = [], None
        for token in tokens:
            if token[0] in "+-" or current is None:
                current = [-1.0 if token[0] == "-" else 1.0, []]
                monomials.append(current)
                token = token.lstrip("+-")
            current[1].append(_FACTORS.index(token))
        for m, (value, factors) in enumerate(monomials):
            sign[e, m] = value
            index[e, m, : len(factors)] = factors
    return index, sign


_INDEX, _SIGN = _monomial_tables()


def _rotations(cos: Intervals, sin: Intervals):
    """R (3, 3) and dR/d(roll, pitch, yaw) (3, 3, 3) as Intervals from the angles' cos, sin (3,)."""
    lo = np.array([cos.lo[0], sin.lo[0], cos.lo[1], sin.lo[1], cos.lo[2], sin.lo[2], 1.0])
    hi = np.array([cos.hi[0], sin.hi[0], cos.hi[1], sin.hi[1], cos.hi[2], sin.hi[2], 1.0])
    factors = Intervals(lo[_INDEX], hi[_INDEX])  # (36, 2, 3)
    monomials = (factors[:, :, 0] * factors[:, :, 1]) * factors[:, :, 2] * _SIGN
    entries = monomials[:, 0] + monomials[:, 1]
    R = Intervals(entries.lo[:9].reshape(3, 3), entries.hi[:9].reshape(3, 3))
    return R, Intervals(entries.lo[9:].reshape(3, 3, 3), entries.hi[9:].reshape(3, 3, 3))


@dataclass
class PointArrays:
    """Enclosures at one pose: M as (mid, rad) float arrays (9, 9); legs (6,), cos_base, cos_platform
    (6,) and leg vectors (6, 3) as Intervals."""

    M: tuple
    legs: Intervals
    vectors: Intervals
    cos_base: Intervals
    cos_platform: Intervals


@dataclass
class BoxArrays:
    """Enclosures over a box: M (mid, rad) (9, 9); legs, cos_base, cos_platform Intervals (6,); the
    centre's PointArrays and offset (6,); displacement (6,) >= |v_i(p) - v_i(c)|; split_weight (6,);
    deviations: arb balls of P_k - c_k per active axis; dM: (mid, rad) (axes, 9, 9)."""

    centre: PointArrays
    centre_offset: np.ndarray
    M: tuple
    legs: Intervals
    cos_base: Intervals
    cos_platform: Intervals
    displacement: np.ndarray
    split_weight: np.ndarray
    deviations: list
    dM: tuple


class FloatIntervalModel:
    """M, legs and joint-angle cosines of one geometry at poses and over boxes of offsets (6,), in numpy intervals."""

    def __init__(self, geometry: Geometry):
        arb_support.require()
        self.geometry = geometry
        reference = IntervalModel(geometry)  # its arb constants: k_ij and the unit edges
        k = [_from_ball(v) for row in reference._k for v in row]
        self._k = Intervals(*np.array(k).T.reshape(2, 6, 3))
        edges = [_from_ball(reference._edges[r, c]) for c in range(3) for r in range(2)]
        self._edges = Intervals(*np.array(edges).T.reshape(2, 3, 2))  # (edge, xy)
        self._base = np.array(geometry.base, dtype=float)
        self._platform = np.array(geometry.platform[:, :2], dtype=float).T  # (2, 6): z = 0
        self._zp = float(geometry.zp)

    def _pose_terms(self, balls, position: Intervals, trig=None):
        """Legs, units, R and its derivatives for the angle balls (3 arb) and position Intervals (3,);
        trig: their (cos, sin) Intervals if already taken."""
        cos, sin = _angle_terms(balls) if trig is None else trig
        R, dR = _rotations(cos, sin)
        joints = matmul(R[:, :2], self._platform)  # (3, 6)
        vectors = Intervals(position.lo[:, None], position.hi[:, None]) + joints - self._base.T  # (3, 6)
        legs = vectors.square().sum(axis=0).sqrt()
        units = vectors / legs
        return R, dR, vectors, legs, units

    def _assemble(self, units: Intervals, R_edges: Intervals) -> Intervals:
        """M (.., 9, 9) from units (.., 3, 6) and the rotated edges (.., 3, 3) [xyz, edge]: rows
        k_ij n_i^T and the rigid rows [e1, -e1, 0], [0, e2, -e2], [-e3, 0, e3] (negation is exact)."""
        batch = units.lo.shape[:-2]
        n = Intervals(np.swapaxes(units.lo, -1, -2)[..., None, :], np.swapaxes(units.hi, -1, -2)[..., None, :])
        top = self._k[:, :, None] * n  # (.., 6, 3, 3): [i, j, m] = k_ij n_im
        lo, hi = np.zeros((*batch, 9, 9)), np.zeros((*batch, 9, 9))
        lo[..., :6, :], hi[..., :6, :] = top.lo.reshape(*batch, 6, 9), top.hi.reshape(*batch, 6, 9)
        for row, (plus, minus) in enumerate(((0, 1), (1, 2), (2, 0))):
            lo[..., 6 + row, 3 * plus : 3 * plus + 3] = R_edges.lo[..., :, row]
            hi[..., 6 + row, 3 * plus : 3 * plus + 3] = R_edges.hi[..., :, row]
            lo[..., 6 + row, 3 * minus : 3 * minus + 3] = -R_edges.hi[..., :, row]
            hi[..., 6 + row, 3 * minus : 3 * minus + 3] = -R_edges.lo[..., :, row]
        return Intervals(lo, hi)

    def _rotated_edges(self, R: Intervals) -> Intervals:
        """R (.., 3, 3) times the unit edges (z = 0): (.., 3, 3) [xyz, edge]."""
        return matmul(R[..., :2], Intervals(self._edges.lo.T, self._edges.hi.T))

    def _point(self, offset):
        """(PointArrays, R, dR, units) at one offset (6,)."""
        offset = np.asarray(offset, dtype=float)
        position = Intervals(offset[:3]) + np.array([0.0, 0.0, self._zp])
        angles = [arb(float(v)) for v in offset[3:]]
        R, dR, vectors, legs, units = self._pose_terms(angles, position)
        M = self._assemble(units, self._rotated_edges(R))
        normal = R[:, 2]
        cos_platform = (units * Intervals(normal.lo[:, None], normal.hi[:, None])).sum(axis=0)
        return PointArrays(M.mid_rad(), legs, vectors, units[2], cos_platform), R, dR, units

    def at(self, offset) -> PointArrays:
        """Enclosures at one offset (6,) (length, radians)."""
        return self._point(offset)[0]

    def _moves(self, dR: Intervals, active):
        """dv_i/dp_k (A, 3, 6) and dR/dp_k (A, 3, 3) for the active axes: translations move p only
        (dR = 0), rotations move R b_i."""
        A = len(active)
        rotated = matmul(dR[:, :, :2], self._platform)  # (3 angles, 3, 6)
        moves_lo, moves_hi = np.zeros((A, 3, 6)), np.zeros((A, 3, 6))
        rot_lo, rot_hi = np.zeros((A, 3, 3)), np.zeros((A, 3, 3))
        for a, k in enumerate(active):
            if k < 3:
                moves_lo[a, k], moves_hi[a, k] = 1.0, 1.0
            else:
                moves_lo[a], moves_hi[a] = rotated.lo[k - 3], rotated.hi[k - 3]
                rot_lo[a], rot_hi[a] = dR.lo[k - 3], dR.hi[k - 3]
        return Intervals(moves_lo, moves_hi), Intervals(rot_lo, rot_hi)

    def _second_moves(self, cos: Intervals, sin: Intervals, active):
        """d2v_i/dp_k dp_j (A, A, 3, 6) and d2R/dp_k dp_j (A, A, 3, 3) over the angles' cos, sin (3,)."""
        A = len(active)
        d2R = _second_rotations(cos, sin)  # (3, 3, 3, 3): [angle, angle, r, c]
        moved = matmul(d2R[..., :2], self._platform)  # (3, 3, 3, 6)
        moves = np.zeros((2, A, A, 3, 6))
        rot = np.zeros((2, A, A, 3, 3))
        for a, k in enumerate(active):
            for b, j in enumerate(active):
                if k >= 3 and j >= 3:
                    moves[0, a, b], moves[1, a, b] = moved.lo[k - 3, j - 3], moved.hi[k - 3, j - 3]
                    rot[0, a, b], rot[1, a, b] = d2R.lo[k - 3, j - 3], d2R.hi[k - 3, j - 3]
        return Intervals(moves[0], moves[1]), Intervals(rot[0], rot[1])

    def over(self, low, high, centred_derivatives: bool = True) -> BoxArrays:
        """Enclosures over the box of offsets low <= p <= high (6,) (length, radians).

        centred_derivatives: also enclose dM/dp_k by its centred form dM_k(c) + sum_j
        [d2M/dp_k dp_j](P) (P_j - c_j) and keep the meet with the natural one (tighter, dearer)."""
        low, high = np.asarray(low, dtype=float), np.asarray(high, dtype=float)
        balls = [interval(lo, hi) for lo, hi in zip(low, high)]
        active = [k for k in range(6) if high[k] > low[k]]
        centre_offset = low.copy()
        for k in active:
            centre_offset[k] = float(balls[k].mid())
        deviations = [balls[k] - centre_offset[k] for k in active]
        centre, _, centre_dR, centre_units = self._point(centre_offset)
        position = Intervals(low[:3], high[:3]) + np.array([0.0, 0.0, self._zp])
        cos, sin = _angle_terms(balls[3:])
        R, dR, vectors, legs, units = self._pose_terms(balls[3:], position, (cos, sin))
        if not active:
            return BoxArrays(
                centre, centre_offset, centre.M, legs, units[2], centre.cos_platform, np.zeros(6), np.zeros(6),
                [], (np.zeros((0, 9, 9)), np.zeros((0, 9, 9))),
            )  # fmt: skip
        steps = Intervals(*np.array([_from_ball(d) for d in deviations]).T)  # (A,)
        normal = R[:, 2]
        moves, d_rotations = self._moves(dR, active)
        d_normal = d_rotations[:, :, 2:3]  # (A, 3, 1)

        def unit_derivatives(n: Intervals, length: Intervals, moves: Intervals):
            along = (n * moves).sum(axis=1)  # (A, 6)
            return along, (moves - n * along[:, None, :]) / length

        along, d_units = unit_derivatives(units, legs, moves)  # (A, 6), (A, 3, 6)
        step = steps[:, None, None]
        shift_units = (d_units * step).sum(axis=0)  # (3, 6)
        shift_legs = (along * steps[:, None]).sum(axis=0)
        shift_vectors = (moves * step).sum(axis=0)
        n3 = normal[:, None]
        d_cos_platform = (d_units * n3).sum(axis=1) + (units * d_normal).sum(axis=1)  # (A, 6)
        shift_platform = (d_cos_platform * steps[:, None]).sum(axis=0)
        split_weight = np.zeros(6)
        split_weight[active] = d_units.magnitude().sum(axis=(1, 2)) * steps.magnitude()

        units_box = units.intersect(centre_units + shift_units)
        M_box = self._assemble(units_box, self._rotated_edges(R))
        # Centred form of M: M(c) + rows k_ij (sum_k dn_i/dp_k step_k), rigid rows (sum_k dR_k step_k) e_ab.
        shift = self._assemble(shift_units, self._rotated_edges((d_rotations * step).sum(axis=0)))
        centre_mid, centre_rad = centre.M
        centre_M = Intervals(_down(centre_mid - centre_rad), _up(centre_mid + centre_rad))
        M = M_box.intersect(centre_M + shift)
        leg_box = legs.intersect(centre.legs + shift_legs)
        along, tight = unit_derivatives(units_box, leg_box, moves)
        d_units = d_units.intersect(tight)
        cos_base = units_box[2]
        cos_platform = (units_box * n3).sum(axis=0).intersect(centre.cos_platform + shift_platform)
        parts = (vectors - centre.vectors).intersect(shift_vectors)
        displacement = _up(np.sqrt(_up(_up(parts.magnitude() ** 2).sum(axis=0) * (1 + 4 * np.finfo(float).eps))))
        d_edges = self._rotated_edges(d_rotations)
        dM = self._assemble(d_units, d_edges)  # (A, 9, 9)
        if centred_derivatives:
            second, second_rotations = self._second_moves(cos, sin, active)
            # d2n_i/dp_k dp_j = (v_kj - n (n . v_kj) - dn_j a_k - dn_k a_j - n (dn_j . v_k)) / |v|, a_k = n . v_k,
            # v_k = dv_i/dp_k, v_kj its derivative (the derivative of dn_k = (v_k - n a_k) / |v|).
            n = units_box
            term = second - n * (n * second).sum(axis=2)[:, :, None, :]
            term = term - d_units[None] * along[:, None, None, :] - d_units[:, None] * along[None, :, None, :]
            term = term - n * (d_units[None] * moves[:, None]).sum(axis=2)[:, :, None, :]
            hessian = self._assemble(term / leg_box, self._rotated_edges(second_rotations))  # (A, A, 9, 9)
            centre_moves, centre_rotations = self._moves(centre_dR, active)
            _, centre_d_units = unit_derivatives(centre_units, centre.legs, centre_moves)
            centre_dM = self._assemble(centre_d_units, self._rotated_edges(centre_rotations))
            dM = dM.intersect(centre_dM + (hessian * steps[None, :, None, None]).sum(axis=1))
        return BoxArrays(
            centre,
            centre_offset,
            M.mid_rad(),
            leg_box,
            cos_base,
            cos_platform,
            displacement,
            split_weight,
            deviations,
            dM.mid_rad(),
        )


#: The factors Rx, Ry, Rz and their first and second derivatives, entry by entry (row-major):
#: an index into [cos, sin, 1, 0] of the angle and a sign.
_FACTOR_TERMS = (
    (("1", "0", "0", "0", "c", "-s", "0", "s", "c"),
     ("0", "0", "0", "0", "-s", "-c", "0", "c", "-s"),
     ("0", "0", "0", "0", "-c", "s", "0", "-s", "-c")),
    (("c", "0", "s", "0", "1", "0", "-s", "0", "c"),
     ("-s", "0", "c", "0", "0", "0", "-c", "0", "-s"),
     ("-c", "0", "-s", "0", "0", "0", "s", "0", "-c")),
    (("c", "-s", "0", "s", "c", "0", "0", "0", "1"),
     ("-s", "-c", "0", "c", "-s", "0", "0", "0", "0"),
     ("-c", "s", "0", "-s", "-c", "0", "0", "0", "0")),
)  # fmt: skip


def _factor(cos: Intervals, sin: Intervals, angle: int, order: int) -> Intervals:
    """The order-th derivative (0, 1, 2) of Rx, Ry or Rz (angle 0, 1, 2) as Intervals (3, 3)."""
    values = {"c": cos[angle], "s": sin[angle]}
    lo, hi = np.zeros(9), np.zeros(9)
    for e, text in enumerate(_FACTOR_TERMS[angle][order]):
        if text == "1":
            lo[e] = hi[e] = 1.0
        elif text != "0":
            v = values[text[-1]]
            lo[e], hi[e] = (-v.hi, -v.lo) if text[0] == "-" else (v.lo, v.hi)
    return Intervals(lo.reshape(3, 3), hi.reshape(3, 3))


def _second_rotations(cos: Intervals, sin: Intervals) -> Intervals:
    """d2R / d angle_a d angle_b (3, 3, 3, 3) of R = Rz Ry Rx: Rz^(nz) Ry^(ny) Rx^(nx), n the derivative counts."""
    factors = [[_factor(cos, sin, angle, order) for order in range(3)] for angle in range(3)]
    pairs = [(a, b) for a in range(3) for b in range(3)]
    count = [[(a == angle) + (b == angle) for angle in range(3)] for a, b in pairs]
    X = _stack9([factors[0][c[0]] for c in count])
    Y = _stack9([factors[1][c[1]] for c in count])
    Z = _stack9([factors[2][c[2]] for c in count])
    out = matmul(matmul(Z, Y), X)
    return Intervals(out.lo.reshape(3, 3, 3, 3), out.hi.reshape(3, 3, 3, 3))


def _stack9(parts) -> Intervals:
    return Intervals(np.stack([p.lo for p in parts]), np.stack([p.hi for p in parts]))


def _down(x):
    return np.nextafter(x, -np.inf)


def _up(x):
    return np.nextafter(x, np.inf)
