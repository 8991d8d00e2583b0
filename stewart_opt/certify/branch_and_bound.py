"""Branch and bound over sub-boxes of a workspace: proven bounds on cond, sigma_min, legs and joint angles.

Every quantity is written as one to bound from above (a lower bound of sigma_min is an upper
bound of -sigma_min). Each sub-box gets an upper bound of each quantity from the interval
model, and each box centre (and, first, each vertex of the workspace box) a value found at a
pose. The box whose bound exceeds the best value found by the most, relative to it, is bisected
along the axis that widens M's enclosure most; a box whose every bound is within the target
gap of the best values is set aside. The bounds over the whole workspace are the largest over
all boxes, kept or set aside, so no box is ever dropped.
"""

from __future__ import annotations

import heapq
import itertools
import math
import time

import numpy as np

from ..model.indices import SINGULAR_RTOL
from ..model.three_points import ThreePoints
from ..model.workspace import Workspace
from . import arb as arb_support
from . import vertex_bound
from .arb import arb, interval
from .clearance_bound import clearance_lower
from .float_intervals import Intervals
from .float_model import FloatIntervalModel
from .interval_model import Geometry, IntervalModel, PointValues, design_geometry
from .result import CertifiedBounds
from .singular_bounds import box_vertex_bounds, extreme_bounds, midpoint_and_radius, vertex_inputs

#: Quantity rows: 0 cond, 1 -sigma_min(M), 2..7 -leg length, 8..13 leg length, 14 base angle,
#: 15 platform angle (degrees), 16 -clearance.
COND, SIGMA, LEG_LOW, LEG_HIGH, BASE, PLATFORM, CLEARANCE = 0, 1, 2, 8, 14, 15, 16
QUANTITIES = 17
#: Sampled cond at or above this is a singular pose (as model.indices.SINGULAR_RTOL).
SINGULAR_COND = 1.0 / SINGULAR_RTOL
#: A box that cannot exclude sigma_min = 0 and is narrower than this (relative to the
#: workspace's widths) is not split further: a singular pose is there to this resolution.
MIN_RELATIVE_WIDTH = 1e-9
#: Boxes split per round of the branch and bound (their children evaluated in one call).
BATCH = 8
#: Interval models: numpy intervals (float_model.py, cond(M) only) or arb (interval_model.py).
BACKENDS = ("auto", "float", "arb")


def _ends(values) -> tuple[np.ndarray, np.ndarray]:
    """(lower, upper) float arrays of Intervals or of a list of arb balls."""
    if isinstance(values, Intervals):
        return values.lo, values.hi
    return np.array([float(v.lower()) for v in values]), np.array([float(v.upper()) for v in values])


def _mids(values) -> np.ndarray:
    """Float midpoints of Intervals or of a list of arb balls."""
    if isinstance(values, Intervals):
        return 0.5 * values.lo + 0.5 * values.hi
    return np.array([float(v.mid()) for v in values])


def _arb_vectors(vectors) -> list:
    """Leg vectors as 6 x 3 arb balls from Intervals (3, 6) (or already so)."""
    if not isinstance(vectors, Intervals):
        return vectors
    return [[interval(float(vectors.lo[r, i]), float(vectors.hi[r, i])) for r in range(3)] for i in range(6)]


def _angle_upper(cosines) -> float:
    """Upper bound (degrees) of the angles whose cosines lie in the balls `cosines` (or Intervals)."""
    least = max(-1.0, float(np.min(_ends(cosines)[0])))
    return float((arb(least).acos() * 180 / arb.pi()).upper()) if least < 1.0 else 0.0


def _found(point: PointValues, jacobian: str, clearance: bool, base, centre=None) -> tuple[np.ndarray, np.ndarray]:
    """Values at one pose (floats), in the quantity rows; and the float SVD's values of M.
    centre: (midpoint_and_radius(point.M), numpy's SVD of that midpoint) if already computed."""
    if centre is None:
        M0, _ = midpoint_and_radius(point.M)
        sigma = np.linalg.svd(M0, compute_uv=False)
    else:
        sigma = centre[1][1]
    values = np.full(QUANTITIES, -np.inf)
    if jacobian == "J":
        sigma_J = np.linalg.svd(midpoint_and_radius(point.J)[0], compute_uv=False)
        values[COND] = math.inf if sigma_J[-1] <= SINGULAR_RTOL * sigma_J[0] else sigma_J[0] / sigma_J[-1]
    else:
        values[COND] = math.inf if sigma[-1] <= SINGULAR_RTOL * sigma[0] else sigma[0] / sigma[-1]
    values[SIGMA] = -sigma[-1]
    legs = _mids(point.legs)
    values[LEG_LOW : LEG_LOW + 6] = -legs
    values[LEG_HIGH : LEG_HIGH + 6] = legs
    values[BASE] = np.degrees(np.arccos(np.clip(_mids(point.cos_base), -1, 1))).max()
    values[PLATFORM] = np.degrees(np.arccos(np.clip(_mids(point.cos_platform), -1, 1))).max()
    if clearance:
        values[CLEARANCE] = -clearance_lower(base, _arb_vectors(point.vectors), np.zeros(6))
    return values, sigma


def _bounds(box, jacobian: str, clearance: bool, base, centre=None, vertex=None) -> np.ndarray:
    """Upper bounds over a box (BoxValues), in the quantity rows; centre and vertex as in extreme_bounds (of M)."""
    bounds = np.full(QUANTITIES, -np.inf)
    _, sigma_min, cond, _ = extreme_bounds(box.M, box.centre.M, box.dM, box.deviations, centre, vertex)
    bounds[SIGMA] = -sigma_min
    if jacobian == "J":
        _, _, cond, _ = extreme_bounds(box.J, box.centre.J, box.dJ, box.deviations)
    bounds[COND] = cond
    leg_low, leg_high = _ends(box.legs)
    bounds[LEG_LOW : LEG_LOW + 6] = -leg_low
    bounds[LEG_HIGH : LEG_HIGH + 6] = leg_high
    bounds[BASE] = _angle_upper(box.cos_base)
    bounds[PLATFORM] = _angle_upper(box.cos_platform)
    if clearance:
        bounds[CLEARANCE] = -clearance_lower(base, _arb_vectors(box.centre.vectors), box.displacement)
    return bounds


def _vertex_bounds(boxes, mid_radii) -> list:
    """Per box (BoxValues) its vertex bounds of M (sigma_max, sigma_min, cond), computed for all
    boxes in one batch (vertex_bound.py), or None each when there is nothing to batch;
    mid_radii: midpoint_and_radius of each box's centre M."""
    if not vertex_bound.USE_VERTEX_BOUNDS or not boxes or not boxes[0].deviations:
        return [None] * len(boxes)
    return box_vertex_bounds(
        [vertex_inputs(box.centre.M, box.dM, box.deviations, mr) for box, mr in zip(boxes, mid_radii)]
    )


def _scales(found: np.ndarray, geometry: Geometry) -> np.ndarray:
    """What a relative gap is relative to, per quantity: |best found|, with floors for values near 0."""
    floors = np.full(QUANTITIES, 1e-9)
    floors[LEG_LOW : LEG_HIGH + 6] = 1e-6 * geometry.platform_radius
    floors[[BASE, PLATFORM]] = 0.1  # degrees
    floors[CLEARANCE] = 1e-3 * geometry.platform_radius
    return np.maximum(np.abs(found), floors)


class _Box:
    __slots__ = ("low", "high", "bounds", "weight", "centre")

    def __init__(self, low, high, bounds, weight, centre):
        self.low, self.high, self.bounds, self.weight, self.centre = low, high, bounds, weight, centre


def certify_box(
    geometry: Geometry,
    low,
    high,
    gap: float = 0.01,
    max_boxes: int = 50000,
    jacobian: str = "M",
    clearance: bool = False,
    progress: bool = False,
    split=None,
    max_seconds: float | None = None,
    backend: str = "auto",
) -> CertifiedBounds:
    """Proven bounds over the box of offsets low <= p <= high (6,) (length, radians).

    gap: target relative gap between each bound and the best value found (> 0); max_boxes:
    the budget of sub-boxes evaluated; jacobian: 'M' or 'J' for the condition number (J needs
    geometry.length); clearance: also bound the leg clearance (linear convergence, costly);
    progress: a tqdm bar on stderr for runs over a second; max_seconds: a time budget (None:
    none), which ends the run like the box budget. split: a function (box) -> children,
    for tests only (None: bisection). backend: the interval model, 'float' (numpy intervals,
    cond(M) only), 'arb' or 'auto' (float for cond(M), arb for cond(J)); the bounds are rigorous
    either way and nearly equal (the float model rounds each operation outward by one ulp).
    """
    arb_support.require()
    if jacobian not in ("M", "J"):
        raise ValueError(f"jacobian must be 'M' or 'J', got {jacobian!r}")
    if jacobian == "J" and geometry.length is None:
        raise ValueError("jacobian 'J' needs the characteristic length L (geometry.length)")
    if not gap > 0:
        raise ValueError(f"gap must be > 0, got {gap!r}")
    if backend not in BACKENDS:
        raise ValueError(f"backend must be one of {BACKENDS}, got {backend!r}")
    if backend == "float" and jacobian == "J":
        raise ValueError("the float interval model has no J: use backend 'arb' or 'auto' for jacobian 'J'")
    started = time.perf_counter()
    low, high = np.asarray(low, dtype=float), np.asarray(high, dtype=float)
    widths = np.where(high > low, high - low, 1.0)
    model = IntervalModel(geometry) if backend == "arb" or jacobian == "J" else FloatIntervalModel(geometry)
    base = [[arb(float(v)) for v in row] for row in geometry.base]

    found = np.full(QUANTITIES, -np.inf)
    found_pose = np.zeros((QUANTITIES, 6))

    def record(values, offset):
        better = values > found
        found[better] = values[better]
        found_pose[better] = offset

    ranges = [sorted({lo, hi}) for lo, hi in zip(low, high)]
    for vertex in itertools.product(*ranges):
        record(_found(model.at(vertex), jacobian, clearance, base)[0], np.array(vertex))

    def climb():
        # A bounded compass search from the worst pose found: the found value is a pose's value,
        # so climbing only makes it a sharper lower bound of the worst case (never unsafe).
        if not math.isfinite(found[COND]):
            return
        start, value = found_pose[COND].copy(), found[COND]

        def values_at(offset):
            return _found(model.at(offset), jacobian, clearance, base)[0]

        best, best_value = local_max_cond(values_at, start, value, low, high)
        if best_value > value:
            record(_found(model.at(best), jacobian, clearance, base)[0], best)

    climb()
    counter = itertools.count()
    heap: list = []
    kept: list[np.ndarray] = []
    boxes = 0

    def evaluate(children) -> list[_Box]:
        """The _Box of each (low, high) child; the float model takes them in one call."""
        nonlocal boxes
        boxes += len(children)
        if isinstance(model, FloatIntervalModel):
            all_values = model.over_many(np.array([c[0] for c in children]), np.array([c[1] for c in children]))
        else:
            all_values = [model.over(lo, hi) for lo, hi in children]
        mid_radii = [midpoint_and_radius(values.centre.M) for values in all_values]
        vertices = _vertex_bounds(all_values, mid_radii)
        out = []
        for (lo, hi), values, mid_radius, vertex in zip(children, all_values, mid_radii, vertices):
            centre = (mid_radius, np.linalg.svd(mid_radius[0]))  # shared by the value found and the bounds
            record(_found(values.centre, jacobian, clearance, base, centre)[0], values.centre_offset)
            bounds = _bounds(values, jacobian, clearance, base, centre, vertex)
            out.append(_Box(lo, hi, bounds, values.split_weight, values.centre_offset))
        return out

    def excess(box: _Box) -> float:
        with np.errstate(invalid="ignore"):
            ratios = (box.bounds - found) / _scales(found, geometry)
        ratios = np.where(np.isnan(ratios), 0.0, ratios)  # -inf - -inf: a quantity not bounded
        if math.isinf(ratios[COND]):
            # sigma_min not yet away from 0: first the boxes where its lower bound is least.
            return 1e6 + float(ratios[SIGMA])
        return float(np.max(ratios))

    def push(box: _Box) -> None:
        heapq.heappush(heap, (-excess(box), next(counter), box))

    from tqdm import tqdm

    bar = tqdm(
        total=max_boxes if max_boxes < 10**6 else None,
        desc="certify",
        unit="box",
        delay=1.0,
        disable=not progress,
        leave=False,
    )
    push(evaluate([(low, high)])[0])
    bar.update(1)
    status, singular_pose = "certified", None
    while heap:
        if math.isinf(found[COND]):
            status, singular_pose = "singular", found_pose[COND]
            break
        # Up to BATCH boxes are split per round and their children evaluated together (the float
        # model's per-call cost is shared); every popped box is split or pushed back, never lost.
        batch, stop = [], None
        while heap and len(batch) < BATCH:
            _, _, box = heapq.heappop(heap)
            current = excess(box)
            if current <= gap:
                kept.append(box.bounds)
                continue
            if heap and -heap[0][0] > current:
                push(box)  # its priority went stale as better values were found
                continue
            out_of_time = max_seconds is not None and time.perf_counter() - started > max_seconds
            if boxes + 2 * len(batch) >= max_boxes or out_of_time:
                heapq.heappush(heap, (-current, next(counter), box))
                stop = ("budget", None)
                break
            active = np.flatnonzero(box.high > box.low)
            too_small = np.all((box.high - box.low)[active] <= MIN_RELATIVE_WIDTH * widths[active])
            if active.size == 0 or too_small:
                heapq.heappush(heap, (-current, next(counter), box))
                singular = math.isinf(box.bounds[COND])
                stop = ("singular", box.centre) if singular else ("budget", None)
                break
            batch.append(box)
        if stop is not None:
            for box in batch:
                push(box)
            status, singular_pose = stop
            break
        if not batch:
            continue
        children = [child for box in batch for child in (split or bisect_box)(box, widths)]
        for child in evaluate(children):
            push(child)
        bar.update(len(children))
    bar.close()
    if status != "singular":
        climb()

    leaves = kept + [entry[2].bounds for entry in heap]
    bound = np.max(np.vstack(leaves), axis=0)
    return _result(bound, found, found_pose, geometry, jacobian, clearance, gap, boxes, started, status, singular_pose)


def local_max_cond(values_at, start: np.ndarray, value: float, low: np.ndarray, high: np.ndarray, rounds: int = 40):
    """(pose, cond) after a compass search for a larger cond inside [low, high] from `start` (6,).

    values_at: offset -> the quantity rows at it (COND used). Steps start at an eighth of each
    active width and halve when no axis improves, down to 1e-6 of it."""
    active = np.flatnonzero(high > low)
    if active.size == 0:
        return start, value
    step = (high - low) / 8
    best, best_value = start.copy(), value
    for _ in range(rounds):
        improved = False
        for axis in active:
            for sign in (1.0, -1.0):
                trial = best.copy()
                trial[axis] = min(high[axis], max(low[axis], trial[axis] + sign * step[axis]))
                if trial[axis] == best[axis]:
                    continue
                candidate = values_at(trial)[COND]
                if candidate > best_value:
                    best, best_value, improved = trial, candidate, True
        if not improved:
            step = step / 2
            if np.all(step[active] < 1e-6 * (high - low)[active]):
                break
    return best, best_value


def bisect_box(box, widths: np.ndarray):
    """Two (low, high) halves of a box (any object with low, high, centre and weight (6,)) across
    the axis with the largest split weight, else the widest relative to `widths`; the split is
    at the box's centre pose when it lies inside."""
    active = np.flatnonzero(box.high > box.low)
    weight = box.weight[active]
    axis = (
        active[np.argmax(weight)]
        if np.any(weight > 0)
        else active[np.argmax((box.high - box.low)[active] / widths[active])]
    )
    middle = box.centre[axis]
    if not box.low[axis] < middle < box.high[axis]:
        middle = 0.5 * (box.low[axis] + box.high[axis])
    left_high, right_low = box.high.copy(), box.low.copy()
    left_high[axis], right_low[axis] = middle, middle
    return [(box.low, left_high), (right_low, box.high)]


def _result(bound, found, found_pose, geometry, jacobian, clearance, gap, boxes, started, status, singular_pose):
    scales = _scales(found, geometry)
    rows = [COND, SIGMA, *range(LEG_LOW, PLATFORM + 1)] + ([CLEARANCE] if clearance else [])
    with np.errstate(invalid="ignore"):
        gaps = (bound[rows] - found[rows]) / scales[rows]
    achieved = float(np.max(gaps))
    cond_upper = float(bound[COND]) if math.isfinite(bound[COND]) and status != "singular" else None
    cond_gap = None if cond_upper is None else float((cond_upper - found[COND]) / found[COND])
    leg_lower, leg_upper = -bound[LEG_LOW : LEG_LOW + 6], bound[LEG_HIGH : LEG_HIGH + 6]
    stroke = max(
        float((arb(float(hi)) / float(lo)).upper()) if lo > 0 else math.inf for lo, hi in zip(leg_lower, leg_upper)
    )
    name = f"cond({jacobian})"
    if status == "singular":
        where = ", ".join(f"{v:.6g}" for v in np.concatenate([singular_pose[:3], np.degrees(singular_pose[3:])]))
        message = f"not certified: a singular pose cannot be excluded near offset [{where}] (length, degrees)"
    elif cond_upper is None:
        message = f"not certified: the budget ended after {boxes} boxes, before sigma_min was bounded away from 0"
    elif status == "budget":
        message = f"budget reached after {boxes} boxes: {name} <= {cond_upper:.6g} proven, gap {achieved:.3g} > {gap:g}"
    else:
        message = f"certified: {name} <= {cond_upper:.6g} on the whole box (found {found[COND]:.6g}), gap <= {gap:g}"
    return CertifiedBounds(
        jacobian=jacobian,
        cond_upper=cond_upper,
        cond_lower=float(found[COND]),
        cond_lower_pose=found_pose[COND],
        sigma_min_lower=max(0.0, float(-bound[SIGMA])),
        sigma_min_upper=float(-found[SIGMA]),
        leg_length=np.stack([leg_lower, leg_upper], axis=1),
        leg_length_found=np.stack([-found[LEG_LOW : LEG_LOW + 6], found[LEG_HIGH : LEG_HIGH + 6]], axis=1),
        stroke_ratio_upper=stroke,
        base_angle_deg=(float(bound[BASE]), float(found[BASE])),
        platform_angle_deg=(float(bound[PLATFORM]), float(found[PLATFORM])),
        clearance_lower=max(0.0, float(-bound[CLEARANCE])) if clearance else None,
        clearance_found=float(-found[CLEARANCE]) if clearance else None,
        gap=gap,
        achieved_gap=achieved,
        cond_gap=cond_gap,
        boxes=boxes,
        seconds=time.perf_counter() - started,
        status=status,
        message=message,
        singular_pose=singular_pose,
    )


def certify_workspace(
    design,
    workspace: Workspace,
    three_points: ThreePoints = ThreePoints(),
    length: float | None = None,
    jacobian: str = "M",
    gap: float = 0.01,
    max_boxes: int = 50000,
    clearance: bool = False,
    progress: bool = False,
    max_seconds: float | None = None,
    backend: str = "auto",
) -> CertifiedBounds:
    """Proven bounds for a semi-regular design (5,) over the continuous box of `workspace`.

    length: L of J (None: the platform radius, used only with jacobian 'J'). See certify_box.
    """
    geometry = design_geometry(design, three_points, length)
    if jacobian == "J" and length is None:
        geometry = design_geometry(design, three_points, geometry.platform_radius)
    ranges = workspace.axis_ranges()
    return certify_box(
        geometry,
        ranges[:, 0],
        ranges[:, 1],
        gap,
        max_boxes,
        jacobian,
        clearance,
        progress,
        max_seconds=max_seconds,
        backend=backend,
    )
