"""A proven lower bound of the distance between two segments, and of the leg clearance over a box.

f(s, t) = |P + s d1 - Q - t d2|^2 is convex on [0, 1]^2, so for any (s0, t0) in the square
f >= f(s0, t0) + grad f(s0, t0) . ((s, t) - (s0, t0)), whose least value over the square is at a
corner, coordinate by coordinate. (s0, t0) from the float closed form makes the bound tight; the
bound itself is evaluated in ball arithmetic. Over a box, clearance_lower takes the centre's
distance minus how far each leg can move (first order in the box width); pair_lower_many the exact
quadratic in (s, t) about the centre's closest points and a centred form in the pose (second order
where the closest points are inside both legs, or one at a joint); clearance_lower_many both for
many boxes at once in numpy intervals.
"""

from __future__ import annotations

import numpy as np

from ..model.clearance import LEG_PAIRS, closest_parameters
from .arb import arb
from .float_intervals import Intervals, step_down

#: LEG_PAIRS as index arrays (first legs, second legs).
_PAIRS = tuple(np.array(index) for index in zip(*LEG_PAIRS))


def segment_distance_lower(p, d1, q, d2) -> float:
    """A float <= the least distance between the segments P + s d1 and Q + t d2, s, t in [0, 1].

    p, d1, q, d2: 3-lists of arb balls (every segment with endpoints in the balls is covered).
    """
    mid = [np.array([float(v.mid()) for v in vector]) for vector in (p, d1, q, d2)]
    s0, t0 = (float(x) for x in closest_parameters(mid[1], mid[3], mid[0] - mid[2]))
    s, t = arb(s0), arb(t0)
    w = [p[r] + s * d1[r] - q[r] - t * d2[r] for r in range(3)]
    value = w[0] * w[0] + w[1] * w[1] + w[2] * w[2]
    grad_s = 2 * (w[0] * d1[0] + w[1] * d1[1] + w[2] * d1[2])
    grad_t = -2 * (w[0] * d2[0] + w[1] * d2[1] + w[2] * d2[2])
    bound = value
    for grad, x0 in ((grad_s, s0), (grad_t, t0)):
        # min over x in [0, 1] of grad (x - x0): at x = 0 or x = 1.
        bound = bound + (grad * (-x0)).min(grad * (1 - x0))
    low = float(bound.lower())
    return 0.0 if low <= 0.0 else float(arb(low).sqrt().lower())


def clearance_lower(base, vectors, displacement, pairs=None) -> float:
    """A float <= the leg clearance at every pose of a box.

    base: 6 x 3 arb (joints A_i); vectors: 6 x 3 arb, the leg vectors at the box centre;
    displacement (6,): |v_i(p) - v_i(c)| <= displacement_i over the box. A point of leg i moves
    by at most displacement_i, so each pair's distance drops by at most the sum of its two.
    pairs: other floats <= each pair's distance over the box (LEG_PAIRS order), each pair keeping
    the larger (None: none).
    """
    least = np.inf
    for index, (i, j) in enumerate(LEG_PAIRS):
        distance = segment_distance_lower(base[i], vectors[i], base[j], vectors[j])
        bound = float((arb(distance) - arb(float(displacement[i])) - arb(float(displacement[j]))).lower())
        least = min(least, bound if pairs is None else max(bound, float(pairs[index])))
    return max(least, 0.0)


def pair_lower_second_order(base, platform, centre: Intervals, box: Intervals, moves: Intervals, reach) -> np.ndarray:
    """Floats (pairs,) <= each pair's distance (LEG_PAIRS) at every pose of one box: pair_lower_many
    of that box alone (centre, box (3, 6), moves (A, 3, 6), reach (A,))."""
    as_batch = [Intervals(v.lo[None], v.hi[None]) for v in (centre, box, moves)]
    return pair_lower_many(base, platform, *as_batch, np.asarray(reach, dtype=float)[None])[0]


def pair_lower_many(
    base, platform, centre: Intervals, box: Intervals, moves: Intervals, reach, closest=None
) -> np.ndarray:
    """Floats (B, pairs) <= each pair's distance (LEG_PAIRS) at every pose of each of B boxes, with an excess of
    second order in its width.

    base, platform (6, 3) floats (joints A_i, and B_i in the platform frame); centre, box: the leg
    vectors v_i (B, 3, 6) at each box's centre and over it; moves (B, A, 3, 6): dv_i/dp_k over the
    boxes; reach (B, A) >= |p_k - c_k|; closest: _closest(base, centre) if already computed.
    Returns (B, pairs).

    Per pair, with (s0, t0) the centre's float closest parameters, w(p) = A_i - A_j + s0 v_i - t0 v_j
    and Delta = (s - s0, t - t0), the squared distance is exactly quadratic in (s, t):
    f = |w|^2 + g . Delta + Delta^T Q Delta, g = 2 (w . v_i, -w . v_j), Q = [[|v_i|^2, -v_i . v_j],
    [-v_i . v_j, |v_j|^2]], so f >= |w|^2 - g^T Q^-1 g / 4 >= |w|^2 - |g|^2 / (4 lambda_min(Q))
    for every (s, t), and (Q positive semidefinite) f >= |w|^2 + min over the square of g . Delta,
    at its corners coordinate by coordinate. Over the box |w(p)|^2 >= |w(c)|^2 - sum_k
    |2 w . (s0 dv_i - t0 dv_j)|(P) |d_k| (mean value theorem), exact to first order; g = O(h) where
    the closest points are inside both legs, so the first form's last term is of second order there;
    where they are at a leg's end (a base joint, say) the second form is exact to first order. Where
    one is at an end and the other inside its leg (near-parallel legs from close joints), the
    squared distance minimised over the free parameter alone, |w|^2 - g_t^2 / (4 |v_j|^2) + c_s (s -
    s0) + (|v_i|^2 - (v_i . v_j)^2 / |v_j|^2) (s - s0)^2 with c_s = g_s + g_t v_i . v_j / |v_j|^2 (and
    the same with s free), is of second order there: g_t = O(h) and c_s keeps its sign. Each pair
    keeps the largest; the first needs lambda_min(Q) proven > 0 (legs not near parallel).
    Where s0 = t0 = 1, w = R (B_i - B_j) and |w|^2 = |B_i - B_j|^2 at every pose (R is a rotation)."""
    first, second = _PAIRS
    s0, t0 = _closest(base, centre) if closest is None else closest  # (B, pairs) each
    # the bounds hold for any (s0, t0) in the square: ends within 1e-9 taken exactly (for the rigid case)
    s0, t0 = (np.where(x > 1 - 1e-9, 1.0, np.where(x < 1e-9, 0.0, x)) for x in (s0, t0))
    offset = Intervals(base[first].T) - base[second].T  # (3, pairs)

    def w(vectors):
        return offset + vectors[:, :, first] * s0[:, None] - vectors[:, :, second] * t0[:, None]

    w_centre = w(centre)  # (B, 3, pairs)
    level = w_centre.square().sum(axis=1)
    moved = moves[..., first] * s0[:, None, None] - moves[..., second] * t0[:, None, None]  # (B, A, 3, pairs)
    # w over the box: its natural enclosure met with its centred form (the legs' common motion cancels there)
    reach = np.asarray(reach, dtype=float)
    spans = Intervals(-reach, reach)[:, :, None, None]
    w_box = w(box).intersect(w_centre + (moved * spans).sum(axis=1))
    slope = (w_box[:, None] * moved).sum(axis=2) * 2.0  # (B, A, pairs)
    drop = (Intervals(slope.magnitude()) * reach[:, :, None]).sum(axis=1)
    ends = (s0 == 1.0) & (t0 == 1.0)  # both at the platform: a rigid distance
    rigid = (Intervals(platform[first].T) - platform[second].T).square().sum(axis=0)  # (pairs,)
    level = Intervals(np.where(ends, rigid.lo, level.lo), np.where(ends, rigid.hi, level.hi))
    drop = Intervals(np.where(ends, 0.0, drop.lo), np.where(ends, 0.0, drop.hi))
    v_i, v_j = box[:, :, first], box[:, :, second]
    g_s, g_t = (w_box * v_i).sum(axis=1) * 2.0, -((w_box * v_j).sum(axis=1) * 2.0)
    g2 = g_s.square() + g_t.square()
    a, e, b = v_i.square().sum(axis=1), v_j.square().sum(axis=1), (v_i * v_j).sum(axis=1)
    lam = (a + e) * 0.5 - (((a - e) * 0.5).square() + b.square()).sqrt()
    positive = lam.lo > 0
    quad = Intervals(g2.hi) / Intervals(np.where(positive, lam.lo, 1.0)) * 0.25
    least = Intervals(level.lo) - Intervals(drop.hi)
    inside = np.where(positive, (least - Intervals(quad.hi)).lo, -np.inf)
    ends_s, ends_t = Intervals(-s0, 1.0 - s0), Intervals(-t0, 1.0 - t0)
    corners = (least + g_s * ends_s + g_t * ends_t).lo
    # one leg's parameter free: min over real t of f is |w|^2 - g_t^2 / (4 e) + c_s ds + (a - b^2 / e) ds^2,
    # c_s = g_s + g_t b / e, the last coefficient >= 0 (Cauchy-Schwarz); likewise with s free
    free_t = _one_free(least, g_t, e, g_s + g_t * b / e, ends_s)
    free_s = _one_free(least, g_s, a, g_t + g_s * b / a, ends_t)
    squared = np.fmax(np.fmax(inside, corners), np.fmax(free_t, free_s))
    return np.where(squared > 0, step_down(np.sqrt(np.maximum(squared, 0.0))), 0.0)


def centre_pair_lower(base, centre: Intervals, closest=None) -> np.ndarray:
    """Floats (B, pairs) <= each pair's distance at the leg vectors `centre` (B, 3, 6) (Intervals,
    a pose's): segment_distance_lower's convex bound about the float closest points, in numpy
    intervals; closest: _closest(base, centre) if already computed."""
    first, second = _PAIRS
    s0, t0 = _closest(base, centre) if closest is None else closest
    offset = Intervals(base[first].T) - base[second].T
    v_i, v_j = centre[:, :, first], centre[:, :, second]
    w = offset + v_i * s0[:, None] - v_j * t0[:, None]
    g_s, g_t = (w * v_i).sum(axis=1) * 2.0, -((w * v_j).sum(axis=1) * 2.0)
    squared = (w.square().sum(axis=1) + g_s * Intervals(-s0, 1.0 - s0) + g_t * Intervals(-t0, 1.0 - t0)).lo
    return np.where(squared > 0, step_down(np.sqrt(np.maximum(squared, 0.0))), 0.0)


def clearance_lower_many(base, platform, centre: Intervals, box: Intervals, moves, reach, displacement) -> np.ndarray:
    """Floats (B,) >= 0 below the leg clearance at every pose of each of B boxes (pair_lower_many's
    arguments; moves and reach None for points): per pair the larger of the centre's distance less
    both legs' displacement (B, 6) (first order) and the second-order bound, then the least pair."""
    first, second = _PAIRS
    displacement = np.asarray(displacement, dtype=float)
    closest = _closest(base, centre)
    at_centre = centre_pair_lower(base, centre, closest)
    pairs = (Intervals(at_centre) - displacement[:, first] - displacement[:, second]).lo
    if moves is not None:
        pairs = np.fmax(pairs, pair_lower_many(base, platform, centre, box, moves, reach, closest))
    return np.maximum(np.min(pairs, axis=1), 0.0)


def _closest(base, centre: Intervals) -> tuple[np.ndarray, np.ndarray]:
    """Float (s0, t0) (B, pairs) in [0, 1]^2: each pair's closest parameters at the midpoints of the
    leg vectors `centre` (B, 3, 6) (model/clearance.py's closed form; 0 where not finite)."""
    first, second = _PAIRS
    vectors = np.swapaxes(_mid(centre), 1, 2)  # (B, 6, 3)
    with np.errstate(invalid="ignore"):
        s0, t0 = closest_parameters(vectors[:, first], vectors[:, second], base[first] - base[second])
    return np.nan_to_num(s0), np.nan_to_num(t0)


def _one_free(least: Intervals, g_free: Intervals, q_free: Intervals, slope: Intervals, steps: Intervals) -> np.ndarray:
    """Floats <= |w|^2 - g_free^2 / (4 q_free) + min over the steps of slope * step, -inf where
    q_free (a leg's squared length) is not proven positive; second order where the free
    parameter's closest point is inside its leg (g_free = O(h)) and the other's slope keeps one
    sign over its steps (its closest point at an end)."""
    positive = q_free.lo > 0
    quad = Intervals(g_free.square().hi) / Intervals(np.where(positive, q_free.lo, 1.0)) * 0.25
    moved = slope * steps
    value = (least - Intervals(quad.hi) + Intervals(moved.lo)).lo
    return np.where(positive & ~np.isnan(value), value, -np.inf)  # nan: inf * 0 where a length reaches 0


def _mid(values: Intervals) -> np.ndarray:
    return 0.5 * values.lo + 0.5 * values.hi
