"""Proven bounds of the largest |leg force| and the least first natural frequency over many boxes at
once, in outward-rounded numpy intervals.

The bounds of physics_bound.py (its docstring has the derivations), in design units and from
float_model.py's enclosures of J over a batch of boxes (rows [n_i, (R b_i) x n_i], J_SI = J T with
T = diag(I, u I), u = unit_m) instead of arb one box at a time:

- leg forces: J^T f = -w_s with the scaled load w_s = [F; tau / u] (the weight at R c plus the
  case's wrench). With X ~ inv(J(c)^T) (float), f~ = -X w_s(c), E = I - X J^T over the box
  (natural form met with the centred one) and beta >= ||E||_inf < 1:
  |f_i| <= |f~_i| + |r_i| + (|E| 1)_i ||r||_inf / (1 - beta), r = X (-w_s - J^T f~) over the box;
- first natural frequency: for any nonsingular float Z and x = T^-1 Z z, x^T K x = k |J Z z|^2
  and x^T M_rb x = z^T Z^T M_d Z z, M_d = T^-1 M_rb T^-1 (the rigid-body mass matrix for twists in
  design units), so lambda_1(K, M_rb) >= k sigma_min(J Z)^2 / lambda_max(Z^T M_d Z). Z = L^-T
  with L L^T = M_d at the box's centre; sigma_min(J Z) over the box from the vertex bounds
  (vertex_bound.py: second order in the box width), lambda_max(Z^T M_d Z) from Gershgorin's
  discs of its enclosure over the box (about 1); where that may decide a box, also the linearised
  form k sigma_min(J Z T)^2 / (1 + ||T||^2 ||E||), T = I - Delta_l / 2 (_frequency_linearised),
  which takes the mass matrix's change over the box into G to second order. M_d over a box is
  rotated as its deviation from isotropic blocks only (_mass_matrix), so it adds little width.

Every float product feeding a bound has its rounding bounded (cluster_bound.product_with_error,
Intervals' outward steps); a box where a step cannot be shown (J(c) not invertible in floats,
beta >= 1, sigma_min not bounded away from 0) gets the trivial bound (inf, 0), and the branch and
bound splits it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..model.physics import Physics
from ..model.three_points import ThreePoints
from .arb import arb, interval
from .cluster_bound import gamma_bound, product_with_error
from .float_intervals import Intervals, matmul, step_down, step_up
from .float_model import FloatIntervalModel, ball_ends, rotations_over
from .interval_model import design_geometry
from .vertex_bound import spectral_norm_upper_many, vertex_bounds, vertices_of

#: Also the frequency bound with the mass matrix's change linearised into G (_frequency_linearised).
LINEARISED = True
#: ... for the boxes whose first bound is within this share below the target frequency.
NEAR = 0.05
#: A float >= 2 pi.
TWO_PI_UP = float(step_up(2 * math.pi))


def _balls(mid: np.ndarray, rad: np.ndarray) -> Intervals:
    """Intervals holding mid +- rad (float arrays)."""
    return Intervals(step_down(mid - rad), step_up(mid + rad))


def _transposed(a: Intervals) -> Intervals:
    return Intervals(np.swapaxes(a.lo, -1, -2), np.swapaxes(a.hi, -1, -2))


def _times(X: np.ndarray, A: Intervals) -> Intervals:
    """X A for float X (.., n, m) and Intervals A (.., m, p), outward rounded."""
    terms = Intervals(A.lo[..., None, :, :], A.hi[..., None, :, :]) * X[..., :, :, None]
    return terms.sum(axis=-2)


def _upper_product(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """A float array >= A B entrywise for non-negative float A, B (last axes)."""
    product, error = product_with_error(A, B)
    return step_up(product + error)


def _row_sums_upper(magnitude: np.ndarray) -> np.ndarray:
    """Floats >= the row sums of a non-negative array (.., n, m)."""
    return step_up(magnitude.sum(axis=-1) * (1 + gamma_bound(magnitude.shape[-1])))


def _skew(v: Intervals) -> Intervals:
    """[v]_x (.., 3, 3) of Intervals (.., 3); negation and zeros are exact."""
    zero = np.zeros(v.lo.shape[:-1])
    lo = np.stack(
        [zero, -v.hi[..., 2], v.lo[..., 1], v.lo[..., 2], zero, -v.hi[..., 0], -v.hi[..., 1], v.lo[..., 0], zero],
        axis=-1,
    )
    hi = np.stack(
        [zero, -v.lo[..., 2], v.hi[..., 1], v.hi[..., 2], zero, -v.lo[..., 0], -v.lo[..., 1], v.hi[..., 0], zero],
        axis=-1,
    )
    return Intervals(lo.reshape(v.lo.shape[:-1] + (3, 3)), hi.reshape(v.lo.shape[:-1] + (3, 3)))


def _block_rotation(R: Intervals) -> Intervals:
    """diag(R, R) (.., 6, 6) of Intervals R (.., 3, 3); zeros exact."""
    zero = np.zeros(R.lo.shape)
    lo = np.concatenate([np.concatenate([R.lo, zero], axis=-1), np.concatenate([zero, R.lo], axis=-1)], axis=-2)
    hi = np.concatenate([np.concatenate([R.hi, zero], axis=-1), np.concatenate([zero, R.hi], axis=-1)], axis=-2)
    return Intervals(lo, hi)


def _inverses(matrices: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(X (B, n, n) ~ the inverses of float matrices (B, n, n), 0 where not finite; which are usable)."""
    with np.errstate(all="ignore"):
        try:
            X = np.linalg.inv(matrices)
            usable = np.isfinite(X).all(axis=(1, 2))
        except np.linalg.LinAlgError:  # one by one: the singular ones stay unusable
            X, usable = np.zeros(matrices.shape), np.zeros(len(matrices), dtype=bool)
            for b, matrix in enumerate(matrices):
                try:
                    X[b] = np.linalg.inv(matrix)
                    usable[b] = np.isfinite(X[b]).all()
                except np.linalg.LinAlgError:
                    pass
    return np.where(usable[:, None, None], X, 0.0), usable


def _componentwise(magnitude: np.ndarray, residual: np.ndarray) -> np.ndarray:
    """v (B, n, m) >= |Y - Y~| columnwise from z <= r + |E| z (z = |Y_j - Y~_j|, r = residual (B, n, m),
    |E| <= magnitude (B, n, n)), inf in a column where not shown: v ~ (I - |E|)^-1 r in floats,
    accepted where r + |E| v <= v and |E| v < v hold rounded up (then w = z - v has w+ <= |E| w+
    and |E| v <= t v, t < 1, so w+ = 0; and rho(|E|) < 1, so every B(p) of the box is regular, as
    datasheet_bound._componentwise argues)."""
    count, n = magnitude.shape[:2]
    with np.errstate(all="ignore"):
        try:
            v = np.linalg.solve(np.eye(n) - magnitude, residual)
        except np.linalg.LinAlgError:
            v = np.full(residual.shape, np.inf)
            for b in range(count):
                try:
                    v[b] = np.linalg.solve(np.eye(n) - magnitude[b], residual[b])
                except np.linalg.LinAlgError:
                    pass
        v = np.maximum(v, 0.0) * (1 + 1e-9) + 1e-300
        pushed = _upper_product(magnitude, np.where(np.isfinite(v), v, 0.0))
        holds = (step_up(pushed + residual) <= v) & (pushed < v) & np.isfinite(v)
    return np.where(holds.all(axis=1, keepdims=True), v, np.inf)


def _linear_sums(X: np.ndarray, dB: Intervals, ends: np.ndarray, remainder: np.ndarray):
    """Upper bounds (B, 6) of sum_i |Y_ij| and (B, 3) of sum_i Y_ij^2 (j = x, y, z) over boxes,
    Y = B(c + d)^-1, from its linear form L(d) = X - sum_k X G_k X d_k (G_k = mid dB_k(P)):
    Y - L(d) = X (I - B(c) X) - X sum_k (dB_k(xi) - G_k) d_k X + E (Y - X), so |Y - L(d)| <= t =
    remainder + sum_k |X| rad(dB_k(P)) |X| |d_k| (remainder >= |X (I - B(c) X)| + |X| |E| |Y - X|,
    the caller's), of second order in the box; sum_i (|L_ij(d)| + t_ij) and its squares are convex
    in d, so at most their largest value at a vertex of the box (vertex_bound.vertices_of).
    dB: (B, A, 6, 6) over the boxes; ends (B, A, 2); X (B, 6, 6) floats."""
    G, radius = dB.mid_rad()
    magnitude = np.abs(X)
    W, error = product_with_error(X[:, None], G)
    W, error2 = product_with_error(W, X[:, None])  # X G_k X (B, A, 6, 6), fl
    error = step_up(error2 + _upper_product(error, magnitude[:, None]))
    spread = _upper_product(_upper_product(magnitude[:, None], radius), magnitude[:, None])  # |X| rad |X|
    reach = np.max(np.abs(ends), axis=2)  # (B, A)
    axes = reach.shape[1]
    t = step_up(
        remainder + step_up(np.einsum("bkij,bk->bij", step_up(spread + error), reach) * (1 + gamma_bound(axes)))
    )
    vertices = vertices_of(ends)  # (B, V, A)
    L = X[:, None] - np.einsum("bkij,bvk->bvij", W, vertices)  # (B, V, 6, 6)
    # fl(L) against L: the sum of A + 1 terms errs within gamma_(A+1) (|X| + sum_k |W_k| |d_k|)
    rounding = gamma_bound(axes + 1) * (magnitude[:, None] + np.einsum("bkij,bvk->bvij", np.abs(W), np.abs(vertices)))
    entries = step_up(step_up(np.abs(L) + step_up(rounding * (1 + 4 * np.finfo(float).eps))) + t[:, None])
    grow = 1 + gamma_bound(6)
    sums = step_up(np.max(entries.sum(axis=2), axis=1) * grow)
    squares = step_up(np.max(step_up(entries[..., :3] ** 2).sum(axis=2), axis=1) * grow)
    return sums, squares


def _force_bounds(approximate, residual, rows, delta) -> np.ndarray:
    """|f~_i| + |r_i| + (|E| 1)_i delta (B, 6, C), rounded up: f - f~ = r + E (f - f~) and
    ||f - f~||_inf <= delta."""
    return step_up(step_up(np.abs(approximate) + residual) + step_up(rows[:, :, None] * delta[:, None, :]))


@dataclass(frozen=True)
class _Enclosures:
    """J (design units) over B boxes: over each box, at its centre (Intervals and the centre's
    (mid, rad) arrays), dJ/dp_k over it (Intervals and (mid, rad), (B, A, 6, 6)) and the
    deviations p_k - c_k (float ends (B, A, 2) and Intervals (B, A)) of the active axes."""

    lows: np.ndarray
    highs: np.ndarray
    boxes: list
    centres: np.ndarray
    active: list
    J: Intervals
    Jc: Intervals
    centre_mid: np.ndarray
    centre_rad: np.ndarray
    dJ: Intervals
    d_mid: np.ndarray
    d_rad: np.ndarray
    ends: np.ndarray
    steps: Intervals


def _subset(e: _Enclosures, picked: np.ndarray) -> _Enclosures:
    """The enclosures of the boxes `picked` (indices) only."""
    return _Enclosures(
        e.lows[picked], e.highs[picked], [e.boxes[i] for i in picked], e.centres[picked], e.active, e.J[picked],
        e.Jc[picked], e.centre_mid[picked], e.centre_rad[picked], e.dJ[picked], e.d_mid[picked], e.d_rad[picked],
        e.ends[picked], e.steps[picked],
    )  # fmt: skip


class FloatPhysicsModel:
    """Force and frequency bounds of one semi-regular design (5,) with `physics` over boxes of offsets."""

    def __init__(self, design, physics: Physics, three_points: ThreePoints = ThreePoints()):
        self.design = np.asarray(design, dtype=float)
        self.physics = physics
        # length 1: J has rows [n_i, (R b_i) x n_i] in design units
        self.model = FloatIntervalModel(design_geometry(self.design, three_points, 1.0))
        unit = self._unit = float(physics.unit_m)
        self._mass = float(physics.mass_kg)
        self._weight = Intervals(self._mass) * float(physics.gravity_m_s2)  # m g (N), an interval
        self._com = np.asarray(physics.com, dtype=float)  # design units, platform frame
        # the inertia for twists in design units: I / u^2
        self._inertia = Intervals(np.asarray(physics.inertia_kgm2, dtype=float)) / (Intervals(unit) * unit)
        cases = np.asarray(physics.load_cases, dtype=float)  # (C, 6): [F; tau] (N, N m)
        torques = Intervals(cases[:, 3:]) / unit
        self._cases = Intervals(
            np.hstack([cases[:, :3], torques.lo]), np.hstack([cases[:, :3], torques.hi])
        )  # [F; tau / u]
        self._k = float(physics.leg_stiffness_N_per_m)
        self._platform_mass = self._platform_deviation()  # (M_dev, D0): see _mass_matrix

    # --- the payload's numbers ----------------------------------------------------------
    def _arms(self, R: Intervals) -> Intervals:
        """R c (.., 3) in design units for rotations (.., 3, 3) (or their derivatives)."""
        return matmul(R, self._com[:, None])[..., 0]

    def _torques(self, arms: Intervals) -> Intervals:
        """(R c) x (0, 0, -m g) = (-m g a_y, m g a_x, 0) (.., 3) for arms (.., 3)."""
        zero = np.zeros(arms.lo.shape[:-1])
        minus_y, plus_x = -(arms[..., 1] * self._weight), arms[..., 0] * self._weight
        return Intervals(
            np.stack([minus_y.lo, plus_x.lo, zero], axis=-1), np.stack([minus_y.hi, plus_x.hi, zero], axis=-1)
        )

    def _loads(self, R: Intervals) -> Intervals:
        """w_s (B, C, 6) = [F + F_c; (R c) x F + tau_c / u] for rotations R (B, 3, 3)."""
        torque = self._torques(self._arms(R))  # (B, 3)
        count = torque.lo.shape[0]
        zero = np.zeros((count, 2))
        weight = Intervals(
            np.hstack([zero, -self._weight.hi * np.ones((count, 1))]),
            np.hstack([zero, -self._weight.lo * np.ones((count, 1))]),
        )
        base = Intervals(np.hstack([weight.lo, torque.lo]), np.hstack([weight.hi, torque.hi]))  # (B, 6)
        return Intervals(base.lo[:, None, :], base.hi[:, None, :]) + self._cases[None]

    def _mass_matrix(self, R: Intervals, dR: Intervals | None = None) -> Intervals:
        """M_d (.., 6, 6) = [[m I, -m [r]x], [m [r]x, R I_d R^T + m [r]x^T [r]x]], r = R c, for
        rotations R (.., 3, 3); with dR (.., A, 3, 3) its derivatives along the axes (.., A, 6, 6).

        Evaluated as D0 + Q M_dev Q^T, Q = diag(R, R): M_d = Q M_p Q^T with the platform frame's
        constant M_p ([Rc]x = R [c]x R^T), and D0 = diag(m I, a0 I) (a0 the rotational block's mean
        diagonal) commutes with Q, so only the deviation M_dev = M_p - D0 is rotated: the isotropic
        part, which cancels exactly in d(R A R^T), adds no width to the enclosures."""
        deviation, isotropic = self._platform_mass
        rotation = _block_rotation(R)
        if dR is None:
            return matmul(matmul(rotation, deviation), _transposed(rotation)) + isotropic
        turned = matmul(matmul(_block_rotation(dR), deviation), _transposed(rotation[..., None, :, :]))
        return turned + _transposed(turned)

    def _platform_deviation(self) -> tuple[Intervals, np.ndarray]:
        """(M_dev (6, 6) Intervals, D0 (6, 6) floats): the platform frame's mass matrix less its
        isotropic blocks (see _mass_matrix)."""
        c = Intervals(self._com)
        skew = _skew(c) * self._mass
        rotational = self._inertia + matmul(_transposed(_skew(c)), _skew(c)) * self._mass
        a0 = float(np.mean(np.diagonal(rotational.mid_rad()[0])))
        rotational = rotational - np.eye(3) * a0
        zero = np.zeros((3, 3))
        top = Intervals(np.hstack([zero, -skew.hi]), np.hstack([zero, -skew.lo]))
        bottom = Intervals(np.hstack([skew.lo, rotational.lo]), np.hstack([skew.hi, rotational.hi]))
        deviation = Intervals(np.vstack([top.lo, bottom.lo]), np.vstack([top.hi, bottom.hi]))
        return deviation, np.diag([self._mass] * 3 + [a0] * 3)

    # --- the bounds ---------------------------------------------------------------------
    def _jacobians(self, lows, highs) -> _Enclosures:
        """J's enclosures over the boxes lows <= p <= highs (B, 6), all with the same active axes."""
        lows, highs = np.atleast_2d(np.asarray(lows, dtype=float)), np.atleast_2d(np.asarray(highs, dtype=float))
        boxes = self.model.over_many(lows, highs)
        count = len(boxes)
        active = [k for k in range(6) if highs[0, k] > lows[0, k]]
        centre_mid = np.array([b.centre.J[0] for b in boxes])
        centre_rad = np.array([b.centre.J[1] for b in boxes])
        if active:
            d_mid = np.array([b.dJ[0] for b in boxes])
            d_rad = np.array([b.dJ[1] for b in boxes])
            ends = ball_ends([b.deviations for b in boxes])  # (B, A, 2)
        else:
            d_mid = d_rad = np.zeros((count, 0, 6, 6))
            ends = np.zeros((count, 0, 2))
        return _Enclosures(
            lows, highs, boxes, np.array([b.centre_offset for b in boxes]), active,
            _balls(np.array([b.J[0] for b in boxes]), np.array([b.J[1] for b in boxes])),
            _balls(centre_mid, centre_rad), centre_mid, centre_rad, _balls(d_mid, d_rad), d_mid, d_rad, ends,
            Intervals(ends[..., 0], ends[..., 1]),
        )  # fmt: skip

    def over_many(self, lows, highs, frequency_target: float | None = None):
        """(force upper (B,) N, inf where not proven; frequency lower (B,) Hz, 0 where not proven;
        centres (B, 6); split weights (B, 6)) over the boxes lows <= p <= highs (B, 6) (length,
        radians), all with the same active axes. frequency_target (Hz) or None: the frequency at
        or above which a box is set aside (the vertex bounds' eigenvalue steps go where they can
        reach it; None: every bound as sharp as it goes)."""
        e = self._jacobians(lows, highs)
        count, active = len(e.boxes), e.active
        # R over the boxes and at their centres (sin and cos by arb, outward rounded)
        R, dR = rotations_over(
            [
                [interval(float(lo), float(hi)) for lo, hi in zip(box_low[3:], box_high[3:])]
                for box_low, box_high in zip(e.lows, e.highs)
            ]
        )
        Rc, _ = rotations_over([[arb(float(v)) for v in c[3:]] for c in e.centres])
        # dR/dp_k for the active axes (0 along translations)
        angle = np.array([k >= 3 for k in active], dtype=bool)[None, :, None, None]
        which = [max(k - 3, 0) for k in active]
        dR_active = Intervals(np.where(angle, dR.lo[:, which], 0.0), np.where(angle, dR.hi[:, which], 0.0))
        force, force_weight = self._force_upper(e, R, Rc, dR_active)
        frequency, frequency_weight = self._frequency_lower(e, R, Rc, dR_active, frequency_target)
        weights = np.zeros((count, 6))
        if active:
            weights[:, active] = np.nan_to_num(np.maximum(force_weight, frequency_weight), nan=0.0, posinf=1e300)
        return force, frequency, e.centres, weights

    def _force_upper(self, e: _Enclosures, R, Rc, dR):
        """(force upper bounds (B,), split weights (B, A)) for over_many."""
        count, axes, steps = len(e.boxes), len(e.active), e.steps
        Bt, centre_Bt, dBt = _transposed(e.J), _transposed(e.Jc), _transposed(e.dJ)
        X, usable = _inverses(np.swapaxes(e.centre_mid, 1, 2))
        eye = np.eye(6)
        # E = I - X J^T: natural, and centred I - X J(c)^T - sum_k X dJ_k^T (p_k - c_k)
        E = -_times(X, Bt) + eye
        shifts = _times(X[:, None], dBt)  # (B, A, 6, 6)
        centred = -_times(X, centre_Bt) + eye
        if axes:
            centred = centred - (shifts * steps[:, :, None, None]).sum(axis=1)
        E = E.intersect(centred)
        rows = _row_sums_upper(E.magnitude())  # (B, 6) >= (|E| 1)_i
        beta = np.max(rows, axis=1)
        loads, centre_loads = self._loads(R), self._loads(Rc)  # (B, C, 6)
        d_loads = None
        if axes:  # d w_s / d p_k = [0; (dR_k c) x F] (0 along translations)
            torque = self._torques(self._arms(dR))  # (B, A, 3)
            zero = np.zeros(torque.lo.shape)
            d_loads = Intervals(np.concatenate([zero, torque.lo], axis=-1), np.concatenate([zero, torque.hi], axis=-1))
        centre_w, _ = centre_loads.mid_rad()
        approximate = -np.einsum("bij,bcj->bci", X, centre_w)  # f~ (B, C, 6), floats
        f_columns = np.swapaxes(approximate, 1, 2)  # (B, 6, C)
        # r = X (-w_s - J^T f~): natural, and centred X (-w_s(c) - J(c)^T f~) - sum_k X (dw_k + dJ_k^T f~) (p_k - c_k)
        w_columns = _transposed(loads)  # (B, 6, C)
        residual = _times(X, -w_columns - matmul(Bt, f_columns))
        centred = _times(X, -_transposed(centre_loads) - matmul(centre_Bt, f_columns))
        share = np.zeros((count, axes))
        if axes:
            inner = matmul(dBt, f_columns[:, None])  # (B, A, 6, C)
            inner = inner + Intervals(d_loads.lo[..., None], d_loads.hi[..., None])
            moved = _times(X[:, None], inner)
            centred = centred - (moved * steps[:, :, None, None]).sum(axis=1)
            share = np.max(moved.magnitude(), axis=(2, 3)) * steps.magnitude()
        residual = residual.intersect(centred)
        magnitude = residual.magnitude()  # (B, 6, C)
        with np.errstate(all="ignore"):
            delta = step_up(np.max(magnitude, axis=1) / step_down(1.0 - beta)[:, None])  # (B, C)
            force = np.max(_force_bounds(f_columns, magnitude, rows, delta), axis=(1, 2))
        proven = usable & (beta < 1.0) & np.isfinite(force)
        # where the forces are not proven, split where beta grows most: each axis's share of the
        # centred E, ||X dJ_k^T||_inf |p_k - c_k| (dimensionless, as the proven share over the force)
        spread = np.max(_row_sums_upper(shifts.magnitude()), axis=2) * steps.magnitude() if axes else share
        force = np.where(proven, force, np.inf)
        return force, np.where(
            proven[:, None], share / np.maximum(np.where(proven, force, 1.0), 1e-300)[:, None], spread
        )

    def _frequency_lower(self, e: _Enclosures, R, Rc, dR, target: float | None = None):
        """(first-frequency lower bounds (B,) Hz, split weights (B, A)) for over_many (target as
        there): the congruent bound, raised by the linearised one where it may decide a box."""
        count, axes = len(e.boxes), len(e.active)
        frequency, weight, Z, usable, centre_N, moved = self._frequency_congruent(e, R, Rc, dR, target)
        if axes and LINEARISED:
            # where the first bound falls short of the target by less than NEAR (all boxes without a
            # target): the second form, sharper on small boxes, dearer (a second vertex bound)
            near = (
                np.ones(count, dtype=bool)
                if target is None
                else (frequency < target) & (frequency >= (1 - NEAR) * target)
            )
            if near.any():
                picked = np.flatnonzero(near)
                second = self._frequency_linearised(
                    _subset(e, picked), Z[picked], usable[picked], centre_N[picked], moved[picked], target
                )
                frequency = frequency.copy()
                frequency[picked] = np.fmax(frequency[picked], second)
        return frequency, weight

    def _frequency_from(self, G0, centre_radius, G_mid, G_rad, ends, taylor, largest, target):
        """(sigma_min(G) lower (B,), first frequency lower (B,) Hz, nan or below 0 where not proven)
        from G's vertex-bound inputs and lambda_max's upper bound `largest` (B,): f >= sqrt(k
        sigma^2 / largest) / 2 pi; target (Hz) or None: the vertex bounds are told the sigma_min
        that gives it with this lambda_max."""
        goal = None
        if target is not None:
            with np.errstate(all="ignore"):
                sigma_goal = 2 * math.pi * target * np.sqrt(np.maximum(largest, 0.0) / self._k)
            goal = (np.full(len(largest), np.inf), np.nan_to_num(sigma_goal, nan=np.inf))
        _, sigma, _ = vertex_bounds(G0, centre_radius, G_mid, G_rad, ends, taylor, goal)
        with np.errstate(all="ignore"):
            mu = step_down(step_down(self._k * step_down(sigma * sigma)) / largest)
            frequency = step_down(step_down(np.sqrt(np.maximum(mu, 0.0))) / TWO_PI_UP)
        return sigma, frequency

    def _frequency_congruent(self, e: _Enclosures, R, Rc, dR, target):
        """(first-frequency lower bounds (B,) Hz, 0 where not proven; split weights (B, A); Z (B, 6, 6);
        which boxes' Z is usable; Z^T M_d(c) Z (B, 6, 6) and Z^T dM_d/dp_k(P) Z (B, A, 6, 6), None
        without axes, Intervals) from k sigma_min(J Z)^2 / lambda_max(Z^T M_d Z)."""
        count, axes, steps, boxes, ends = len(e.boxes), len(e.active), e.steps, e.boxes, e.ends
        centre_mid, centre_rad, d_mid, d_rad = e.centre_mid, e.centre_rad, e.d_mid, e.d_rad
        centre_mass_box = self._mass_matrix(Rc)
        centre_mass, _ = centre_mass_box.mid_rad()
        Z = np.zeros((count, 6, 6))
        usable = np.ones(count, dtype=bool)
        for b in range(count):  # Z = L^-T, L L^T = M_d(c) (floats: any nonsingular Z serves)
            try:
                Z[b] = np.linalg.inv(np.linalg.cholesky(0.5 * (centre_mass[b] + centre_mass[b].T))).T
            except np.linalg.LinAlgError:
                usable[b] = False
        usable &= np.isfinite(Z).all(axis=(1, 2))
        Z = np.where(usable[:, None, None], Z, np.eye(6))
        magnitude = np.abs(Z)
        G0, error = product_with_error(centre_mid, Z)
        centre_radius = step_up(_upper_product(centre_rad, magnitude) + error)
        G_mid, error = product_with_error(d_mid, Z[:, None])
        G_rad = step_up(_upper_product(d_rad, magnitude[:, None]) + error)
        taylor = None
        if axes and boxes[0].taylor_J is not None:
            g_mid = np.array([b.taylor_J[0] for b in boxes])
            g_rad = np.array([b.taylor_J[1] for b in boxes])
            h_mag = np.array([b.taylor_J[2] for b in boxes])
            t_mid, error = product_with_error(g_mid, Z[:, None])
            taylor = (
                t_mid,
                step_up(_upper_product(g_rad, magnitude[:, None]) + error),
                _upper_product(h_mag, magnitude[:, None, None]),
            )
        if not axes:  # a point: one axis of zero reach (the vertex bounds need one)
            G_mid, G_rad, ends = np.zeros((count, 1, 6, 6)), np.zeros((count, 1, 6, 6)), np.zeros((count, 1, 2))
        # lambda_max(Z^T M_d Z) over the box by Gershgorin's discs of its enclosure: the natural
        # form met with the centred Z^T M_d(c) Z + sum_k Z^T dM_d/dp_k(P) Z (p_k - c_k)
        Zt = np.swapaxes(Z, 1, 2)
        N = matmul(_times(Zt, self._mass_matrix(R)), Z)
        centre_N = centred = matmul(_times(Zt, centre_mass_box), Z)
        moved = None
        if axes:
            moved = matmul(_times(Zt[:, None], self._mass_matrix(R, dR)), Z[:, None])  # (B, A, 6, 6)
            centred = centred + (moved * steps[:, :, None, None]).sum(axis=1)
        N = N.intersect(centred)
        off = N.magnitude()
        off[:, range(6), range(6)] = 0.0
        largest = np.max(step_up(N.hi[:, range(6), range(6)] + _row_sums_upper(off)), axis=1)
        sigma, frequency = self._frequency_from(G0, centre_radius, G_mid, G_rad, ends, taylor, largest, target)
        proven = usable & (sigma > 0) & (largest > 0) & np.isfinite(frequency)
        # each axis's first-order share of sigma_min(J Z) relative to it: |dJ_k Z| |d_k| / sigma(J(c) Z)
        weight = np.zeros((count, axes))
        if axes:
            with np.errstate(all="ignore"):
                centre_sigma = np.linalg.svd(G0, compute_uv=False)[:, -1]
                norms = np.sqrt(np.sum((np.abs(G_mid) + G_rad) ** 2, axis=(2, 3)))
                weight = norms * np.max(np.abs(ends), axis=2) / np.maximum(centre_sigma, 1e-300)[:, None]
        frequency = np.where(proven, np.maximum(frequency, 0.0), 0.0)
        return frequency, np.nan_to_num(weight, posinf=1e300), Z, usable, centre_N, moved

    @staticmethod
    def _linear_congruence(centre_N: Intervals, moved: Intervals, steps: Intervals, ends: np.ndarray):
        """(Delta_c (B, 6, 6), D (B, A, 6, 6) floats, Delta_l over the box (Intervals), lambda_max(T N T)
        upper (B,), whether Delta_l's eigenvalues lie in (-1, 2)) for _frequency_linearised, from
        centre_N = Z^T M_d(c) Z and moved = Z^T dM_d/dp_k(P) Z over the boxes (Intervals): with
        T(d) = I - (Delta_c + sum_k D_k d_k) / 2, lambda_max(T(d) N(c + d) T(d)) <= the third at every d."""
        centre_delta = centre_N - np.eye(6)
        delta_c = centre_delta.mid_rad()[0]
        delta_c = 0.5 * (delta_c + np.swapaxes(delta_c, -1, -2))
        D = moved.mid_rad()[0]
        D = 0.5 * (D + np.swapaxes(D, -1, -2))  # exactly symmetric floats
        reach = np.max(np.abs(ends), axis=2)  # (B, A)
        linear = (Intervals(D) * steps[:, :, None, None]).sum(axis=1) + delta_c  # Delta_l over the box
        magnitude = linear.magnitude()
        off = magnitude.copy()
        off[:, range(6), range(6)] = 0.0
        radii = _row_sums_upper(off)
        inside = np.all(step_up(linear.hi[:, range(6), range(6)] + radii) < 2.0, axis=1)
        inside &= np.all(step_down(linear.lo[:, range(6), range(6)] - radii) > -1.0, axis=1)
        norm_T = step_up(1.0 + 0.5 * np.max(_row_sums_upper(magnitude), axis=1))
        # |E| entrywise: the centre's rounding and the derivatives' departure from D over the box
        entries = (centre_delta - delta_c).magnitude() + np.einsum("bkij,bk->bij", (moved - D).magnitude(), reach) * (
            1 + gamma_bound(reach.shape[1] + 1)
        )
        error = spectral_norm_upper_many(step_up(entries))
        largest = step_up(1.0 + step_up(step_up(norm_T * norm_T) * error))
        return delta_c, D, linear, largest, inside

    def _frequency_linearised(self, e: _Enclosures, Z, usable, centre_N, moved, target):
        """First-frequency lower bounds (B,) Hz (0 where not proven) with the mass matrix's change
        taken into G: Delta(p) = Z^T M_d(p) Z - I, its float linear part Delta_l(d) = Delta_c + sum_k
        D_k d_k (D_k symmetric), T(d) = I - Delta_l / 2 and E = Delta - Delta_l. Where Delta_l's
        eigenvalues lie in (-1, 2) over the box, T is nonsingular and T (I + Delta_l) T <= I, so
        T N T <= (1 + ||T||^2 ||E||) I and lambda_1 >= k sigma_min(J Z T)^2 / (1 + ||T||^2 ||E||);
        |E_ij| <= |Delta(c) - Delta_c|_ij + sum_k |dDelta_k(P) - D_k|_ij |d_k| (mean value theorem),
        of second order in the box."""
        ends = e.ends
        eye = np.eye(6)
        delta_c, D, linear, largest, inside = self._linear_congruence(centre_N, moved, e.steps, ends)
        turned = Intervals(eye) - linear * 0.5  # T over the box
        G_centre = matmul(matmul(e.Jc, Z), Intervals(eye) - Intervals(delta_c) * 0.5)
        G0, centre_radius = G_centre.mid_rad()
        dG = matmul(matmul(e.dJ, Z[:, None]), turned[:, None]) - matmul(matmul(e.J, Z)[:, None], D) * 0.5
        G_mid, G_rad = dG.mid_rad()
        sigma, frequency = self._frequency_from(G0, centre_radius, G_mid, G_rad, ends, None, largest, target)
        proven = usable & inside & (sigma > 0) & np.isfinite(frequency)
        return np.where(proven, np.maximum(frequency, 0.0), 0.0)

    # --- the data sheet's figures ---------------------------------------------------------
    def figures_over_many(self, lows, highs) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(upper bounds (B, 15) of datasheet_bound's quantities over the boxes lows <= p <= highs
        (B, 6), all with the same active axes: max_i |J_SI,ij| (6), sum_i |(J_SI^-1)_ji| (6),
        sum_i (J_SI^-1)_ji^2 for x, y, z (3), inf where J_SI^-1 is not shown finite; centres (B, 6);
        split weights (B, 6): each axis's ||X dB_k||_max |p_k - c_k|).

        Row j of J_SI^-1 is column j of Y = B^-1, B = J_SI^T. With X ~ inv(B(c)), E = I - X B and
        R = X (I - B X) (each natural form met with the centred one), Y - X = R + E (Y - X), so
        |Y_ij| <= |X_ij| + s_ij with s the smaller of the norm-wise |R_ij| + (|E| 1)_i ||R_j||_inf
        / (1 - beta) (beta >= ||E||_inf < 1) and the componentwise bound (_componentwise)."""
        e = self._jacobians(lows, highs)
        count, axes = len(e.boxes), len(e.active)
        scale = np.array([1.0, 1.0, 1.0, self._unit, self._unit, self._unit])  # J_SI = J diag(I, u I)
        J, Jc, dJ = e.J * scale, e.Jc * scale, e.dJ * scale
        upper = np.full((count, 15), np.inf)
        column = np.max(J.magnitude(), axis=1)
        upper[:, :6] = np.where(np.isnan(column), np.inf, column)  # nan: a leg's length reaches 0
        B, centre_B, dB = _transposed(J), _transposed(Jc), _transposed(dJ)
        X, usable = _inverses(centre_B.mid_rad()[0])
        eye = np.eye(6)
        # E = I - X B and R = X (I - B X): natural, and centred (at B(c), minus sum_k X dB_k (p_k - c_k)
        # and sum_k X dB_k X (p_k - c_k))
        E, centred_E = -_times(X, B) + eye, -_times(X, centre_B) + eye
        centre_R = _times(X, -matmul(centre_B, X) + eye)  # X (I - B(c) X)
        R, centred_R = _times(X, -matmul(B, X) + eye), centre_R
        shares = np.zeros((count, axes))
        if axes:
            moved = _times(X[:, None], dB)  # (B, A, 6, 6)
            centred_E = centred_E - (moved * e.steps[:, :, None, None]).sum(axis=1)
            centred_R = centred_R - (matmul(moved, X[:, None]) * e.steps[:, :, None, None]).sum(axis=1)
            shares = np.max(moved.magnitude(), axis=(2, 3)) * e.steps.magnitude()
        magnitude = E.intersect(centred_E).magnitude()
        residual = R.intersect(centred_R).magnitude()  # (B, 6, 6) >= |R|, column j for Y's column j
        rows = _row_sums_upper(magnitude)
        beta = np.max(rows, axis=1)
        with np.errstate(all="ignore"):
            delta = step_up(np.max(residual, axis=1) / step_down(1.0 - beta)[:, None])  # (B, 6) per column
            norm_wise = step_up(residual + step_up(rows[:, :, None] * delta[:, None, :]))
            norm_wise = np.where((beta < 1.0)[:, None, None], norm_wise, np.inf)
            spread = np.minimum(norm_wise, _componentwise(magnitude, residual))
            entries = step_up(np.abs(X) + spread)  # (B, 6, 6) >= |Y_ij|
            sums = step_up(entries.sum(axis=1) * (1 + gamma_bound(6)))  # column sums
            squares = step_up(step_up(entries[:, :, :3] ** 2).sum(axis=1) * (1 + gamma_bound(6)))
            if axes:  # the linear form at the vertices, of second order in the box (_linear_sums)
                remainder = _upper_product(
                    np.abs(X), _upper_product(magnitude, np.where(np.isfinite(spread), spread, 0.0))
                )
                remainder = np.where(np.isfinite(spread), remainder, np.inf)
                remainder = step_up(remainder + centre_R.magnitude())
                linear_sums, linear_squares = _linear_sums(X, dB, e.ends, remainder)
                sums, squares = np.minimum(sums, linear_sums), np.minimum(squares, linear_squares)
        proven = usable[:, None] & np.isfinite(sums)
        upper[:, 6:12] = np.where(proven, sums, np.inf)
        upper[:, 12:] = np.where(proven[:, :3] & np.isfinite(squares), squares, np.inf)
        weights = np.zeros((count, 6))
        if axes:
            weights[:, e.active] = np.nan_to_num(np.where(usable[:, None], shares, 0.0), nan=0.0, posinf=1e300)
        return upper, e.centres, weights
