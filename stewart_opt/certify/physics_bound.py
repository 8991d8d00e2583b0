"""Proven bounds of the physical indices over a continuous box of poses: the largest |leg force|
and the lowest first natural frequency (units and conventions of model/physics.py).

Per sub-box, from the interval model's J (centred and natural forms, arb) with its angular
columns times unit_m (J_SI), and the load and M_rb enclosed over the box's rotations:

- leg forces f solve B f = -w, B = J_SI^T. With X ~ inv(B(c)) (float) and f~ = -X w(c),
  E = I - X B and beta >= ||E||_inf < 1, every f of the box satisfies
  f - f~ = X (-w - B f~) + E (f - f~), so ||f - f~||_inf <= delta = ||X (-w - B f~)||_inf / (1 - beta)
  and |f_i| <= |f~_i| + |X (-w - B f~)|_i + (|E| 1)_i delta (every load case);
- first natural frequency: with Y = inv(chol(M_rb(c))) (any nonsingular float matrix), for every
  x = Y^T z, x^T K x / x^T M_rb x >= k sigma_min(J_SI Y^T)^2 / lambda_max(Y M_rb Y^T); both
  from Weyl bounds (singular_bounds.weyl_bounds) of the ball matrices about their float
  centres, so lambda_1(K, M_rb) >= k sigma^2 / n over the box and f_1 >= sqrt(that) / (2 pi).

PhysicsBoxModel bounds one box at a time in arb: a second implementation in ball arithmetic, which
the tests hold the numpy one against (datasheet_bound.DatasheetBoxModel builds on it likewise).
certify_physics_box bounds its boxes with physics_float.FloatPhysicsModel,
the same bounds in numpy intervals over a batch of boxes at once (tighter: sigma_min by the
second-order vertex bounds; about 0.6 ms a box against 4 ms), in a branch and bound over the same bisection
as the geometric one (up to BATCH boxes farthest from the values found at poses are split per
round, along the axis that widens the enclosures most) until the relative gap is met or the
budget ends; the result's bounds are over every box, none dropped.
"""

from __future__ import annotations

import heapq
import itertools
import math
import time
from dataclasses import dataclass

import numpy as np

from ..model.json_numbers import strict
from ..model.physics import Physics
from ..model.three_points import ThreePoints
from ..model.workspace import Workspace, offset_record
from ..model.workspace_physics import physics_over_poses
from . import arb as arb_support
from .arb import arb, arb_mat, ball_matrix, intersection, interval, midpoints
from .branch_and_bound import bisect_box
from .interval_model import IntervalModel, design_geometry, rotation_balls
from .physics_float import FloatPhysicsModel
from .rounds import active_groups, pop_round
from .singular_bounds import (
    extreme_bounds,
    midpoint_and_radius,
    point_singular_values,
    spectral_norm_upper,
    weyl_bounds,
)

#: Why a certification ended (as result.STATUSES; "singular": J_SI or the force system could not
#: be shown regular on a box, or a pose of the box is singular: singular_pose then names it).
STATUSES = ("certified", "budget", "singular")


@dataclass(frozen=True)
class PhysicsBounds:
    """Bounds valid at every pose of the box and every load case (proven), with the extremes found.

    leg_force_upper_N >= |f_i| everywhere (None: not proven finite); leg_force_found_N the
    largest |f_i| found at a pose (leg_force_pose, offset (6,), radians);
    frequency_lower_hz <= the first natural frequency everywhere (0 when nothing positive is
    proven); frequency_found_hz the least found (frequency_pose). achieved_gap: the larger of
    the two relative gaps left; boxes: sub-boxes evaluated; status in STATUSES; singular_pose:
    an offset (6,) where J_SI is singular (forces unbounded, first frequency 0 Hz; the search
    stops there, status "singular"), None when none was met.
    """

    leg_force_upper_N: float | None
    leg_force_found_N: float
    leg_force_pose: np.ndarray
    frequency_lower_hz: float
    frequency_found_hz: float
    frequency_pose: np.ndarray
    gap: float
    achieved_gap: float
    boxes: int
    seconds: float
    status: str
    singular_pose: np.ndarray | None = None

    @property
    def message(self) -> str:
        if self.singular_pose is not None:
            record = offset_record(self.singular_pose)
            where = ", ".join(f"{name}={value:g}" for name, value in record.items())
            return (
                f"not certified: J_SI is singular at offset {where} (length, degrees): the leg forces are "
                f"unbounded there and the first natural frequency is 0 Hz"
            )
        force = "not proven finite" if self.leg_force_upper_N is None else f"<= {self.leg_force_upper_N:.6g} N"
        head = {"certified": "certified", "budget": "budget reached", "singular": "not certified"}.get(
            self.status, self.status
        )
        return (
            f"{head}: |f_i| {force} (found {self.leg_force_found_N:.6g} N), first natural frequency "
            f">= {self.frequency_lower_hz:.6g} Hz (found {self.frequency_found_hz:.6g} Hz), gap {self.achieved_gap:.3g}"
        )

    def record(self) -> dict:
        """The record's values, a non-finite number as it is: leg_force_N {upper, found, found_offset},
        natural_frequency_hz {lower, found, found_offset}, then gap, achieved_gap, boxes, seconds,
        status, singular_offset, message; an upper bound not proven finite (None) is a plain null."""
        return {
            "leg_force_N": {
                "upper": self.leg_force_upper_N,
                "found": self.leg_force_found_N,
                "found_offset": offset_record(self.leg_force_pose),
            },
            "natural_frequency_hz": {
                "lower": self.frequency_lower_hz,
                "found": self.frequency_found_hz,
                "found_offset": offset_record(self.frequency_pose),
            },
            "gap": self.gap,
            "achieved_gap": self.achieved_gap,
            "boxes": self.boxes,
            "seconds": self.seconds,
            "status": self.status,
            "singular_offset": None if self.singular_pose is None else offset_record(self.singular_pose),
            "message": self.message,
        }

    def to_json(self) -> dict:
        """`record()` as strict JSON values: each non-finite number null, named under non_finite."""
        return strict(self.record())


def _vector(values) -> object:
    return arb_mat([[v] for v in values])


def _inf_norm_upper(matrix) -> float:
    """A float >= the largest absolute row sum of every matrix in the ball matrix."""
    rows = []
    for r in range(matrix.nrows()):
        total = arb(0)
        for c in range(matrix.ncols()):
            total += arb(float(matrix[r, c].abs_upper()))
        rows.append(float(total.upper()))
    return max(rows)


class PhysicsBoxModel:
    """Enclosures of J_SI, the loads and M_rb of one semi-regular design over boxes of offsets."""

    def __init__(self, design, physics: Physics, three_points: ThreePoints = ThreePoints()):
        arb_support.require()
        self.design = np.asarray(design, dtype=float)
        self.physics = physics
        # length 1: the interval model's J has rows [n_i, (R b_i) x n_i] in design units
        self.model = IntervalModel(design_geometry(self.design, three_points, 1.0))
        self._unit = arb(float(physics.unit_m))
        mass, gravity = arb(float(physics.mass_kg)), arb(float(physics.gravity_m_s2))
        self._mass = mass
        self._weight = [arb(0), arb(0), -(mass * gravity)]
        self._com = [arb(float(v)) * self._unit for v in physics.com]  # metres, platform frame
        self._inertia = ball_matrix(np.asarray(physics.inertia_kgm2, dtype=float))
        self._wrenches = [[arb(float(v)) for v in row] for row in physics.load_cases]
        self._k = arb(float(physics.leg_stiffness_N_per_m))

    def _si(self, jacobian):
        """J (design units) -> J_SI: the angular columns times unit_m (exact in ball arithmetic)."""
        return arb_mat([[jacobian[r, c] * (self._unit if c >= 3 else 1) for c in range(6)] for r in range(6)])

    def _arm(self, rotation) -> list:
        """r = R c (3 arb, metres) for a rotation ball (or its derivative)."""
        return [sum((rotation[r, c] * self._com[c] for c in range(3)), arb(0)) for r in range(3)]

    def _loads(self, rotation) -> list:
        """Per load case the load [F; tau] (arb_mat 6 x 1) at the platform centre: weight at R c plus the wrench."""
        torque = _cross(self._arm(rotation), self._weight)
        return [_vector([(self._weight + torque)[i] + wrench[i] for i in range(6)]) for wrench in self._wrenches]

    def _load_derivative(self, d_rotation):
        """d load / d angle (arb_mat 6 x 1, the same for every load case) from dR over the box."""
        return _vector([arb(0)] * 3 + _cross(self._arm(d_rotation), self._weight))

    def _mass_matrix(self, rotation, d_rotation=None):
        """M_rb (arb_mat 6 x 6) for the rotation ball `rotation`, or its derivative along dR = `d_rotation`."""
        zero, m = arb(0), self._mass
        skew = _skew(self._arm(rotation))
        if d_rotation is None:
            translational = [[m if c == r else zero for c in range(3)] for r in range(3)]
            coupling = skew
            rotational = rotation * self._inertia * rotation.transpose() + m * (skew.transpose() * skew)
        else:
            translational = [[zero] * 3 for _ in range(3)]
            coupling = _skew(self._arm(d_rotation))
            rotational = (
                d_rotation * self._inertia * rotation.transpose()
                + rotation * self._inertia * d_rotation.transpose()
                + m * (coupling.transpose() * skew + skew.transpose() * coupling)
            )
        rows = [translational[r] + [-m * coupling[r, c] for c in range(3)] for r in range(3)]
        rows += [[m * coupling[r, c] for c in range(3)] + [rotational[r, c] for c in range(3)] for r in range(3)]
        return arb_mat(rows)

    def over(self, low, high) -> tuple[float, float, np.ndarray, np.ndarray]:
        """(force upper bound (N, inf when not proven), frequency lower bound (Hz), centre offset (6,),
        split weight (6,)) over the box low <= p <= high of offsets (length, radians)."""
        low, high = np.asarray(low, dtype=float), np.asarray(high, dtype=float)
        values = self.model.over(low, high)
        centre = values.centre_offset
        active = [k for k in range(6) if high[k] > low[k]]
        angles = [interval(float(lo), float(hi)) for lo, hi in zip(low[3:], high[3:])]
        rotation, d_rotation = rotation_balls(*angles, derivatives=True)
        centre_rotation = rotation_balls(*[arb(float(v)) for v in centre[3:]], derivatives=False)[0]
        box = _Enclosure(
            jacobian=self._si(values.J),
            centre_jacobian=self._si(values.centre.J),
            d_jacobian=[self._si(d) for d in values.dJ],
            deviations=values.deviations,
            rotations=[None if k < 3 else d_rotation[k - 3] for k in active],
            rotation=rotation,
            centre_rotation=centre_rotation,
        )
        force, frequency = self._force_upper(box), self._frequency_lower(box)
        # split where the bounds widen most: each axis's first-order share of either bound, relative
        weight = np.zeros(6)
        weight[active] = np.maximum(box.force_weight / max(force, 1e-300), box.frequency_weight)
        return force, frequency, centre, weight

    def _force_upper(self, box: _Enclosure) -> float:
        """Upper bound of |f_i| over the box and the load cases (inf when B = J_SI^T is not shown regular)."""
        B, centre_B = box.jacobian.transpose(), box.centre_jacobian.transpose()
        d_B = [d.transpose() for d in box.d_jacobian]
        centre_float = midpoints(centre_B)
        try:
            inverse = np.linalg.inv(centre_float)
        except np.linalg.LinAlgError:
            return math.inf
        if not np.all(np.isfinite(inverse)):
            return math.inf
        X = ball_matrix(inverse)
        identity = _identity(6)
        # E = I - X B over the box: natural form, and centred (I - X B(c)) - sum_k X dB_k (p_k - c_k)
        E = identity - X * B
        centred_E = identity - X * centre_B
        for d, step in zip(d_B, box.deviations):
            centred_E -= (X * d) * step
        E = intersection(E, centred_E)
        beta = _inf_norm_upper(E)
        if not beta < 1.0:
            return math.inf
        row_sums = [arb(_inf_norm_upper(arb_mat([[E[r, c] for c in range(6)]]))) for r in range(6)]
        loads, centre_loads = self._loads(box.rotation), self._loads(box.centre_rotation)
        d_load = [None if d is None else self._load_derivative(d) for d in box.rotations]
        largest = 0.0
        for load, centre_load in zip(loads, centre_loads):
            approximate = -(inverse @ midpoints(centre_load)[:, 0])  # f~ = -X w(c), floats
            f0 = _vector([arb(float(v)) for v in approximate])
            # X (-w - B f~): natural, and centred X (-w(c) - B(c) f~) - sum_k X (dw_k + dB_k f~) (p_k - c_k)
            residual = X * (-load - B * f0)
            centred = X * (-centre_load - centre_B * f0)
            for k, (d, dw, step) in enumerate(zip(d_B, d_load, box.deviations)):
                shift = X * (d * f0 if dw is None else dw + d * f0)
                centred -= shift * step
                share = max(float(shift[i, 0].abs_upper()) for i in range(6)) * float(step.abs_upper())
                box.force_weight[k] = max(box.force_weight[k], share)
            residual = intersection(residual, centred)
            delta = arb(max(float(residual[i, 0].abs_upper()) for i in range(6))) / (1 - arb(beta))
            for i in range(6):
                bound = abs(arb(float(approximate[i]))) + arb(float(residual[i, 0].abs_upper())) + row_sums[i] * delta
                largest = max(largest, float(bound.upper()))
        return largest

    def _frequency_lower(self, box: _Enclosure) -> float:
        """Lower bound (Hz) of the first natural frequency over the box (0 when none positive is proven)."""
        centre_mass_ball = self._mass_matrix(box.centre_rotation)
        centre_mass = midpoints(centre_mass_ball)
        try:
            Y = np.linalg.inv(np.linalg.cholesky(0.5 * (centre_mass + centre_mass.T)))
        except np.linalg.LinAlgError:
            return 0.0
        Ya = ball_matrix(Y)
        Yt = Ya.transpose()
        # sigma_min(J_SI Y^T) over the box, by the centred forms of singular_bounds.extreme_bounds
        scaled = box.jacobian * Yt
        derivatives = [d * Yt for d in box.d_jacobian]
        _, sigma, _, _ = extreme_bounds(scaled, box.centre_jacobian * Yt, derivatives, box.deviations)
        relative, box.frequency_weight[:] = _sigma_min_lower(box.centre_jacobian, box.d_jacobian, box.deviations, Yt)
        cluster = _cluster_sigma_min_lower(scaled, box.centre_jacobian * Yt, derivatives, box.deviations)
        sigma = max(sigma, relative, cluster)
        # lambda_max(Y M_rb Y^T) over the box (~ 1): natural and centred forms, Weyl about the centre
        reduced = Ya * self._mass_matrix(box.rotation) * Yt
        centred = Ya * centre_mass_ball * Yt
        for d_rotation, step in zip(box.rotations, box.deviations):
            if d_rotation is not None:
                centred += (Ya * self._mass_matrix(box.rotation, d_rotation) * Yt) * step
        reduced = intersection(reduced, centred)
        _, largest, _ = weyl_bounds(reduced, midpoints(Ya * centre_mass_ball * Yt))
        if not sigma > 0.0 or not math.isfinite(largest[0]):
            return 0.0
        eigenvalue = self._k * arb(float(sigma)) ** 2 / arb(float(largest[0]))
        return float((eigenvalue.sqrt() / (2 * arb.pi())).lower())


def _sigma_min_lower(centre_jacobian, d_jacobian, deviations, Yt) -> tuple[float, np.ndarray]:
    """sigma_min(J(p) Y^T) lower bound over a box by the multiplicative perturbation
    J(p) Y^T = (I + E(p)) J(c) Y^T, E(p) = (J(p) - J(c)) J(c)^-1 in sum_k [dJ/dp_k](P) J(c)^-1 (p_k - c_k):
    sigma_min >= (1 - ||E||_2) sigma_min(J(c) Y^T). Where the two least singular values are
    close (a symmetric design's pair of modes) extreme_bounds' centred form does not apply, and
    this relative margin is far below Weyl's absolute one (Y scales the stiff directions up).
    Returns (the bound, each axis's share of ||E|| (len(deviations),))."""
    shares = np.zeros(len(deviations))
    try:
        inverse = centre_jacobian.inv()
    except ZeroDivisionError:
        return 0.0, shares
    spread = arb(0)  # >= ||E(p)||_2 over the box
    for k, (derivative, step) in enumerate(zip(d_jacobian, deviations)):
        mid, radius = midpoint_and_radius(derivative * inverse)
        norm = arb(float(point_singular_values(mid)[1][0])) + spectral_norm_upper(radius)
        share = norm * arb(float(step.abs_upper()))
        shares[k] = float(share.upper())
        spread += share
    if not float(spread.upper()) < 1:
        return 0.0, shares
    centre_mid, centre_radius = midpoint_and_radius(centre_jacobian * Yt)
    centre_sigma = arb(float(point_singular_values(centre_mid)[0][-1])) - spectral_norm_upper(centre_radius)
    return max(0.0, float(((1 - spread) * centre_sigma).lower())), shares


def _cluster_sigma_min_lower(box_matrix, centre_matrix, derivatives, deviations) -> float:
    """sigma_min lower bound over a box where the least singular values form a cluster (the pair
    of modes of a symmetric design), of second order in the box width.

    In the float SVD basis of the centre, A = U^T G(p) V (centred form over the box, intersected
    with the natural one) is split into the top block (the larger singular values) and the
    cluster; with H = A^T A, a <= lambda_min(H_cc) (sigma_min of the cluster's square block, Weyl
    on its projected enclosure), b <= lambda_min(H_tt) (likewise) and e >= ||H_ct||_2 (first
    order in the box), the Schur complement gives H >= lambda* I for the smaller root lambda* of
    (a - lambda)(b - lambda) = e^2; sigma_min(G) >= sqrt(lambda*) / (||U|| ||V||).
    """
    M0, _ = midpoint_and_radius(centre_matrix)
    U, S, Vt = np.linalg.svd(M0)
    n = len(S)
    gaps = [S[m - 1] - S[m] for m in range(1, n)]
    split = int(np.argmax(gaps[n // 2 - 1 :])) + n // 2  # the cluster: the singular values from `split` on
    Ua, Va = ball_matrix(U), ball_matrix(Vt.T)
    rotated = Ua.transpose() * centre_matrix * Va
    for derivative, step in zip(derivatives, deviations):
        rotated += (Ua.transpose() * derivative * Va) * step
    rotated = intersection(rotated, Ua.transpose() * box_matrix * Va)
    top, rest = range(split), range(split, n)

    def block(rows, cols):
        return arb_mat([[rotated[r, c] for c in cols] for r in rows])

    def least(ball) -> float:
        return float(weyl_bounds(ball, midpoint_and_radius(ball)[0])[0][-1])

    a = arb(least(block(rest, rest))) ** 2
    b = arb(least(block(top, top))) ** 2
    coupling = block(range(n), rest).transpose() * block(range(n), top)  # H_ct (cluster x top)
    e = arb(spectral_norm_upper(np.array([[float(coupling[r, c].abs_upper()) for c in top] for r in range(len(rest))])))
    root = ((a + b) - ((b - a) ** 2 + 4 * e * e).sqrt()) / 2
    if not float(root.lower()) > 0:
        return 0.0
    # ||U||, ||V|| <= sqrt(1 + ||U^T U - I||_F): the float factors are not exactly orthogonal
    identity = _identity(n)
    growth = arb(1)
    for factor in (Ua, Va):
        defect = factor.transpose() * factor - identity
        squares = sum((arb(float(defect[r, c].abs_upper())) ** 2 for r in range(n) for c in range(n)), arb(0))
        growth *= (1 + arb(float(squares.sqrt().upper()))).sqrt()
    return max(0.0, float((root.sqrt() / growth).lower()))


@dataclass
class _Enclosure:
    """One box's enclosures: J_SI over the box and at its centre, dJ_SI/dp_k over the box and
    p_k - c_k for the active axes k, dR/dp_k over the box (None for a translation), R over
    the box and at the centre (balls)."""

    jacobian: object
    centre_jacobian: object
    d_jacobian: list
    deviations: list
    rotations: list
    rotation: object
    centre_rotation: object
    force_weight: np.ndarray = None
    frequency_weight: np.ndarray = None

    def __post_init__(self):
        self.force_weight = np.zeros(len(self.deviations))
        self.frequency_weight = np.zeros(len(self.deviations))


def _cross(a, b) -> list:
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def _skew(v):
    zero = arb(0)
    return arb_mat([[zero, -v[2], v[1]], [v[2], zero, -v[0]], [-v[1], v[0], zero]])


def _identity(n: int):
    identity = arb_mat(n, n)
    for i in range(n):
        identity[i, i] = arb(1)
    return identity


def _found(design, physics: Physics, offsets) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(largest |f_i| (N,), first frequency (N,), singular (N,)) at offsets (N, 6) by the float model."""
    over = physics_over_poses(design, offsets, physics)
    return over.pose_max_force, over.first_frequency, over.singular


class _Box:
    __slots__ = ("low", "high", "force", "frequency", "weight", "centre")

    def __init__(self, low, high, force, frequency, weight, centre):
        self.low, self.high, self.force, self.frequency = low, high, force, frequency
        self.weight, self.centre = weight, centre


def certify_physics_box(
    design,
    physics: Physics,
    low,
    high,
    three_points: ThreePoints = ThreePoints(),
    gap: float = 0.01,
    max_boxes: int = 2000,
    max_seconds: float | None = None,
) -> PhysicsBounds:
    """Proven bounds of max |f_i| and of the first natural frequency of a semi-regular design (5,)
    over the box of offsets low <= p <= high (6,) (length, radians). gap: target relative gap
    between each bound and the extreme found (> 0); max_boxes, max_seconds: budgets."""
    if not gap > 0:
        raise ValueError(f"gap must be > 0, got {gap!r}")
    started = time.perf_counter()
    low, high = np.asarray(low, dtype=float), np.asarray(high, dtype=float)
    widths = np.where(high > low, high - low, 1.0)
    model = FloatPhysicsModel(design, physics, three_points)
    vertices = np.array(list(itertools.product(*[sorted({lo, hi}) for lo, hi in zip(low, high)])), dtype=float)
    forces, frequencies, singular = _found(model.design, physics, vertices)
    worst = int(np.argmax(forces))
    least = int(np.argmin(frequencies))
    found = {"force": float(forces[worst]), "frequency": float(frequencies[least])}
    poses = {"force": vertices[worst].copy(), "frequency": vertices[least].copy()}
    # a singular pose met at a vertex or a box centre is the answer: nothing finite bounds the forces
    met = {"singular": vertices[int(np.argmax(singular))].copy() if singular.any() else None}
    boxes = 0

    def evaluate(pairs) -> list[_Box]:
        """The boxes (low, high) bounded, those with the same active axes in one call, and their
        centres' values taken as found extremes."""
        nonlocal boxes
        boxes += len(pairs)
        out = [None] * len(pairs)
        for members, lows, highs in active_groups(pairs):
            force, frequency, centres, weights = model.over_many(lows, highs, (1 - gap) * found["frequency"])
            at_force, at_frequency, at_singular = _found(model.design, physics, centres)
            if at_singular.any() and met["singular"] is None:
                met["singular"] = centres[int(np.argmax(at_singular))].copy()
            if at_force.max() > found["force"]:
                found["force"], poses["force"] = float(at_force.max()), centres[int(np.argmax(at_force))].copy()
            if at_frequency.min() < found["frequency"]:
                found["frequency"] = float(at_frequency.min())
                poses["frequency"] = centres[int(np.argmin(at_frequency))].copy()
            for j, i in enumerate(members):
                out[i] = _Box(lows[j], highs[j], float(force[j]), float(frequency[j]), weights[j], centres[j])
        return out

    def excess(box: _Box) -> float:
        force = (box.force - found["force"]) / max(found["force"], 1e-12)
        frequency = (found["frequency"] - box.frequency) / max(found["frequency"], 1e-12)
        return float(max(force, frequency))

    counter = itertools.count()
    heap: list = []
    kept: list[_Box] = []

    def push(box: _Box) -> None:
        heapq.heappush(heap, (-excess(box), next(counter), box))

    for root in evaluate([(low, high)]):
        push(root)
    status = "certified"

    def room(count: int) -> bool:
        """Whether `count` boxes may be split now: the box budget and the time budget."""
        out_of_time = max_seconds is not None and time.perf_counter() - started > max_seconds
        return boxes + 2 * count <= max_boxes and not out_of_time

    while heap and met["singular"] is None:
        # up to BATCH boxes are split per round, their children bounded together (as the
        # geometric branch and bound does)
        batch, ended = pop_round(heap, counter, excess, gap, kept, room)
        if batch:
            for child in evaluate([pair for box in batch for pair in bisect_box(box, widths)]):
                push(child)
        if ended:
            status = "budget"
            break

    leaves = kept + [entry[2] for entry in heap]
    force_upper = max(leaf.force for leaf in leaves)
    frequency_lower = max(0.0, min(leaf.frequency for leaf in leaves))
    if met["singular"] is not None:
        force_upper, frequency_lower, status = math.inf, 0.0, "singular"
    if not math.isfinite(force_upper) and status == "budget":
        status = "singular"
    achieved = math.inf
    if math.isfinite(force_upper):
        achieved = max(
            (force_upper - found["force"]) / max(found["force"], 1e-12),
            (found["frequency"] - frequency_lower) / max(found["frequency"], 1e-12),
        )
    if status == "certified" and not achieved <= gap:
        status = "budget"  # a point box (nothing to split) left short of the gap
    return PhysicsBounds(
        leg_force_upper_N=force_upper if math.isfinite(force_upper) else None,
        leg_force_found_N=found["force"],
        leg_force_pose=poses["force"],
        frequency_lower_hz=frequency_lower,
        frequency_found_hz=found["frequency"],
        frequency_pose=poses["frequency"],
        gap=gap,
        achieved_gap=float(achieved),
        boxes=boxes,
        seconds=time.perf_counter() - started,
        status=status,
        singular_pose=met["singular"],
    )


def certify_physics(
    design,
    physics: Physics,
    workspace: Workspace,
    three_points: ThreePoints = ThreePoints(),
    gap: float = 0.01,
    max_boxes: int = 2000,
    max_seconds: float | None = None,
) -> PhysicsBounds:
    """`certify_physics_box` over the continuous box of `workspace` (its axis ranges)."""
    ranges = workspace.axis_ranges()
    return certify_physics_box(design, physics, ranges[:, 0], ranges[:, 1], three_points, gap, max_boxes, max_seconds)
