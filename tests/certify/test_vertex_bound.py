"""Vertex bounds of sigma_max, sigma_min and cond(M) over a box (certify/vertex_bound.py).

References are independent of the code under test: the numpy model of tests/reference.py for
M(p) at random poses and the box's vertices, numpy's SVD, scipy's bounded local maximisation of
cond from the worst samples, and mpmath's 50-digit eigenvalues for the closed form's rounding.
A bound below a reference value is a bug; so is a mutation (the remainder dropped, a vertex
dropped, the coupling term of the block bound dropped, the rounding margin dropped) that passes.
"""

import math

import mpmath
import numpy as np
import pytest
import reference

from stewart_opt.certify import vertex_bound
from stewart_opt.certify.float_model import FloatIntervalModel
from stewart_opt.certify.interval_model import design_geometry
from stewart_opt.certify.singular_bounds import vertex_inputs

DEG = math.pi / 180
#: The worst_condition_number optimum of configs/workspace_demo.yaml (docs/bench_certify.json), rounded.
OPTIMUM = [3.170088, 0.2, 1.623369, 0.2, 2.001581]
#: (design, low, high): six-axis boxes at the neutral pose (doubled sigma_min), at a corner of the
#: +-0.2 / +-10 deg box, a wide one, and boxes of other designs over fewer axes.
CASES = [
    (
        OPTIMUM,
        [-0.05, -0.05, -0.05, -2.5 * DEG, -2.5 * DEG, -2.5 * DEG],
        [0.05, 0.05, 0.05, 2.5 * DEG, 2.5 * DEG, 2.5 * DEG],
    ),
    (OPTIMUM, [-0.2, -0.2, 0.15, -10 * DEG, 7.5 * DEG, 7.5 * DEG], [-0.15, -0.15, 0.2, -7.5 * DEG, 10 * DEG, 10 * DEG]),
    (OPTIMUM, [-0.1, 0.0, 0.0, 0.0, -5 * DEG, 0.0], [0.0, 0.1, 0.1, 10 * DEG, 5 * DEG, 5 * DEG]),
    ([2.2, 0.4, 1.5, 0.3, 1.3], [0, 0, 0, 0, 2 * DEG, -5 * DEG], [0, 0, 0, 0, 6 * DEG, 5 * DEG]),
    ([2.0, 0.7321, 1.7321, 0.0, 1.0], [-0.1, 0, 0, -5 * DEG, 0, 0], [0.1, 0, 0, 5 * DEG, 0, 0]),
]


def _sigma(design, offset) -> np.ndarray:
    return reference.pose_singular_values(design, offset)


def _sampled(design, low, high, count=1500, seed=11) -> dict:
    return reference.sampled_M_extremes(design, low, high, count, seed)


def _bounds(cases) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """vertex_bounds of each (design, low, high), one box each (the float interval model's enclosures)."""
    out = []
    for design, low, high in cases:
        box = FloatIntervalModel(design_geometry(design)).over_many(np.array([low]), np.array([high]))[0]
        arrays = vertex_inputs(box.centre.M, box.dM, box.deviations)
        out.append([float(v[0]) for v in vertex_bound.vertex_bounds(*(a[None] for a in arrays))])
    return tuple(np.array(column) for column in zip(*out))


@pytest.fixture(scope="module")
def sampled():
    return [_sampled(*case) for case in CASES]


def test_bounds_hold_at_sampled_poses_and_local_maxima(sampled):
    sigma_max, sigma_min, cond = _bounds(CASES)
    assert np.all(np.isfinite(cond)) and np.all(sigma_min > 0)
    for index, reference_values in enumerate(sampled):
        assert sigma_max[index] >= reference_values["sigma_max"], index
        assert sigma_min[index] <= reference_values["sigma_min"], index
        assert cond[index] >= reference_values["cond"], index
    # and they are sharp: within 25 % of the sampled cond on these boxes (Weyl's bound is not finite on the wide one)
    assert np.all(cond <= 1.25 * np.array([r["cond"] for r in sampled]))


def test_the_excess_is_second_order_in_the_box_width():
    """Boxes about a corner pose of the six-axis box, halved twice: the excess of the cond bound
    over the sampled worst falls by about 4 per halving (first-order bounds: 2)."""
    corner = np.array([-0.2, -0.2, 0.2, -10 * DEG, 10 * DEG, 10 * DEG])
    span = np.array([0.1, 0.1, 0.1, 5 * DEG, 5 * DEG, 5 * DEG])
    inward = np.array([1, 1, -1, 1, -1, -1])
    excess = []
    for fraction in (1.0, 0.5, 0.25):
        far = corner + inward * span * fraction
        low, high = np.minimum(corner, far), np.maximum(corner, far)
        _, _, cond = _bounds([(OPTIMUM, low, high)])
        worst = _sampled(OPTIMUM, low, high, count=300)["cond"]
        assert cond[0] >= worst
        excess.append(cond[0] / worst - 1)
    assert excess[1] < 0.35 * excess[0] and excess[2] < 0.35 * excess[1], excess


def _vertex_claims(cases):
    """Per case: (top, bottom, poses): vertex_values at each vertex and the vertex's pose in the box."""
    out = []
    for design, low, high in cases:
        box = FloatIntervalModel(design_geometry(design)).over_many(np.array([low]), np.array([high]))[0]
        arrays = vertex_inputs(box.centre.M, box.dM, box.deviations)
        top, bottom = vertex_bound.vertex_values(*(a[None] for a in arrays))
        active = np.flatnonzero(np.array(high) > np.array(low))
        poses = np.repeat(box.centre_offset[None], top.shape[1], axis=0)
        poses[:, active] = box.centre_offset[active] + vertex_bound.vertices_of(arrays[4][None])[0]
        out.append((top[0], bottom[0], np.clip(poses, low, high)))
    return out


def _broken_claims(cases) -> int:
    """How many vertex claims (sigma_max <= top, sigma_min >= bottom at the vertex's pose) fail."""
    broken = 0
    for (design, _, _), (top, bottom, poses) in zip(cases, _vertex_claims(cases)):
        sigma = np.array([_sigma(design, p) for p in poses])
        broken += int(np.sum(sigma[:, 0] > top * (1 + 1e-12)) + np.sum(sigma[:, -1] < bottom * (1 - 1e-12)))
    return broken


def test_each_vertex_claim_holds_at_its_pose():
    assert _broken_claims(CASES) == 0


def _remainder_misfit(cases) -> list[float]:
    """Per case: the largest ||M(p) - M0 - L(p - c)||_2 over sampled poses, over the remainder rho."""
    out = []
    for design, low, high in cases:
        box = FloatIntervalModel(design_geometry(design)).over_many(np.array([low]), np.array([high]))[0]
        M0, centre_radius, d_mid, d_rad, ends = vertex_inputs(box.centre.M, box.dM, box.deviations)
        rho = vertex_bound.remainder(centre_radius[None], d_rad[None], ends[None])[0]
        active = np.flatnonzero(np.array(high) > np.array(low))
        base, platform = reference.joints(design)
        worst = 0.0
        for p in np.random.default_rng(2).uniform(low, high, size=(300, 6)):
            M = reference.pose_M(base, platform, platform[[0, 2, 4], :2], p + [0, 0, design[4], 0, 0, 0])
            linear = M0 + np.tensordot(p[active] - box.centre_offset[active], d_mid, axes=1)
            worst = max(worst, np.linalg.norm(M - linear, 2))
        out.append(worst / rho if rho > 0 else math.inf)
    return out


def test_the_remainder_covers_the_linearisation_error_and_is_needed(monkeypatch):
    misfit = _remainder_misfit(CASES)
    assert max(misfit) <= 1.0
    assert min(misfit) > 0.05  # the remainder is not vacuous: a sizeable share of it is used
    monkeypatch.setattr(vertex_bound, "spectral_norm_upper_many", lambda R: np.zeros(R.shape[0]))
    assert max(_remainder_misfit(CASES)) > 1.0


def test_mutation_the_worst_vertex_skipped_is_caught(monkeypatch):
    """A box of a 64th of the six-axis box's widths at its worst corner, which is the
    vertex (low, low, high, low, high, high), number 11 of vertices_of; without it the bound
    falls below the value there."""
    corner = np.array([-0.2, -0.2, 0.2, -10 * DEG, 10 * DEG, 10 * DEG])
    width = np.array([0.4, 0.4, 0.4, 20 * DEG, 20 * DEG, 20 * DEG]) / 64
    inward = np.array([1, 1, -1, 1, -1, -1])
    low, high = np.minimum(corner, corner + inward * width), np.maximum(corner, corner + inward * width)
    at_corner = _sigma(OPTIMUM, corner)
    _, _, cond = _bounds([(OPTIMUM, low, high)])
    assert at_corner[0] / at_corner[-1] <= cond[0] <= 1.005 * at_corner[0] / at_corner[-1]
    original = vertex_bound.vertices_of
    monkeypatch.setattr(vertex_bound, "vertices_of", lambda ends: np.delete(original(ends), 11, axis=1))
    _, _, cond = _bounds([(OPTIMUM, low, high)])
    assert cond[0] < at_corner[0] / at_corner[-1]


def test_affine_family_bounds_without_remainder():
    """M0 + d G for d in [-t, t] exactly (no remainder): the bounds hold for random matrices and
    wide perturbations, and tend to M0's singular values as t -> 0 (exact to first order)."""
    rng = np.random.default_rng(7)
    for trial in range(20):
        M0 = rng.normal(size=(9, 9)) + 3 * np.eye(9)
        G = rng.normal(size=(9, 9))
        sigma0 = np.linalg.svd(M0, compute_uv=False)
        for t in (0.3, 0.03, 0.003):
            args = (M0[None], np.zeros((1, 9, 9)), G[None, None], np.zeros((1, 1, 9, 9)), np.array([[[-t, t]]]))
            sigma_max, sigma_min, cond = (v[0] for v in vertex_bound.vertex_bounds(*args))
            sigma = np.array([np.linalg.svd(M0 + d * G, compute_uv=False) for d in np.linspace(-t, t, 41)])
            assert sigma_max >= sigma[:, 0].max()
            assert sigma_min <= sigma[:, -1].min()
            if sigma_min > 0:
                assert cond >= (sigma[:, 0] / sigma[:, -1]).max()
            if t == 0.003 and sigma0[-2] - sigma0[-1] > 0.1:
                # first-order exact: the excess is O(t^2), far below t * ||G||
                assert sigma[:, -1].min() - sigma_min < 0.05 * t * np.linalg.norm(G, 2), trial


@pytest.mark.parametrize("side", ["bottom", "top"])
@pytest.mark.parametrize("k", [1, 2])
def test_block_bound_against_numpy_eigenvalues_and_its_coupling_term(side, k):
    rng = np.random.default_rng(3)
    # descending, as M0's SVD orders them: the top block is the first k, the bottom block the last k
    if k == 1:
        spectrum = np.array([1.75, 1.4, 1.2, 1.1, 1.0, 0.95, 0.9, 0.85, 0.5])
    else:
        spectrum = np.array([1.75, 1.74, 1.2, 1.1, 1.0, 0.95, 0.9, 0.52, 0.5])
    uncoupled_wrong = 0
    for scale in (1e-3, 1e-2, 2e-2):
        noise = rng.normal(size=(200, 9, 9)) * scale
        Y = np.diag(spectrum)[None] + 0.5 * (noise + np.swapaxes(noise, 1, 2))
        eig = np.linalg.eigvalsh(Y)
        bound = vertex_bound._block_bound(Y, k, side)
        finite = np.isfinite(bound)
        assert finite.mean() > 0.5
        if side == "bottom":
            assert np.all(bound[finite] <= eig[finite, 0])
        else:
            assert np.all(bound[finite] >= eig[finite, -1])
        block = slice(9 - k, 9) if side == "bottom" else slice(0, k)
        rest = slice(0, 9 - k) if side == "bottom" else slice(k, 9)
        cut = Y.copy()
        cut[:, rest, block], cut[:, block, rest] = 0.0, 0.0
        wrong = vertex_bound._block_bound(cut, k, side)
        uncoupled_wrong += int(np.sum(wrong > eig[:, 0] if side == "bottom" else wrong < eig[:, -1]))
    assert uncoupled_wrong > 0


def _exact_pair(a, b, c) -> tuple[mpmath.mpf, mpmath.mpf]:
    with mpmath.workdps(50):
        a, b, c = mpmath.mpf(a), mpmath.mpf(b), mpmath.mpf(c)
        middle, radius = (a + c) / 2, mpmath.sqrt(((a - c) / 2) ** 2 + b * b)
        return middle - radius, middle + radius


def test_pair_closed_form_encloses_the_exact_eigenvalues_and_its_margin_is_needed():
    rng = np.random.default_rng(4)
    a, c = rng.uniform(0.2, 3.0, 400), rng.uniform(0.2, 3.0, 400)
    b = rng.uniform(-1e-3, 1e-3, 400) * rng.choice([1.0, 1e-6], 400)
    low, high = vertex_bound._pair_extremes(a, b, c)
    exact = [_exact_pair(*abc) for abc in zip(a, b, c)]
    assert all(lo <= e[0] and e[1] <= hi for lo, hi, e in zip(low, high, exact))
    # the same closed form without its margin: float rounding puts some ends on the wrong side
    middle, half = 0.5 * (a + c), 0.5 * (a - c)
    radius = np.sqrt(half * half + b * b)
    assert any(lo > e[0] or hi < e[1] for lo, hi, e in zip(middle - radius, middle + radius, exact))


@pytest.mark.parametrize("scale", [1.0, 1e-100, 1e-200, 1e100])
def test_bounds_hold_at_any_scale(scale):
    """An affine family s (M0 + d G), d in [-1, 1]: without the scaling to max |M0| ~ 1 the top
    bound at s = 1e-100 came out 25 % below the true sigma_max (the squares underflowed)."""
    M0 = scale * np.diag([2.0, 1.0, 0.5])
    G = scale * 0.5 * (np.outer([1, 0, 0], [0, 0, 1]) + np.outer([0, 0, 1], [1, 0, 0]))
    args = (M0[None], np.zeros((1, 3, 3)), G[None, None], np.zeros((1, 1, 3, 3)), np.array([[[-1.0, 1.0]]]))
    sigma_max, sigma_min, _ = (v[0] for v in vertex_bound.vertex_bounds(*args))
    sigma = np.array([np.linalg.svd(M0 + d * G, compute_uv=False) for d in np.linspace(-1, 1, 201)])
    assert sigma_max >= sigma[:, 0].max()
    assert sigma_min <= sigma[:, -1].min()
    assert sigma_max <= 1.01 * sigma[:, 0].max()


def test_a_box_with_non_finite_inputs_gets_no_bound_and_spoils_no_other():
    rng = np.random.default_rng(5)
    count = 5
    M0 = rng.normal(size=(count, 9, 9)) + 3 * np.eye(9)
    G = rng.normal(size=(count, 2, 9, 9)) * 0.1
    ends = np.tile(np.array([[-0.5, 0.5], [-0.2, 0.3]]), (count, 1, 1))
    args = [M0, np.zeros((count, 9, 9)), G, np.zeros((count, 2, 9, 9)), ends]
    alone = [[float(v[0]) for v in vertex_bound.vertex_bounds(*(a[b : b + 1] for a in args))] for b in range(count)]
    M0[1, 2, 3], M0[3, 0, 0] = np.nan, np.inf
    together = vertex_bound.vertex_bounds(*args)
    for b in range(count):
        values = [float(v[b]) for v in together]
        assert values == ([math.inf, 0.0, math.inf] if b in (1, 3) else alone[b]), b
