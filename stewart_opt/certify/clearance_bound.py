"""A proven lower bound of the distance between two segments, and of the leg clearance over a box.

f(s, t) = |P + s d1 - Q - t d2|^2 is convex on [0, 1]^2, so for any (s0, t0) in the square
f >= f(s0, t0) + grad f(s0, t0) . ((s, t) - (s0, t0)), whose least value over the square is at a
corner, coordinate by coordinate. (s0, t0) from the float closed form makes the bound tight; the
bound itself is evaluated in ball arithmetic.
"""

from __future__ import annotations

import itertools

import numpy as np

from .arb import arb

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


def clearance_lower(base, vectors, displacement) -> float:
    """A float <= the leg clearance at every pose of a box.

    base: 6 x 3 arb (joints A_i); vectors: 6 x 3 arb, the leg vectors at the box centre;
    displacement (6,): |v_i(p) - v_i(c)| <= displacement_i over the box. A point of leg i moves
    by at most displacement_i, so each pair's distance drops by at most the sum of its two.
    """
    least = np.inf
    for i, j in LEG_PAIRS:
        distance = segment_distance_lower(base[i], vectors[i], base[j], vectors[j])
        bound = float((arb(distance) - arb(float(displacement[i])) - arb(float(displacement[j]))).lower())
        least = min(least, bound)
    return max(least, 0.0)
