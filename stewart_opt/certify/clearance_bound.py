"""A proven lower bound of the distance between two segments, and of the leg clearance over a box.

f(s, t) = |P + s d1 - Q - t d2|^2 is convex on [0, 1]^2, so for any (s0, t0) in the square
f >= f(s0, t0) + grad f(s0, t0) . ((s, t) - (s0, t0)), whose least value over the square is at a
corner, coordinate by coordinate. (s0, t0) from the float closed form makes the bound tight; the
bound itself is evaluated in ball arithmetic. Over a box, clearance_lower takes the centre's
distance minus how far each leg can move (first order in the box width);
clearance_lower_second_order the exact quadratic in (s, t) about the centre's closest points and
a centred form in the pose (second order where the closest points are inside both legs).
"""

from __future__ import annotations

import itertools

import numpy as np

from .arb import arb
from .float_intervals import Intervals, step_down

LEG_PAIRS = tuple(itertools.combinations(range(6), 2))


def _closest_parameters(p, d1, q, d2) -> tuple[float, float]:
    """Float (s, t) in [0, 1]^2 near the closest points of P + s d1 and Q + t d2."""
    r = p - q
    a, e, b, c, f = d1 @ d1, d2 @ d2, d1 @ d2, d1 @ r, d2 @ r
    denominator = a * e - b * b
    s = 0.0 if denominator <= 1e-14 * a * e else min(max((b * f - c * e) / denominator, 0.0), 1.0)
    t = (b * s + f) / e if e > 0 else 0.0
    if not 0.0 <= t <= 1.0:
        t = min(max(t, 0.0), 1.0)
        s = min(max((b * t - c) / a, 0.0), 1.0) if a > 0 else 0.0
    return s, t


def segment_distance_lower(p, d1, q, d2) -> float:
    """A float <= the least distance between the segments P + s d1 and Q + t d2, s, t in [0, 1].

    p, d1, q, d2: 3-lists of arb balls (every segment with endpoints in the balls is covered).
    """
    mid = [np.array([float(v.mid()) for v in vector]) for vector in (p, d1, q, d2)]
    s0, t0 = _closest_parameters(*mid)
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
    """Floats (pairs,) <= each pair's distance (LEG_PAIRS) at every pose of a box, with an excess of
    second order in its width.

    base, platform (6, 3) floats (joints A_i, and B_i in the platform frame); centre, box: the leg
    vectors v_i (3, 6) at the box centre and over the box; moves (A, 3, 6): dv_i/dp_k over the box;
    reach (A,) >= |p_k - c_k|.

    Per pair, with (s0, t0) the centre's float closest parameters, w(p) = A_i - A_j + s0 v_i - t0 v_j
    and Delta = (s - s0, t - t0), the squared distance is exactly quadratic in (s, t):
    f = |w|^2 + g . Delta + Delta^T Q Delta, g = 2 (w . v_i, -w . v_j), Q = [[|v_i|^2, -v_i . v_j],
    [-v_i . v_j, |v_j|^2]], so f >= |w|^2 - g^T Q^-1 g / 4 >= |w|^2 - |g|^2 / (4 lambda_min(Q))
    for every (s, t), and (Q positive semidefinite) f >= |w|^2 + min over the square of g . Delta,
    at its corners coordinate by coordinate. Over the box |w(p)|^2 >= |w(c)|^2 - sum_k
    |2 w . (s0 dv_i - t0 dv_j)|(P) |d_k| (mean value theorem), exact to first order; g = O(h) where
    the closest points are inside both legs, so the first form's last term is of second order there;
    where they are at a leg's end (a base joint, say) the second form is exact to first order. Each
    pair keeps the larger; the first needs lambda_min(Q) proven > 0 (legs not near parallel).
    Where s0 = t0 = 1, w = R (B_i - B_j) and |w|^2 = |B_i - B_j|^2 at every pose (R is a rotation)."""
    first, second = (np.array(index) for index in zip(*LEG_PAIRS))
    s0, t0 = np.array(
        [_closest_parameters(base[i], _mid(centre[:, i]), base[j], _mid(centre[:, j])) for i, j in LEG_PAIRS]
    ).T
    # the bounds hold for any (s0, t0) in the square: ends within 1e-9 taken exactly (for the rigid case)
    s0, t0 = (np.where(x > 1 - 1e-9, 1.0, np.where(x < 1e-9, 0.0, x)) for x in (s0, t0))
    offset = Intervals(base[first].T) - base[second].T  # (3, pairs)

    def w(vectors):
        return offset + vectors[:, first] * s0 - vectors[:, second] * t0

    w_centre = w(centre)
    level = w_centre.square().sum(axis=0)
    moved = moves[:, :, first] * s0 - moves[:, :, second] * t0  # (A, 3, pairs)
    # w over the box: its natural enclosure met with its centred form (the legs' common motion cancels there)
    reach = np.asarray(reach, dtype=float)
    w_box = w(box).intersect(w_centre + (moved * Intervals(-reach, reach)[:, None, None]).sum(axis=0))
    slope = (w_box[None] * moved).sum(axis=1) * 2.0  # (A, pairs)
    drop = (Intervals(slope.magnitude()) * reach[:, None]).sum(axis=0)
    ends = (s0 == 1.0) & (t0 == 1.0)  # both at the platform: a rigid distance
    rigid = (Intervals(platform[first].T) - platform[second].T).square().sum(axis=0)
    level = Intervals(np.where(ends, rigid.lo, level.lo), np.where(ends, rigid.hi, level.hi))
    drop = Intervals(np.where(ends, 0.0, drop.lo), np.where(ends, 0.0, drop.hi))
    v_i, v_j = box[:, first], box[:, second]
    g_s, g_t = (w_box * v_i).sum(axis=0) * 2.0, -((w_box * v_j).sum(axis=0) * 2.0)
    g2 = g_s.square() + g_t.square()
    a, e, b = v_i.square().sum(axis=0), v_j.square().sum(axis=0), (v_i * v_j).sum(axis=0)
    lam = (a + e) * 0.5 - (((a - e) * 0.5).square() + b.square()).sqrt()
    positive = lam.lo > 0
    quad = Intervals(g2.hi) / Intervals(np.where(positive, lam.lo, 1.0)) * 0.25
    least = Intervals(level.lo) - Intervals(drop.hi)
    inside = np.where(positive, (least - Intervals(quad.hi)).lo, -np.inf)
    corners = (least + g_s * Intervals(-s0, 1.0 - s0) + g_t * Intervals(-t0, 1.0 - t0)).lo
    squared = np.maximum(inside, corners)
    return np.where(squared > 0, step_down(np.sqrt(np.maximum(squared, 0.0))), 0.0)


def _mid(values: Intervals) -> np.ndarray:
    return 0.5 * values.lo + 0.5 * values.hi
