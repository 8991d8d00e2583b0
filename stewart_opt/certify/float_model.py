"""The interval model of M and J over a box of poses in outward-rounded numpy intervals (float_intervals.py).

The same enclosures as IntervalModel (interval_model.py: natural extension and centred form,
intersected; dM/dp_k from the tighter unit vectors and lengths), computed a whole array at a
time and returned as numpy (mid, rad) arrays, which the singular-value bounds take directly.
sin and cos of the three angles come from arb (python-flint). J (rows [n_i, (R b_i x n_i) / L],
when the geometry has L) the same way, with dJ/dp_k = [dn_i, (dR_k b_i x n_i + R b_i x dn_i) / L]
and its second derivatives for the centred dJ and the Taylor form (the arb model still serves
the physical indices).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import arb as arb_support
from .arb import arb, interval
from .float_intervals import Intervals, matmul
from .float_intervals import step_up as _up
from .interval_model import Geometry, IntervalModel


def _from_ball(ball) -> tuple[float, float]:
    """Float ends (one float outward) of an arb ball."""
    return math.nextafter(float(ball.lower()), -math.inf), math.nextafter(float(ball.upper()), math.inf)


#: The spacing of doubles at 1 (twice the unit roundoff).
_EPS = np.finfo(float).eps


def _centred_derivative(centre: Intervals, hessian: Intervals, steps: Intervals) -> tuple[Intervals, np.ndarray]:
    """(the centred form of dF/dp_k over boxes, |d2F/dp_k dp_j| over them) from dF/dp_k at the
    centres (B, A, r, c), the Hessian enclosure (B, A, A, r, c) and the deviations P_j - c_j (B, A).

    sum_j [d2F/dp_k dp_j](P) (P_j - c_j) lies in +-sum_j |d2F/dp_k dp_j|(P) reach_j (the deviations'
    hull [-reach, reach] holds them): a sum of non-negative products, rounded up."""
    magnitude = hessian.magnitude()
    terms = magnitude.shape[2] + 2
    spread = _up(np.einsum("bkjmn,bj->bkmn", magnitude, steps.magnitude()) * (1 + 4 * terms * _EPS))
    return centre + Intervals(-spread, spread), magnitude


def _cross(a: Intervals, b) -> Intervals:
    """a x b over the xyz axis -2 of Intervals (.., 3, 6) (b Intervals or floats of that shape)."""
    b = b if isinstance(b, Intervals) else Intervals(b)
    parts = [a[..., (r + 1) % 3, :] * b[..., (r + 2) % 3, :] - a[..., (r + 2) % 3, :] * b[..., (r + 1) % 3, :]
             for r in range(3)]  # fmt: skip
    return _stack_axis(parts, -2)


def _stack_axis(parts, axis) -> Intervals:
    return Intervals(np.stack([p.lo for p in parts], axis=axis), np.stack([p.hi for p in parts], axis=axis))


def _rows(units: Intervals, crosses: Intervals, length: float) -> Intervals:
    """J-like rows (.., 6, 6) [n_i, c_i / L] from units and crosses (.., 3, 6)."""
    scaled = crosses / length
    lo = np.concatenate([np.swapaxes(units.lo, -1, -2), np.swapaxes(scaled.lo, -1, -2)], axis=-1)
    hi = np.concatenate([np.swapaxes(units.hi, -1, -2), np.swapaxes(scaled.hi, -1, -2)], axis=-1)
    return Intervals(lo, hi)


def _angle_terms(balls):
    """cos and sin Intervals (B, 3) of rows of roll, pitch, yaw balls (B x 3 arb), by arb (outward rounded)."""
    ends = np.array([[_from_ball(f(b)) for b in row for f in (arb.cos, arb.sin)] for row in balls])  # (B, 6, 2)
    return Intervals(ends[:, 0::2, 0], ends[:, 0::2, 1]), Intervals(ends[:, 1::2, 0], ends[:, 1::2, 1])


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
    """R (B, 3, 3) and dR/d(roll, pitch, yaw) (B, 3, 3, 3) as Intervals from the angles' cos, sin (B, 3)."""
    count = cos.lo.shape[0]
    one = np.ones((count, 1))
    lo = np.hstack([np.stack([cos.lo, sin.lo], axis=2).reshape(count, 6), one])  # [cr, sr, cp, sp, cy, sy, 1]
    hi = np.hstack([np.stack([cos.hi, sin.hi], axis=2).reshape(count, 6), one])
    factors = Intervals(lo[:, _INDEX], hi[:, _INDEX])  # (B, 36, 2, 3)
    monomials = (factors[..., 0] * factors[..., 1]) * factors[..., 2] * _SIGN
    entries = monomials[..., 0] + monomials[..., 1]  # (B, 36)
    R = Intervals(entries.lo[:, :9].reshape(count, 3, 3), entries.hi[:, :9].reshape(count, 3, 3))
    return R, Intervals(entries.lo[:, 9:].reshape(count, 3, 3, 3), entries.hi[:, 9:].reshape(count, 3, 3, 3))


@dataclass
class PointArrays:
    """Enclosures at one pose: M as (mid, rad) float arrays (9, 9); legs (6,), cos_base, cos_platform
    (6,) and leg vectors (6, 3) as Intervals; J as (mid, rad) (6, 6), or None without L."""

    M: tuple
    legs: Intervals
    vectors: Intervals
    cos_base: Intervals
    cos_platform: Intervals
    J: tuple | None = None


@dataclass
class BoxArrays:
    """Enclosures over a box: M (mid, rad) (9, 9); legs, cos_base, cos_platform Intervals (6,); the
    centre's PointArrays and offset (6,); displacement (6,) >= |v_i(p) - v_i(c)|; split_weight (6,);
    deviations: arb balls of P_k - c_k per active axis; dM: (mid, rad) (axes, 9, 9); taylor: dM/dp_k
    at the centre as (mid, rad) (axes, 9, 9) and |d2M/dp_j dp_k| over the box (axes, axes, 9, 9),
    the Taylor form's inputs of the vertex bounds (None without centred derivatives); J, dJ and
    taylor_J likewise for J (None without L); vectors (3, 6) and moves (axes, 3, 6): the leg
    vectors and dv_i/dp_k over the box (the second-order clearance bound)."""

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
    taylor: tuple | None = None
    J: tuple | None = None
    dJ: tuple | None = None
    taylor_J: tuple | None = None
    vectors: Intervals | None = None
    moves: Intervals | None = None


class FloatIntervalModel:
    """M, legs and joint-angle cosines of one geometry at poses and over boxes of offsets (6,), in numpy intervals.

    Internally every array has a leading axis over several boxes (B): one call of `over_many`
    costs about as much as one box, numpy's per-call overhead dominating at these sizes."""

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
        self._length = None if geometry.length is None else float(geometry.length)

    def _pose_terms(self, cos: Intervals, sin: Intervals, position: Intervals):
        """R (B, 3, 3), dR (B, 3, 3, 3), leg vectors (B, 3, 6), legs (B, 6), units (B, 3, 6) and
        the rotated joints R b_i (B, 3, 6) for the angles' cos, sin (B, 3) and positions (B, 3)."""
        R, dR = _rotations(cos, sin)
        joints = matmul(R[..., :2], self._platform)  # (B, 3, 6)
        vectors = position[:, :, None] + joints - self._base.T
        legs = vectors.square().sum(axis=1).sqrt()
        units = vectors / legs[:, None, :]
        return R, dR, vectors, legs, units, joints

    def _J(self, units: Intervals, joints: Intervals) -> Intervals | None:
        """J (.., 6, 6) from units and rotated joints (.., 3, 6); None without L."""
        return None if self._length is None else _rows(units, _cross(joints, units), self._length)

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

    def _points(self, offsets: np.ndarray):
        """(PointArrays (B,), dR (B, 3, 3, 3), units (B, 3, 6)) at offsets (B, 6)."""
        position = Intervals(offsets[:, :3]) + np.array([0.0, 0.0, self._zp])
        cos, sin = _angle_terms([[arb(float(v)) for v in row[3:]] for row in offsets])
        R, dR, vectors, legs, units, joints = self._pose_terms(cos, sin, position)
        M = self._assemble(units, self._rotated_edges(R))
        cos_platform = (units * R[:, :, 2][:, :, None]).sum(axis=1)
        J = self._J(units, joints)
        return PointValuesBatch(M, legs, vectors, units[:, 2], cos_platform, J), dR, units, joints

    def matrices(self, offsets) -> np.ndarray:
        """M (B, 9, 9) in floats at offsets (B, 6) (length, radians), sin and cos by numpy: for searches,
        not proofs (each entry within a few ulps of the exact one; nan where a leg has zero length)."""
        offsets = np.atleast_2d(np.asarray(offsets, dtype=float))
        angles = offsets[:, 3:]
        position = Intervals(offsets[:, :3]) + np.array([0.0, 0.0, self._zp])
        R, _, _, _, units, _ = self._pose_terms(Intervals(np.cos(angles)), Intervals(np.sin(angles)), position)
        mid, _ = self._assemble(units, self._rotated_edges(R)).mid_rad()
        return mid

    def at(self, offset) -> PointArrays:
        """Enclosures at one offset (6,) (length, radians)."""
        return self._points(np.asarray(offset, dtype=float)[None])[0].point(0)

    def _J_over_box(self, centre, centre_units, centre_joints, units, joints, d_units, moves, active, steps, second):
        """Per box ((J mid, rad), (dJ mid, rad) (A, 6, 6), Taylor inputs or None) over the boxes, as
        for M: J's natural enclosure met with its centred form J(c) + sum_k dJ_k(P) (P_k - c_k); with
        second = (d2v, d2n (B, A, A, 3, 6), dn at c, dv at c (B, A, 3, 6)) also dJ's centred form
        from d2J_kj = [d2n, (d2j x n + dj_k x dn_j + dj_j x dn_k + j x d2n) / L] and the Taylor inputs."""
        length = self._length
        d_joints = _joint_moves(moves, active)
        dJ = _J_derivatives(units, joints, d_units, d_joints, length)
        J = self._J(units, joints).intersect(centre.J + (dJ * steps[:, :, None, None]).sum(axis=1))
        taylor = [None] * len(steps.lo)
        if second is not None:
            second_joints, second_units, centre_d_units, centre_moves = second
            centre_dJ = _J_derivatives(
                centre_units, centre_joints, centre_d_units, _joint_moves(centre_moves, active), length
            )
            n, j = units[:, None, None], joints[:, None, None]
            dj_k, dj_j = d_joints[:, :, None], d_joints[:, None, :]
            dn_k, dn_j = d_units[:, :, None], d_units[:, None, :]
            crosses = _cross(second_joints, n) + _cross(dj_k, dn_j) + _cross(dj_j, dn_k) + _cross(j, second_units)
            hessian = _rows(second_units, crosses, length)  # (B, A, A, 6, 6)
            centred, h_mag = _centred_derivative(centre_dJ, hessian, steps)
            dJ = dJ.intersect(centred)
            centre_mid, centre_rad = centre_dJ.mid_rad()
            taylor = [(centre_mid[b], centre_rad[b], h_mag[b]) for b in range(len(taylor))]
        J_mid, J_rad = J.mid_rad()
        dJ_mid, dJ_rad = dJ.mid_rad()
        return [((J_mid[b], J_rad[b]), (dJ_mid[b], dJ_rad[b]), taylor[b]) for b in range(len(taylor))]

    def _moves(self, dR: Intervals, active):
        """dv_i/dp_k (B, A, 3, 6) and dR/dp_k (B, A, 3, 3) for the active axes: translations move p
        only (dR = 0), rotations move R b_i."""
        count, A = dR.lo.shape[0], len(active)
        rotated = matmul(dR[..., :2], self._platform)  # (B, 3 angles, 3, 6)
        moves_lo, moves_hi = np.zeros((count, A, 3, 6)), np.zeros((count, A, 3, 6))
        rot_lo, rot_hi = np.zeros((count, A, 3, 3)), np.zeros((count, A, 3, 3))
        for a, k in enumerate(active):
            if k < 3:
                moves_lo[:, a, k], moves_hi[:, a, k] = 1.0, 1.0
            else:
                moves_lo[:, a], moves_hi[:, a] = rotated.lo[:, k - 3], rotated.hi[:, k - 3]
                rot_lo[:, a], rot_hi[:, a] = dR.lo[:, k - 3], dR.hi[:, k - 3]
        return Intervals(moves_lo, moves_hi), Intervals(rot_lo, rot_hi)

    def _second_moves(self, cos: Intervals, sin: Intervals, active):
        """d2v_i/dp_k dp_j (B, A, A, 3, 6) and d2R/dp_k dp_j (B, A, A, 3, 3) over the angles' cos,
        sin (B, 3) (zero unless both axes are angles)."""
        count, A = cos.lo.shape[0], len(active)
        d2R = _second_rotations(cos, sin)  # (B, 3, 3, 3, 3): [box, angle, angle, r, c]
        moved = matmul(d2R[..., :2], self._platform)  # (B, 3, 3, 3, 6)
        where = np.array([a for a, k in enumerate(active) if k >= 3], dtype=int)
        angles = np.array([active[a] - 3 for a in where], dtype=int)
        moves = np.zeros((2, count, A, A, 3, 6))
        rot = np.zeros((2, count, A, A, 3, 3))
        target, source = (slice(None), where[:, None], where[None, :]), (slice(None), angles[:, None], angles[None, :])
        moves[0][target], moves[1][target] = moved.lo[source], moved.hi[source]
        rot[0][target], rot[1][target] = d2R.lo[source], d2R.hi[source]
        return Intervals(moves[0], moves[1]), Intervals(rot[0], rot[1])

    def over(self, low, high, centred_derivatives: bool = True) -> BoxArrays:
        """Enclosures over the box of offsets low <= p <= high (6,) (length, radians); see over_many."""
        low, high = np.asarray(low, dtype=float), np.asarray(high, dtype=float)
        return self.over_many(low[None], high[None], centred_derivatives)[0]

    def over_many(self, lows, highs, centred_derivatives: bool = True) -> list[BoxArrays]:
        """Enclosures over boxes of offsets lows <= p <= highs (B, 6), all with the same active axes.

        centred_derivatives: also enclose dM/dp_k by its centred form dM_k(c) + sum_j
        [d2M/dp_k dp_j](P) (P_j - c_j) and keep the meet with the natural one (tighter, dearer)."""
        lows, highs = np.atleast_2d(np.asarray(lows, dtype=float)), np.atleast_2d(np.asarray(highs, dtype=float))
        count = len(lows)
        balls = [[interval(lo, hi) for lo, hi in zip(low, high)] for low, high in zip(lows, highs)]
        active = [k for k in range(6) if highs[0, k] > lows[0, k]]
        if any([k for k in range(6) if high[k] > low[k]] != active for low, high in zip(lows, highs)):
            raise ValueError("over_many needs boxes with the same active axes")
        centres = lows.copy()
        for b in range(count):
            for k in active:
                centres[b, k] = float(balls[b][k].mid())
        deviations = [[balls[b][k] - centres[b, k] for k in active] for b in range(count)]
        centre, centre_dR, centre_units, centre_joints = self._points(centres)
        position = Intervals(lows[:, :3], highs[:, :3]) + np.array([0.0, 0.0, self._zp])
        cos, sin = _angle_terms([row[3:] for row in balls])
        R, dR, vectors, legs, units, joints = self._pose_terms(cos, sin, position)
        if not active:
            return [
                BoxArrays(centre.point(b), centres[b], centre.M[b].mid_rad(), legs[b], units[b, 2],
                          centre.cos_platform[b], np.zeros(6), np.zeros(6), [], (np.zeros((0, 9, 9)),) * 2,
                          None, None if centre.J is None else centre.J[b].mid_rad(),
                          None if centre.J is None else (np.zeros((0, 6, 6)),) * 2)
                for b in range(count)
            ]  # fmt: skip
        ends = np.array([[_from_ball(d) for d in row] for row in deviations])  # (B, A, 2)
        steps = Intervals(ends[..., 0], ends[..., 1])  # (B, A)
        moves, d_rotations = self._moves(dR, active)
        normal = R[:, :, 2][:, :, None]  # (B, 3, 1)
        d_normal = d_rotations[..., 2:3]  # (B, A, 3, 1)

        def unit_derivatives(n: Intervals, length: Intervals, moves: Intervals):
            """n . dv_k (B, A, 6) and dn/dp_k = (dv_k - n (n . dv_k)) / |v| (B, A, 3, 6)."""
            along = (n[:, None] * moves).sum(axis=2)
            return along, (moves - n[:, None] * along[:, :, None, :]) / length[:, None, None, :]

        along, d_units = unit_derivatives(units, legs, moves)
        step = steps[:, :, None, None]
        shift_units = (d_units * step).sum(axis=1)  # (B, 3, 6)
        shift_legs = (along * steps[:, :, None]).sum(axis=1)  # (B, 6)
        shift_vectors = (moves * step).sum(axis=1)
        d_cos_platform = (d_units * normal[:, None]).sum(axis=2) + (units[:, None] * d_normal).sum(axis=2)
        shift_platform = (d_cos_platform * steps[:, :, None]).sum(axis=1)

        units_box = units.intersect(centre_units + shift_units)
        M_box = self._assemble(units_box, self._rotated_edges(R))
        # Centred form of M: M(c) + rows k_ij (sum_k dn_i/dp_k step_k), rigid rows (sum_k dR_k step_k) e_ab.
        shift = self._assemble(shift_units, self._rotated_edges((d_rotations * step).sum(axis=1)))
        M = M_box.intersect(centre.M + shift)
        leg_box = legs.intersect(centre.legs + shift_legs)
        along, tight = unit_derivatives(units_box, leg_box, moves)
        d_units = d_units.intersect(tight)
        cos_base = units_box[:, 2]
        cos_platform = (units_box * normal).sum(axis=1).intersect(centre.cos_platform + shift_platform)
        parts = (vectors - centre.vectors).intersect(shift_vectors)
        vectors = vectors.intersect(centre.vectors + shift_vectors)
        squares = _up(parts.magnitude() ** 2).sum(axis=1) * (1 + 4 * np.finfo(float).eps)
        displacement = _up(np.sqrt(_up(squares)))  # (B, 6)
        dM = self._assemble(d_units, self._rotated_edges(d_rotations))  # (B, A, 9, 9)
        if centred_derivatives:
            second, second_rotations = self._second_moves(cos, sin, active)
            # d2n_i/dp_k dp_j = (v_kj - n (n . v_kj) - dn_j a_k - dn_k a_j - n (dn_j . v_k)) / |v|, a_k = n . v_k,
            # v_k = dv_i/dp_k, v_kj its derivative (the derivative of dn_k = (v_k - n a_k) / |v|).
            n = units_box[:, None, None]  # (B, 1, 1, 3, 6)
            term = second - n * (n * second).sum(axis=3)[:, :, :, None, :]
            term = (
                term - d_units[:, None] * along[:, :, None, None, :] - d_units[:, :, None] * along[:, None, :, None, :]
            )
            term = term - n * (d_units[:, None] * moves[:, :, None]).sum(axis=3)[:, :, :, None, :]
            second_units = term / leg_box[:, None, None, None, :]
            hessian = self._assemble(second_units, self._rotated_edges(second_rotations))
            centre_moves, centre_rotations = self._moves(centre_dR, active)
            _, centre_d_units = unit_derivatives(centre_units, centre.legs, centre_moves)
            centre_dM = self._assemble(centre_d_units, self._rotated_edges(centre_rotations))
            centred, h_mag = _centred_derivative(centre_dM, hessian, steps)
            dM = dM.intersect(centred)
            centre_mid, centre_rad = centre_dM.mid_rad()
            taylor = [(centre_mid[b], centre_rad[b], h_mag[b]) for b in range(count)]
        else:
            taylor = [None] * count
        J_parts = [(None, None, None)] * count
        if self._length is not None:
            J_parts = self._J_over_box(
                centre, centre_units, centre_joints, units_box, joints, d_units, moves, active, steps,
                (second, second_units, centre_d_units, centre_moves)
                if centred_derivatives else None,
            )  # fmt: skip
        M_mid, M_rad = M.mid_rad()
        dM_mid, dM_rad = dM.mid_rad()
        # split where the vertex bounds' remainder grows most: rad(dM/dp_k over P) times the half
        # width (measured: 14-30 % fewer boxes than by the legs' unit vectors' derivatives)
        split_weight = np.zeros((count, 6))
        split_weight[:, active] = np.sqrt(np.sum(dM_rad * dM_rad, axis=(2, 3))) * steps.magnitude()
        return [
            BoxArrays(
                centre.point(b),
                centres[b],
                (M_mid[b], M_rad[b]),
                leg_box[b],
                cos_base[b],
                cos_platform[b],
                displacement[b],
                split_weight[b],
                deviations[b],
                (dM_mid[b], dM_rad[b]),
                taylor[b],
                *J_parts[b],
                vectors[b],
                moves[b],
            )
            for b in range(count)
        ]


def _joint_moves(moves: Intervals, active) -> Intervals:
    """d(R b_i)/dp_k (.., A, 3, 6) from dv_i/dp_k: zero along translations (they move p only)."""
    rotation = (np.array(active) >= 3)[:, None, None]
    return Intervals(np.where(rotation, moves.lo, 0.0), np.where(rotation, moves.hi, 0.0))


def _J_derivatives(units, joints, d_units, d_joints, length) -> Intervals:
    """dJ/dp_k (B, A, 6, 6): rows [dn_i, (dj_i x n_i + j_i x dn_i) / L] (j_i = R b_i)."""
    n, j = units[:, None], joints[:, None]
    return _rows(d_units, _cross(d_joints, n) + _cross(j, d_units), length)


@dataclass
class PointValuesBatch:
    """Enclosures at B poses as Intervals: M (B, 9, 9), legs (B, 6), vectors (B, 3, 6), cos_base,
    cos_platform (B, 6), J (B, 6, 6) or None."""

    M: Intervals
    legs: Intervals
    vectors: Intervals
    cos_base: Intervals
    cos_platform: Intervals
    J: Intervals | None = None

    def point(self, b: int) -> PointArrays:
        """The b-th pose's PointArrays (M and J as (mid, rad) arrays)."""
        mid, rad = self.M[b].mid_rad()
        J = None if self.J is None else self.J[b].mid_rad()
        return PointArrays((mid, rad), self.legs[b], self.vectors[b], self.cos_base[b], self.cos_platform[b], J)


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


def _factor_tables():
    """(index (3 angles, 3 orders, 9) into [cos, sin, 1, 0], sign (same shape)) of _FACTOR_TERMS."""
    index = np.zeros((3, 3, 9), dtype=int)
    sign = np.ones((3, 3, 9))
    for angle, orders in enumerate(_FACTOR_TERMS):
        for order, entries in enumerate(orders):
            for e, text in enumerate(entries):
                index[angle, order, e] = {"c": 0, "s": 1, "1": 2, "0": 3}[text[-1]]
                sign[angle, order, e] = -1.0 if text[0] == "-" else 1.0
    return index, sign


_FACTOR_INDEX, _FACTOR_SIGN = _factor_tables()
#: For each pair (a, b) of angles (row-major), how often each angle is differentiated: (9, 3).
_PAIR_ORDERS = np.array([[(a == angle) + (b == angle) for angle in range(3)] for a in range(3) for b in range(3)])


def rotations_over(angle_balls) -> tuple[Intervals, Intervals]:
    """R (B, 3, 3) and dR/d(roll, pitch, yaw) (B, 3, 3, 3) as Intervals over rows (B) of roll, pitch,
    yaw arb balls: every rotation of each row's angles lies inside (sin and cos by arb)."""
    return _rotations(*_angle_terms(angle_balls))


def ball_ends(rows) -> np.ndarray:
    """Float ends (B, A, 2), one float outward, of rows (B) of A arb balls each."""
    return np.array([[_from_ball(ball) for ball in row] for row in rows], dtype=float).reshape(len(rows), -1, 2)


def _second_rotations(cos: Intervals, sin: Intervals) -> Intervals:
    """d2R / d angle_a d angle_b (B, 3, 3, 3, 3) of R = Rz Ry Rx, from cos, sin (B, 3): Rz^(nz) Ry^(ny) Rx^(nx),
    n the derivative counts of each angle."""
    count = cos.lo.shape[0]
    fill = np.ones((count, 3)), np.zeros((count, 3))
    values_lo = np.stack([cos.lo, sin.lo, *fill], axis=2)  # (B, 3 angles, 4)
    values_hi = np.stack([cos.hi, sin.hi, *fill], axis=2)
    angle = np.arange(3)[:, None, None]
    lo, hi = values_lo[:, angle, _FACTOR_INDEX], values_hi[:, angle, _FACTOR_INDEX]  # (B, 3, 3, 9)
    # a negative sign swaps and negates the ends (exact)
    lo, hi = np.where(_FACTOR_SIGN > 0, lo, -hi), np.where(_FACTOR_SIGN > 0, hi, -lo)
    factors = [
        Intervals(
            lo[:, a][:, _PAIR_ORDERS[:, a]].reshape(count, 9, 3, 3),
            hi[:, a][:, _PAIR_ORDERS[:, a]].reshape(count, 9, 3, 3),
        )
        for a in range(3)
    ]
    out = matmul(matmul(factors[2], factors[1]), factors[0])
    return Intervals(out.lo.reshape(count, 3, 3, 3, 3), out.hi.reshape(count, 3, 3, 3, 3))
