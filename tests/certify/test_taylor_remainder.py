"""The Taylor form of the vertex bounds' remainder (vertex_bound.linear_part with `taylor`).

References are independent of the code under test: M(p) from the numpy model of tests/reference.py
at random poses and the box's vertices, numpy's SVD, and scipy's bounded local maximisation of
cond (test_vertex_bound._sampled). A bound below a reference value is a bug; so is a mutation
(the second-order term dropped) that passes.
"""

import itertools
import math

import numpy as np
import reference
from test_vertex_bound import _sampled  # the reference extremes: 1500 poses and local maxima

from stewart_opt.certify import vertex_bound
from stewart_opt.certify.float_model import FloatIntervalModel
from stewart_opt.certify.interval_model import design_geometry
from stewart_opt.certify.singular_bounds import vertex_inputs

DEG = math.pi / 180
#: The worst_condition_number optimum of configs/workspace_demo.yaml, rounded.
OPTIMUM = [3.1701, 0.2, 1.6234, 0.2, 2.0016]
CORNER = np.array([-0.2, 0.2, 0.2, 10 * DEG, 10 * DEG, -10 * DEG])  # the six-axis box's worst corner
INWARD = -np.sign(CORNER)
SPAN = np.array([0.4, 0.4, 0.4, 20 * DEG, 20 * DEG, 20 * DEG])


def _corner_box(fraction):
    far = CORNER + INWARD * SPAN * fraction
    return np.minimum(CORNER, far), np.maximum(CORNER, far)


#: (design, low, high): corner boxes of 1/4, 1/8 and 1/16 of the six-axis box, a box at the neutral
#: pose (doubled sigma_min), an off-centre one, and a box of another design over fewer axes.
CASES = [
    (OPTIMUM, *_corner_box(0.25)),
    (OPTIMUM, *_corner_box(0.125)),
    (OPTIMUM, *_corner_box(0.0625)),
    (
        OPTIMUM,
        [-0.05, -0.05, -0.05, -2.5 * DEG, -2.5 * DEG, -2.5 * DEG],
        [0.05, 0.05, 0.05, 2.5 * DEG, 2.5 * DEG, 2.5 * DEG],
    ),
    (OPTIMUM, [-0.1, 0.0, 0.0, 0.0, -5 * DEG, 0.0], [0.0, 0.1, 0.1, 10 * DEG, 5 * DEG, 5 * DEG]),
    ([2.2, 0.4, 1.5, 0.3, 1.3], [0, 0, 0, 0, 2 * DEG, -5 * DEG], [0, 0, 0, 0, 6 * DEG, 5 * DEG]),
]


def _M(design, offset) -> np.ndarray:
    base, platform = reference.joints(design)
    pose = np.asarray(offset, dtype=float) + [0, 0, design[4], 0, 0, 0]
    return reference.pose_M(base, platform, platform[[0, 2, 4], :2], pose)


def _box(design, low, high):
    box = FloatIntervalModel(design_geometry(design)).over_many(np.array([low]), np.array([high]))[0]
    assert box.taylor is not None
    return box, vertex_inputs(box.centre.M, box.dM, box.deviations)


def _poses(low, high, count, seed):
    low, high = np.asarray(low, float), np.asarray(high, float)
    vertices = np.array(list(itertools.product(*[sorted({a, b}) for a, b in zip(low, high)])))
    return np.vstack([vertices, np.random.default_rng(seed).uniform(low, high, size=(count, 6))])


def _misfit(design, low, high, taylor) -> float:
    """The largest ||M(p) - M0 - L(p - c)||_2 over the vertices and sampled poses, over rho."""
    box, (M0, centre_radius, d_mid, d_rad, ends) = _box(design, low, high)
    G, rho = vertex_bound.linear_part(centre_radius[None], d_mid[None], d_rad[None], ends[None], taylor(box))
    active = np.flatnonzero(np.array(high) > np.array(low))
    worst = 0.0
    for p in _poses(low, high, 300, 2):
        linear = M0 + np.tensordot(p[active] - box.centre_offset[active], G[0], axes=1)
        worst = max(worst, np.linalg.norm(_M(design, p) - linear, 2))
    return worst / rho[0]


def _batched(box):
    return tuple(part[None] for part in box.taylor)


def test_the_taylor_remainder_covers_the_linearisation_error():
    assert max(_misfit(*case, _batched) for case in CASES) <= 1.0


def test_dropping_the_second_order_term_is_caught():
    def without_hessian(box):
        g_mid, g_rad, h_mag = _batched(box)
        return g_mid, g_rad, np.zeros_like(h_mag)

    assert max(_misfit(*case, without_hessian) for case in CASES[:3]) > 1.0


def test_the_taylor_form_halves_the_remainder_on_small_boxes():
    """On the corner boxes of 1/8 and 1/16 the remainder is at most 0.6 of the mean value form's
    (its second-order part is half of it where the centred dM is the tighter enclosure)."""
    for design, low, high in CASES[1:3]:
        box, (M0, centre_radius, d_mid, d_rad, ends) = _box(design, low, high)
        args = (centre_radius[None], d_mid[None], d_rad[None], ends[None])
        _, plain = vertex_bound.linear_part(*args)
        _, taylor = vertex_bound.linear_part(*args, _batched(box))
        assert taylor[0] <= 0.6 * plain[0], (taylor, plain)


def test_vertex_bounds_with_the_taylor_form_hold_and_are_sharper():
    for design, low, high in CASES:
        box, arrays = _box(design, low, high)
        plain = [float(v[0]) for v in vertex_bound.vertex_bounds(*(a[None] for a in arrays))]
        sharp = [float(v[0]) for v in vertex_bound.vertex_bounds(*(a[None] for a in arrays), taylor=_batched(box))]
        worst = _sampled(design, low, high)
        assert sharp[0] >= worst["sigma_max"] and sharp[1] <= worst["sigma_min"] and sharp[2] >= worst["cond"]
        assert sharp[2] <= plain[2] * (1 + 1e-12)
