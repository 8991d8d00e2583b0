"""Proven bounds of the data-sheet figures (model/datasheet.py) over boxes of poses and travel segments.

J_SI (6, 6), rows [n_i, (R b_i) x n_i] in metres, over a box from the interval model (centred and
natural forms, arb), its angular columns times unit_m. Per box, each figure's worst is bounded
from above through 15 quantities:

- max_i |J_ij| per axis j (velocity v / max_i |J_ij| from below), J's entries enclosed directly;
- sum_i |(J^-1)_ji| per axis j (resolution delta sum_i |(J^-1)_ji| from above) and, for the
  translations, sum_i (J^-1)_ji^2 = k (K^-1)_jj (stiffness 1 / (K^-1)_jj from below). Row j of
  J^-1 is column j of Y = B^-1, B = J_SI^T. With X ~ inv(B(c)) (float), Y~ = X,
  E = I - X B and beta >= ||E||_inf < 1, every Y of the box satisfies
  Y - Y~ = X (I - B Y~) + E (Y - Y~), so column j has ||Y_j - Y~_j||_inf <= delta_j =
  ||R_j||_inf / (1 - beta), R = X (I - B Y~), and |Y_ij| <= |Y~_ij| + |R_ij| + (|E| 1)_i delta_j.

DatasheetBoxModel computes them one box at a time in arb (the tests' second implementation);
physics_float.FloatPhysicsModel's figures_over_many the same in numpy intervals over a batch of
boxes (certify_datasheet's default).
A branch and bound over the bisection of branch_and_bound.py (up to BATCH boxes farthest, relative,
from the values found at poses are split per round) tightens them until the gap is met or the
budget ends; the bounds are the largest over every box, none dropped. The travel's proven inner interval per
axis: each side of the sampled interval shrunk, by bisection on the shrink factor, until
certify_boxes proves the leg lengths, joint angles and clearance on the segment.
"""

from __future__ import annotations

import heapq
import itertools
import math
import time
from dataclasses import dataclass

import numpy as np

from ..model.datasheet import TravelLimits, jacobians_SI
from ..model.physics import SINGULAR_RTOL, Physics
from ..model.three_points import ThreePoints
from ..model.workspace import offset_record
from .arb import arb, arb_mat, ball_matrix, intersection, magnitude, midpoints
from .branch_and_bound import bisect_box, certify_boxes
from .interval_model import design_geometry
from .physics_bound import PhysicsBoxModel
from .physics_float import FloatPhysicsModel
from .rounds import active_groups, pop_round

#: Quantity rows: max_i |J_ij| (6), sum_i |(J^-1)_ji| (6), sum_i (J^-1)_ji^2 for x, y, z (3).
COLUMN, INVERSE_ABS, INVERSE_SQUARE = 0, 6, 12
QUANTITIES = 15
#: Rounds of the bisection on each travel side's shrink factor, and each round's box budget.
TRAVEL_ROUNDS = 8
TRAVEL_BOXES = 200


def _found(jacobians: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(quantities (N, 15), singular (N,)) at the J_SI (N, 6, 6) of poses, numpy."""
    values = np.zeros((len(jacobians), QUANTITIES))
    values[:, COLUMN:INVERSE_ABS] = np.max(np.abs(jacobians), axis=1)
    sigma = np.linalg.svd(jacobians, compute_uv=False)
    singular = ~(sigma[:, -1] > SINGULAR_RTOL * sigma[:, 0])
    regular = ~singular
    if regular.any():
        inverse = np.linalg.inv(jacobians[regular])
        values[regular, INVERSE_ABS:INVERSE_SQUARE] = np.abs(inverse).sum(axis=2)
        values[regular, INVERSE_SQUARE:] = (inverse[:, :3, :] ** 2).sum(axis=2)
    values[singular, INVERSE_ABS:] = math.inf
    return values, singular


class DatasheetBoxModel(PhysicsBoxModel):
    """Upper bounds of the 15 quantities of one semi-regular design over boxes of offsets (J_SI
    from physics_bound's enclosures of the interval model)."""

    def figures_over(self, low, high) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(upper bounds (15,) over the box low <= p <= high (inf where B is not shown regular),
        centre offset (6,), split weight (6,): each axis's first-order share of B's relative spread)."""
        low, high = np.asarray(low, dtype=float), np.asarray(high, dtype=float)
        values = self.model.over(low, high)
        J = self._si(values.J)
        upper = np.full(QUANTITIES, math.inf)
        upper[COLUMN:INVERSE_ABS] = [max(magnitude(J[i, j]) for i in range(6)) for j in range(6)]
        shares = np.zeros(int(np.sum(high > low)))
        derivatives = [self._si(d).transpose() for d in values.dJ]
        centre = self._si(values.centre.J).transpose()
        inverse = self._inverse_upper(J.transpose(), centre, derivatives, values.deviations, shares)
        if inverse is not None:
            upper[INVERSE_ABS:INVERSE_SQUARE] = [float(sum(column, arb(0)).upper()) for column in inverse]
            upper[INVERSE_SQUARE:] = [float(sum((v * v for v in column), arb(0)).upper()) for column in inverse[:3]]
        weight = np.zeros(6)
        weight[high > low] = shares
        return upper, values.centre_offset, weight

    def figures_over_many(self, lows, highs) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """figures_over of each box (B, 6): (upper (B, 15), centres (B, 6), weights (B, 6))."""
        results = [self.figures_over(low, high) for low, high in zip(lows, highs)]
        return tuple(np.array([r[part] for r in results]) for part in range(3))

    @staticmethod
    def _inverse_upper(B, centre_B, d_B, deviations, shares) -> list | None:
        """Per column j of B^-1 over the box, the 6 arb upper bounds of |(B^-1)_ij| (None: B not
        shown regular); fills shares (len(deviations),) with each axis's ||X dB_k||_max |p_k - c_k|."""
        try:
            approximate = np.linalg.inv(midpoints(centre_B))
        except np.linalg.LinAlgError:
            return None
        if not np.all(np.isfinite(approximate)):
            return None
        X = ball_matrix(approximate)
        identity = arb_mat(6, 6)
        for i in range(6):
            identity[i, i] = arb(1)
        # E = I - X B: natural form, and centred (I - X B(c)) - sum_k X dB_k (p_k - c_k)
        E, centred_E = identity - X * B, identity - X * centre_B
        # R = X (I - B Y~): natural, and centred X (I - B(c) Y~) - sum_k X dB_k Y~ (p_k - c_k)
        R, centred_R = X * (identity - B * X), X * (identity - centre_B * X)
        for k, (d, step) in enumerate(zip(d_B, deviations)):
            shift = X * d
            shares[k] = max(magnitude(shift[r, c]) for r in range(6) for c in range(6)) * magnitude(step)
            centred_E -= shift * step
            centred_R -= (shift * X) * step
        E, R = intersection(E, centred_E), intersection(R, centred_R)
        E_abs = np.array([[magnitude(E[i, c]) for c in range(6)] for i in range(6)])  # >= |E| entrywise
        row_sums = [sum((arb(v) for v in row), arb(0)) for row in E_abs]
        beta = max(float(total.upper()) for total in row_sums)
        columns = []
        for j in range(6):
            residual = np.array([magnitude(R[i, j]) for i in range(6)])  # >= |R_j|
            spread = _componentwise(E_abs, residual)
            if beta < 1.0:
                delta = arb(float(residual.max())) / (1 - arb(beta))
                norm_wise = [float((arb(residual[i]) + row_sums[i] * delta).upper()) for i in range(6)]
                spread = norm_wise if spread is None else np.minimum(spread, norm_wise)
            if spread is None:
                return None
            columns.append(
                [arb(float((abs(arb(float(approximate[i, j]))) + arb(spread[i])).upper())) for i in range(6)]
            )
        return columns


def _componentwise(magnitude: np.ndarray, residual: np.ndarray) -> np.ndarray | None:
    """v (6,) >= |Y_j - Y~_j| from z <= r + |E| z (z = |Y_j - Y~_j|, r = residual, |E| <= magnitude),
    or None. v ~ (I - |E|)^-1 r in floats, accepted when r + |E| v <= v and |E| v < v hold in ball
    arithmetic: then w = z - v has w+ <= |E| w+ and |E| v <= t v, t < 1, so w+ = 0 (and rho(|E|) < 1,
    so every B(p) of the box is regular). Tighter than the norm-wise bound where E's rows differ,
    and it holds where ||E||_inf >= 1."""
    try:
        v = np.linalg.solve(np.eye(6) - magnitude, residual)
    except np.linalg.LinAlgError:
        return None
    v = np.maximum(v, 0.0) * (1 + 1e-9) + 1e-300
    if not np.all(np.isfinite(v)):
        return None
    for i in range(6):
        pushed = sum((arb(float(magnitude[i, c])) * arb(float(v[c])) for c in range(6)), arb(0))
        if not (float((pushed + arb(float(residual[i]))).upper()) <= v[i] and float(pushed.upper()) < v[i]):
            return None
    return v


#: Why a bound ended, as physics_bound.STATUSES.
STATUSES = ("certified", "budget", "singular")


@dataclass(frozen=True)
class DatasheetBounds:
    """Proven upper bounds (15,) of the quantities (QUANTITIES rows) over every box (inf: not
    proven finite), the largest found at a pose (15,), achieved_gap (the largest relative gap
    left), boxes evaluated, status in STATUSES and singular_pose (offset (6,) where J_SI is
    singular, None when none was met)."""

    upper: np.ndarray
    found: np.ndarray
    gap: float
    achieved_gap: float
    boxes: int
    seconds: float
    status: str
    singular_pose: np.ndarray | None = None

    @property
    def message(self) -> str:
        """One line saying what holds."""
        if self.singular_pose is not None:
            where = ", ".join(f"{name}={value:g}" for name, value in offset_record(self.singular_pose).items())
            return f"not certified: J_SI is singular at offset {where} (length, degrees): no stiffness, no resolution"
        if self.status == "singular":
            return f"not certified: J_SI^-1 not proven finite on every box after {self.boxes} boxes"
        head = "certified" if self.status == "certified" else "budget reached"
        return f"{head}: stiffness, resolution and speed to a relative gap {self.achieved_gap:.3g} ({self.boxes} boxes)"

    def _proven(self, row: int) -> arb | None:
        value = self.upper[row]
        return None if self.status == "singular" or not math.isfinite(value) else arb(float(value))

    def stiffness_lower_N_per_m(self, k: float) -> list:
        """(3,) lower bounds of 1 / (K^-1)_jj = k / sum_i (J^-1)_ji^2 along x, y, z (None: singular)."""
        bounds = [self._proven(INVERSE_SQUARE + j) for j in range(3)]
        return [None if b is None else float((arb(float(k)) / b).lower()) for b in bounds]

    def resolution_upper(self, step_m: float) -> list:
        """(6,) upper bounds of step_m sum_i |(J^-1)_ji| (m, then rad; None: singular)."""
        bounds = [self._proven(INVERSE_ABS + j) for j in range(6)]
        return [None if b is None else float((arb(float(step_m)) * b).upper()) for b in bounds]

    def velocity_lower(self, speed_m_s: float) -> list:
        """(6,) lower bounds of speed_m_s / max_i |J_ij| (m/s, then rad/s)."""
        return [float((arb(float(speed_m_s)) / arb(float(self.upper[COLUMN + j]))).lower()) for j in range(6)]


def certify_datasheet(
    design,
    physics: Physics,
    roots,
    three_points: ThreePoints = ThreePoints(),
    gap: float = 0.01,
    max_boxes: int = 2000,
    model=None,
) -> DatasheetBounds:
    """Proven bounds of the data-sheet quantities of a semi-regular design (5,) over the union of
    boxes `roots` [(low (6,), high (6,)), ...] of offsets (length, radians; low = high: one pose),
    as branch_and_bound.workspace_roots gives them. gap: target relative gap (> 0); model: anything
    with figures_over_many (physics_float.FloatPhysicsModel by default, DatasheetBoxModel the arb one)."""
    if not gap > 0:
        raise ValueError(f"gap must be > 0, got {gap!r}")
    started = time.perf_counter()
    model = model or FloatPhysicsModel(design, physics, three_points)
    roots = [(np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)) for lo, hi in roots]
    spans = np.max([hi - lo for lo, hi in roots], axis=0)
    widths = np.where(spans > 0, spans, 1.0)
    corners = np.vstack([np.array(list(itertools.product(*zip(lo, hi)))) for lo, hi in roots])
    values, singular = _found(jacobians_SI(model.design, corners, physics))
    found = values.max(axis=0)
    met = corners[int(np.argmax(singular))].copy() if singular.any() else None
    boxes = 0

    class Box:
        __slots__ = ("low", "high", "upper", "centre", "weight")

    def evaluate(pairs) -> list:
        """The boxes (low, high) bounded, those with the same active axes in one call, and the
        quantities at their centres taken as found."""
        nonlocal boxes, found, met
        boxes += len(pairs)
        out = [None] * len(pairs)
        for members, lows, highs in active_groups(pairs):
            upper, centres, weights = model.figures_over_many(lows, highs)
            at, at_singular = _found(jacobians_SI(model.design, centres, physics))
            if at_singular.any() and met is None:
                met = centres[int(np.argmax(at_singular))].copy()
            found = np.maximum(found, at.max(axis=0))
            for j, i in enumerate(members):
                box = out[i] = Box()
                box.low, box.high, box.upper, box.centre, box.weight = (
                    lows[j],
                    highs[j],
                    upper[j],
                    centres[j],
                    weights[j],
                )
        return out

    def excess(box: Box) -> float:
        with np.errstate(invalid="ignore"):
            return float(np.max((box.upper - found) / np.maximum(found, 1e-300)))

    counter = itertools.count()
    heap: list = []
    kept: list = []
    for box in evaluate(roots):
        heapq.heappush(heap, (-excess(box), next(counter), box))
    status = "certified"
    while heap and met is None:
        # up to BATCH boxes split per round, their children bounded together
        batch, ended = pop_round(heap, counter, excess, gap, kept, lambda count: boxes + 2 * count <= max_boxes)
        if batch:
            for child in evaluate([pair for box in batch for pair in bisect_box(box, widths)]):
                heapq.heappush(heap, (-excess(child), next(counter), child))
        if ended:
            status = "budget"
            break
    leaves = kept + [entry[2] for entry in heap]
    upper = np.max([leaf.upper for leaf in leaves], axis=0)
    if met is not None or not np.all(np.isfinite(upper)):
        status = "singular"  # a singular pose met, or J_SI^-1 not shown finite on a box left
    with np.errstate(invalid="ignore"):
        achieved = float(np.max((upper - found) / np.maximum(found, 1e-300)))
    if status == "certified" and not achieved <= gap:
        status = "budget"
    return DatasheetBounds(upper, found, gap, achieved, boxes, time.perf_counter() - started, status, met)


def _segment_holds(geometry, low, high, limits: TravelLimits, gap: float, max_boxes: int) -> bool:
    """Whether certify_boxes proves every limit of `limits` (design units) on the box low..high."""
    clearance = limits.clearance is not None
    bounds = certify_boxes(geometry, [(low, high)], gap, max_boxes, clearance=clearance)
    if bounds.status == "singular":
        return False
    ok = True
    if limits.leg_window is not None:
        window = np.asarray(limits.leg_window, dtype=float)
        ok &= bool(np.all(bounds.leg_length[:, 0] >= window[:, 0]) and np.all(bounds.leg_length[:, 1] <= window[:, 1]))
    base_limit, platform_limit = limits.joint_angle_deg or (None, None)
    if base_limit is not None:
        ok &= bounds.base_angle_deg[0] <= base_limit
    if platform_limit is not None:
        ok &= bounds.platform_angle_deg[0] <= platform_limit
    if clearance:
        ok &= bounds.clearance_lower is not None and bounds.clearance_lower >= limits.clearance
    return bool(ok)


def proven_travel(
    design,
    axis: int,
    travel: tuple[float, float],
    limits: TravelLimits,
    three_points: ThreePoints = ThreePoints(),
    gap: float = 0.01,
    max_boxes: int = TRAVEL_BOXES,
    rounds: int = TRAVEL_ROUNDS,
) -> tuple[float, float] | None:
    """[lo', hi'] with lo <= lo' <= 0 <= hi' <= hi on which every limit is proven along `axis`
    (0..5) alone, for the sampled travel (lo, hi) (design units or radians): each side shrunk by
    bisection on its factor s in [0, 1] (`rounds` rounds, s = 1 tried first), each try
    certify_boxes with `max_boxes`. None when the neutral pose itself is not proven."""
    geometry = design_geometry(design, three_points)
    ends = []
    for end in travel:

        def holds(factor: float, end: float = end) -> bool:
            low, high = np.zeros(6), np.zeros(6)
            low[axis], high[axis] = sorted((0.0, factor * end))
            return _segment_holds(geometry, low, high, limits, gap, max_boxes)

        if holds(1.0):
            ends.append(float(end))
            continue
        good, bad = 0.0, 1.0
        for _ in range(rounds):
            middle = 0.5 * (good + bad)
            good, bad = (middle, bad) if holds(middle) else (good, middle)
        if good == 0.0 and not holds(0.0):
            return None
        ends.append(good * float(end))
    return ends[0], ends[1]
