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

import dataclasses
import heapq
import itertools
import math
import sys
import time

import numpy as np

from ..model.clearance import leg_clearance
from ..model.indices import SINGULAR_RTOL
from ..model.three_points import ThreePoints
from ..model.workspace import Workspace, sample_offsets, travel_segments
from . import arb as arb_support
from . import vertex_bound
from .arb import arb, interval
from .clearance_bound import clearance_lower, clearance_lower_many
from .float_intervals import Intervals, stack
from .float_model import FloatIntervalModel, ball_ends
from .interval_model import Geometry, IntervalModel, PointValues, design_geometry
from .result import CertifiedBounds
from .rounds import BATCH, active_groups
from .singular_bounds import box_vertex_bounds, extreme_bounds, midpoint_and_radius, vertex_inputs
from .singular_search import find_singular, relative_sigma_min

#: Quantity rows: 0 cond, 1 -sigma_min(M), 2..7 -leg length, 8..13 leg length, 14 base angle,
#: 15 platform angle (degrees), 16 -clearance.
COND, SIGMA, LEG_LOW, LEG_HIGH, BASE, PLATFORM, CLEARANCE = 0, 1, 2, 8, 14, 15, 16
QUANTITIES = 17
#: Sampled cond at or above this is a singular pose (as model.indices.SINGULAR_RTOL).
SINGULAR_COND = 1.0 / SINGULAR_RTOL
#: A box that cannot exclude sigma_min = 0 and is narrower than this (relative to the
#: workspace's widths) is not split further: a singular pose is there to this resolution.
MIN_RELATIVE_WIDTH = 1e-9
#: Interval models: numpy intervals (float_model.py) or arb (interval_model.py).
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


def _found(
    point: PointValues, jacobian: str, clearance: bool, base, centre=None, clearance_value=None
) -> tuple[np.ndarray, np.ndarray]:
    """Values at one pose (floats), in the quantity rows; and the float SVD's values of M.
    base: the base joints (6, 3) floats (the clearance, by model/clearance.py's exact segment
    distance, unless clearance_value gives it); centre: (midpoint_and_radius(point.M), numpy's SVD
    of that midpoint) if already computed."""
    # a pose where M is not finite (a leg of zero length) counts as singular: its SVD is taken of zeros
    sigma = _svd(midpoint_and_radius(point.M)[0])[1] if centre is None else centre[1][1]
    values = np.full(QUANTITIES, -np.inf)
    if jacobian == "J":
        sigma_J = _svd(midpoint_and_radius(point.J)[0])[1]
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
        if clearance_value is None:
            clearance_value = leg_clearance(base, base + _float_vectors(point.vectors).T)
        values[CLEARANCE] = -float(clearance_value)
    return values, sigma


def _float_vectors(vectors) -> np.ndarray:
    """The leg vectors (3, 6) as floats (midpoints) from Intervals (3, 6) or 6 x 3 arb balls."""
    if isinstance(vectors, Intervals):
        return _mids(vectors)
    return np.array([[float(v.mid()) for v in row] for row in vectors]).T


def _clearance_many(boxes, geometry: Geometry) -> np.ndarray:
    """Lower bounds (B,) of the leg clearance over boxes (the float model's BoxArrays, one set of
    active axes): clearance_bound.clearance_lower_many, first and second order, all boxes at once."""
    centre = stack([box.centre.vectors for box in boxes])
    displacement = np.array([box.displacement for box in boxes])
    if boxes[0].moves is None or not boxes[0].deviations:
        return clearance_lower_many(geometry.base, geometry.platform, centre, None, None, None, displacement)
    reach = np.abs(ball_ends([box.deviations for box in boxes])).max(axis=2)
    vectors, moves = stack([box.vectors for box in boxes]), stack([box.moves for box in boxes])
    return clearance_lower_many(geometry.base, geometry.platform, centre, vectors, moves, reach, displacement)


def _bounds(box, jacobian: str, clearance, base, centre=None, vertex=None, vertex_J=None):
    """Upper bounds (QUANTITIES,) over a box (BoxValues), in the quantity rows; centre and vertex as in
    extreme_bounds (of M), vertex_J: J's vertex bounds likewise; clearance: False (not bounded),
    True (the first-order bound in arb, for the arb model) or a float below the box's clearance."""
    bounds = np.full(QUANTITIES, -np.inf)
    _, sigma_min, cond, _ = extreme_bounds(box.M, box.centre.M, box.dM, box.deviations, centre, vertex)
    bounds[SIGMA] = -sigma_min
    if jacobian == "J":
        _, _, cond, _ = extreme_bounds(box.J, box.centre.J, box.dJ, box.deviations, vertex=vertex_J)
    bounds[COND] = cond
    leg_low, leg_high = _ends(box.legs)
    bounds[LEG_LOW : LEG_LOW + 6] = -leg_low
    bounds[LEG_HIGH : LEG_HIGH + 6] = leg_high
    bounds[BASE] = _angle_upper(box.cos_base)
    bounds[PLATFORM] = _angle_upper(box.cos_platform)
    if clearance is True:
        bounds[CLEARANCE] = -clearance_lower(base, _arb_vectors(box.centre.vectors), box.displacement)
    elif clearance is not False:
        bounds[CLEARANCE] = -clearance
    bounds[np.isnan(bounds)] = np.inf  # an enclosure that is not finite (a leg reaching zero length) bounds nothing
    return bounds


def _vertex_bounds(boxes, mid_radii, matrix: str = "M", target: tuple | None = None) -> list:
    """Per box (BoxValues) its vertex bounds of M (matrix 'M') or J ('J') (sigma_max, sigma_min,
    cond), computed for all boxes in one batch (vertex_bound.py), or None each when there is
    nothing to batch; mid_radii: midpoint_and_radius of each box's centre matrix; target: the
    (cond, sigma_min) within which a box is set aside (None: every bound as sharp as it goes)."""
    if not vertex_bound.USE_VERTEX_BOUNDS or not boxes or not boxes[0].deviations:
        return [None] * len(boxes)
    derivative, taylor = ("dM", "taylor") if matrix == "M" else ("dJ", "taylor_J")
    return box_vertex_bounds(
        [
            vertex_inputs(getattr(box.centre, matrix), getattr(box, derivative), box.deviations, mr)
            for box, mr in zip(boxes, mid_radii)
        ],
        [getattr(box, taylor, None) for box in boxes],
        None if target is None else tuple(np.full(len(boxes), value) for value in target),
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


def _vertices(low: np.ndarray, high: np.ndarray) -> np.ndarray:
    """The vertices (2^k, 6) of the box [low, high] (6,), k its active axes."""
    return np.array(list(itertools.product(*[sorted({lo, hi}) for lo, hi in zip(low, high)])), dtype=float)


def certify_box(geometry: Geometry, low, high, gap: float = 0.01, max_boxes: int = 50000, *args, **kwargs):
    """Proven bounds over the box of offsets low <= p <= high (6,) (length, radians); see certify_boxes."""
    return certify_boxes(geometry, [(low, high)], gap, max_boxes, *args, **kwargs)


def certify_boxes(
    geometry: Geometry,
    roots,
    gap: float = 0.01,
    max_boxes: int = 50000,
    jacobian: str = "M",
    clearance: bool = False,
    progress: bool = False,
    split=None,
    max_seconds: float | None = None,
    backend: str = "auto",
    stop=None,
    covers: str = "over the box",
) -> CertifiedBounds:
    """Proven bounds over the union of boxes of offsets `roots`, [(low (6,), high (6,)), ...] (length,
    radians); a box with low = high is one pose (a task pose), bounded exactly there.

    gap: target relative gap between each bound and the best value found (> 0); max_boxes:
    the budget of sub-boxes evaluated; jacobian: 'M' or 'J' for the condition number (J needs
    geometry.length); clearance: also bound the leg clearance (linear convergence, costly);
    progress: a tqdm bar on stderr (a terminal only) for runs over a second; max_seconds: a time budget (None:
    none), which ends the run like the box budget. split: a function (box) -> children,
    for tests only (None: bisection). backend: the interval model, 'float' or 'auto' (numpy
    intervals, M and J) or 'arb' (python-flint balls); the bounds are rigorous
    either way and nearly equal (the float model rounds each operation outward by a few ulps).
    stop: a function () -> bool asked every round (True: end now, status "interrupted", the bounds
    still proven over every box); covers: what the roots are, in the messages ("over the box",
    "at the 3 task poses"). Where a box's bound cannot exclude sigma_min = 0, a local search
    (singular_search.py) looks inside it for a singular pose: at the roots, then each time the
    boxes evaluated double, and at a box too narrow to split.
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
    if not roots:
        raise ValueError("no box to certify: the workspace has neither ranges nor task poses")
    started = time.perf_counter()
    roots = [(np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)) for lo, hi in roots]
    spans = np.max([hi - lo for lo, hi in roots], axis=0)
    widths = np.where(spans > 0, spans, 1.0)
    searcher = FloatIntervalModel(geometry)  # float M for the singular search, whatever the backend
    model = IntervalModel(geometry) if backend == "arb" else searcher
    base = [[arb(float(v)) for v in row] for row in geometry.base]

    found = np.full(QUANTITIES, -np.inf)
    found_pose = np.zeros((QUANTITIES, 6))

    def record(values, offset):
        better = values > found
        found[better] = values[better]
        found_pose[better] = offset

    def look_for_singular(low, high, centre) -> None:
        # a found singular pose (checked by numpy's SVD) makes found[COND] inf: the loop then ends
        vertices = _vertices(low, high)
        best = vertices[np.argmin(relative_sigma_min(searcher.matrices(vertices)))]
        pose = find_singular(searcher.matrices, low, high, np.array([best, centre]))
        if pose is not None:
            record(_found(model.at(pose), jacobian, clearance, geometry.base)[0], pose)
            if not math.isinf(found[COND]):  # the float M said singular, the enclosure's midpoint not quite
                found[COND], found_pose[COND] = math.inf, pose

    for low, high in roots:
        for vertex in _vertices(low, high):
            record(_found(model.at(vertex), jacobian, clearance, geometry.base)[0], vertex)

    def climb():
        # A bounded compass search from the worst pose found: the found value is a pose's value,
        # so climbing only makes it a sharper lower bound of the worst case (never unsafe).
        if not math.isfinite(found[COND]):
            return
        start, value = found_pose[COND].copy(), found[COND]
        inside = [(lo, hi) for lo, hi in roots if np.all(lo <= start) and np.all(start <= hi)]
        if not inside:
            return

        def values_at(offset):
            return _found(model.at(offset), jacobian, clearance, geometry.base)[0]

        best, best_value = local_max_cond(values_at, start, value, *inside[0])
        if best_value > value:
            record(_found(model.at(best), jacobian, clearance, geometry.base)[0], best)

    climb()
    counter = itertools.count()
    heap: list = []
    kept: list[np.ndarray] = []
    narrow: list[_Box] = []  # boxes too narrow to split, their bounds kept
    boxes = 0

    def evaluate(children) -> list[_Box]:
        """The _Box of each (low, high) child; the float model takes those of one set of active axes in one call."""
        nonlocal boxes
        boxes += len(children)
        with np.errstate(invalid="ignore"):  # inf * 0 where a leg reaches zero length: nan, bounded as inf
            return _evaluate(children)

    def _evaluate(children) -> list[_Box]:
        out: list = [None] * len(children)
        for indices, lows, highs in active_groups(children):  # the batched bounds take one set of active axes
            if isinstance(model, FloatIntervalModel):
                all_values = model.over_many(lows, highs)
            else:
                all_values = [model.over(lo, hi) for lo, hi in zip(lows, highs)]
            mid_radii = [midpoint_and_radius(values.centre.M) for values in all_values]
            # the values within the gap of the best found: what sets a box aside (the bounds' sharpest
            # eigenvalue steps are spent where they can reach them)
            scales = _scales(found, geometry)
            cond_target, sigma_target = found[COND] + gap * scales[COND], -(found[SIGMA] + gap * scales[SIGMA])
            targets = (cond_target, sigma_target) if jacobian == "M" else (math.inf, sigma_target)
            vertices = _vertex_bounds(all_values, mid_radii, target=targets)
            vertices_J = [None] * len(indices)
            if jacobian == "J":
                mid_radii_J = [midpoint_and_radius(v.centre.J) for v in all_values]
                vertices_J = _vertex_bounds(all_values, mid_radii_J, "J", target=(cond_target, -math.inf))
            svds = _svds([mid_radius[0] for mid_radius in mid_radii])
            clearances, at_centres = [clearance] * len(indices), [None] * len(indices)
            if clearance and isinstance(model, FloatIntervalModel):
                clearances = _clearance_many(all_values, geometry)
                vectors = np.stack([_float_vectors(values.centre.vectors) for values in all_values])
                at_centres = leg_clearance(geometry.base, geometry.base + np.swapaxes(vectors, 1, 2))
            for i, lo, hi, values, mid_radius, vertex, vertex_J, svd, box_clearance, at_centre in zip(
                indices, lows, highs, all_values, mid_radii, vertices, vertices_J, svds, clearances, at_centres
            ):
                centre = (mid_radius, svd)  # shared by the value found and the bounds
                found_here = _found(values.centre, jacobian, clearance, geometry.base, centre, at_centre)[0]
                record(found_here, values.centre_offset)
                bounds = _bounds(values, jacobian, box_clearance, base, centre, vertex, vertex_J)
                out[i] = _Box(lo, hi, bounds, values.split_weight, values.centre_offset)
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
        # only on a terminal: redirected, a bar's carriage returns pile up as text in the log
        disable=not (progress and sys.stderr.isatty()),
        leave=False,
    )

    def split_all(boxes) -> None:
        """Split each box and push the children, evaluated in one call."""
        children = [child for box in boxes for child in (split or bisect_box)(box, widths)]
        for child in evaluate(children):
            push(child)
        bar.update(len(children))

    for root in evaluate(roots):
        push(root)
        if math.isinf(root.bounds[COND]) and not math.isinf(found[COND]):
            look_for_singular(root.low, root.high, root.centre)
    bar.update(len(roots))
    next_search = 2 * boxes + 16
    status, singular_pose = "certified", None
    while heap:
        if math.isinf(found[COND]):
            status, singular_pose = "singular", found_pose[COND]
            break
        if stop is not None and stop():
            status = "interrupted"
            break
        # Up to BATCH boxes are split per round and their children evaluated together (the float
        # model's per-call cost is shared); every popped box is split, set aside or pushed back, never lost.
        batch, end, split_at_end = [], None, False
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
            if boxes + 2 * (len(batch) + 1) > max_boxes or out_of_time:
                heapq.heappush(heap, (-current, next(counter), box))
                end = ("budget", None)
                split_at_end = not out_of_time  # the boxes popped within the budget are still split
                break
            singular_bound = math.isinf(box.bounds[COND])
            active = np.flatnonzero(box.high > box.low)
            too_small = np.all((box.high - box.low)[active] <= MIN_RELATIVE_WIDTH * widths[active])
            if singular_bound and (boxes >= next_search or active.size == 0 or too_small):
                next_search = 2 * boxes
                look_for_singular(box.low, box.high, box.centre)
                if math.isinf(found[COND]):
                    heapq.heappush(heap, (-current, next(counter), box))
                    break
            if active.size == 0 or too_small:
                if singular_bound:
                    heapq.heappush(heap, (-current, next(counter), box))
                    end = ("singular", box.centre)  # sigma_min = 0 not excluded, to this resolution
                    break
                narrow.append(box)  # bounded as far as splitting goes: its bounds stay in the result
                continue
            batch.append(box)
        if split_at_end:
            split_all(batch)
        elif end is not None or math.isinf(found[COND]):
            for box in batch:
                push(box)
        if end is not None:
            status, singular_pose = end
            break
        if not math.isinf(found[COND]) and batch:
            split_all(batch)
    bar.close()
    if math.isinf(found[COND]) and status != "singular":
        status, singular_pose = "singular", found_pose[COND]
    if status == "certified" and any(excess(box) > gap for box in narrow):
        status = "width"
    if status not in ("singular", "interrupted"):
        climb()

    leaves = kept + [box.bounds for box in narrow] + [entry[2].bounds for entry in heap]
    bound = np.max(np.vstack(leaves), axis=0)
    singular_found = status == "singular" and math.isinf(found[COND])
    return _result(
        bound, found, found_pose, geometry, jacobian, clearance, gap, boxes, started, status, singular_pose,
        singular_found, covers, searcher,
    )  # fmt: skip


def _svds(matrices: list) -> list:
    """_svd of each float matrix, the finite ones in one batched call."""
    stack = np.array(matrices)
    finite = np.all(np.isfinite(stack), axis=(1, 2))
    if not finite.all():
        return [_svd(matrix) for matrix in matrices]
    U, S, Vt = np.linalg.svd(stack)
    return [(U[b], S[b], Vt[b]) for b in range(len(matrices))]


def _svd(matrix: np.ndarray):
    """numpy's SVD of a float matrix; of zeros where it is not finite (M undefined at a leg of zero length)."""
    if not np.all(np.isfinite(matrix)):
        return np.linalg.svd(np.zeros_like(matrix))
    return np.linalg.svd(matrix)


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


def _offset_text(offset) -> str:
    """An offset (6,) as "[x, y, z, roll, pitch, yaw]" (length, degrees)."""
    return "[" + ", ".join(f"{v:.6g}" for v in np.concatenate([offset[:3], np.degrees(offset[3:])])) + "]"


def _message(jacobian, status, pose, singular_found, covers, boxes, cond_upper, worst, achieved, gap, searcher) -> str:
    """The one line saying what a certification proved, and over what (covers)."""
    name = f"cond({jacobian})"
    if status == "singular" and singular_found:
        matrix = searcher.matrices(pose)[0]
        if not np.all(np.isfinite(matrix)):
            what = "a leg has zero length there, M is undefined"
        else:
            what = f"sigma_min/sigma_max = {relative_sigma_min(matrix[None])[0]:.3g} by SVD"
        return (
            f"not certified {covers}: a singular pose cannot be excluded: one lies at offset "
            f"{_offset_text(pose)} (length, degrees; {what})"
        )
    if status == "singular":
        return (
            f"not certified {covers}: a singular pose cannot be excluded near offset {_offset_text(pose)} "
            f"(length, degrees; boxes narrower than {MIN_RELATIVE_WIDTH:g} of the workspace do not exclude it)"
        )
    ended = {"budget": "budget reached", "interrupted": "interrupted", "width": "the boxes reached their least width"}
    if cond_upper is None:
        return (
            f"not certified {covers}: {ended.get(status, status)} after {boxes} boxes, "
            "before sigma_min was bounded away from 0"
        )
    if status == "certified":
        return f"certified {covers}: {name} <= {cond_upper:.6g} (found {worst:.6g}), gap <= {gap:g}"
    if status == "width":
        return (
            f"not to the gap {covers}: boxes narrower than {MIN_RELATIVE_WIDTH:g} of the workspace keep the gap "
            f"at {achieved:.3g} > {gap:g}; {name} <= {cond_upper:.6g} proven (found {worst:.6g})"
        )
    head = f"{ended[status]} after {boxes} boxes {covers}"
    return f"{head}: {name} <= {cond_upper:.6g} proven, gap {achieved:.3g} > {gap:g}"


def _result(
    bound, found, found_pose, geometry, jacobian, clearance, gap, boxes, started, status, singular_pose,
    singular_found, covers, searcher,
):  # fmt: skip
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
    message = _message(
        jacobian, status, singular_pose, singular_found, covers, boxes, cond_upper, found[COND], achieved, gap, searcher
    )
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
        singular_found=singular_found,
        covers=covers,
    )


def workspace_roots(workspace: Workspace) -> tuple[list, str]:
    """What a workspace asks to certify: ([(low (6,), high (6,)), ...], its description).

    The box of its ranges, unless its samples are task poses or it has travel, and it has no
    ranges (then the box would be the neutral pose alone, which it does not ask for); each task
    pose as a box of zero width (offsets, radians), the scale applied as in its samples; each
    travel segment as a box of one non-zero axis. Rotations about the platform centre only: a
    pivot elsewhere (a box of its offsets is not a box of the centre's) is a ValueError."""
    if any(workspace.pivot):
        raise ValueError(f"certification covers rotations about the platform centre only, got pivot {workspace.pivot}")
    roots, parts = [], []
    poses = workspace.samples != "corners" and "poses" in workspace.samples
    if workspace.has_box():
        ranges = workspace.axis_ranges()
        roots.append((ranges[:, 0], ranges[:, 1]))
        parts.append("over the box")
    if poses:
        offsets = np.unique(sample_offsets(dataclasses.replace(workspace, travel={})), axis=0)
        roots += [(offset, offset.copy()) for offset in offsets]
        parts.append(f"at the {len(offsets)} task pose" + ("s" if len(offsets) > 1 else ""))
    segments = travel_segments(workspace)
    if segments:
        roots += segments
        parts.append(f"along the {len(segments)} travel segment" + ("s" if len(segments) > 1 else ""))
    return roots, " and ".join(parts)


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
    stop=None,
) -> CertifiedBounds:
    """Proven bounds for a semi-regular design (5,) over what `workspace` asks for: the continuous
    box of its ranges and its task poses (workspace_roots).

    length: L of J (None: the platform radius, used only with jacobian 'J'). See certify_boxes.
    """
    geometry = design_geometry(design, three_points, length)
    if jacobian == "J" and length is None:
        geometry = design_geometry(design, three_points, geometry.platform_radius)
    roots, covers = workspace_roots(workspace)
    return certify_boxes(
        geometry,
        roots,
        gap,
        max_boxes,
        jacobian,
        clearance,
        progress,
        max_seconds=max_seconds,
        backend=backend,
        stop=stop,
        covers=covers,
    )
