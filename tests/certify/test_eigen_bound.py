"""The eigenbasis bound of a symmetric matrix's extreme eigenvalues and its use in the vertex bounds
(certify/vertex_bound.py: _eigen_bound, _refine).

References are independent of the code under test: mpmath's 40-digit eigenvalues (eigsy), and
for the vertex bounds the numpy model of tests/reference.py at the box's vertices and random
poses, then scipy's bounded local maximisation of cond from the worst samples. A bound past a
reference value is a bug; so is a mutation (the eigenvectors' departure from orthogonality
ignored) that passes.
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
#: A near 3-3 design in millimetres (close joint pairs on base and platform, like the best
#: worst_condition_number design of configs/datasheet_h840.yaml): M's three least singular values
#: cluster (about 0.32, 0.35, 0.44 against 1.0 and above).
NEAR_33 = [20.0, 254.44, 20.0, 162.34, 300.0]
#: Boxes of a quarter to a sixteenth of that sheet's travel (+-50, +-50, +-25 mm, +-15, +-15, +-30 deg)
#: at two of its corners and inside.
SPAN = np.array([100.0, 100.0, 50.0, 30 * DEG, 30 * DEG, 60 * DEG])
LOW = np.array([-50.0, -50.0, -25.0, -15 * DEG, -15 * DEG, -30 * DEG])
BOXES = [
    (LOW, LOW + SPAN * [0.25, 0.25, 0.25, 0.125, 0.125, 0.0625]),
    (LOW + SPAN * [0.75, 0, 0.5, 0.875, 0, 0.9375], LOW + SPAN * [1, 0.25, 0.75, 1, 0.125, 1]),
    (LOW + SPAN * [0.4, 0.4, 0.4, 0.45, 0.45, 0.45], LOW + SPAN * [0.5, 0.5, 0.5, 0.5, 0.5, 0.5]),
]


def _exact_extremes(Y) -> tuple[float, float]:
    with mpmath.workdps(40):
        values = mpmath.eigsy(mpmath.matrix(Y.tolist()), eigvals_only=True)
        return float(min(values)), float(max(values))


def _clustered(count, scale, seed) -> np.ndarray:
    """Symmetric 9 x 9 matrices near diag with a cluster of three at the bottom and two at the top."""
    rng = np.random.default_rng(seed)
    spectrum = np.array([1.8, 1.78, 1.4, 1.3, 1.2, 1.0, 0.44, 0.35, 0.32])
    noise = rng.normal(size=(count, 9, 9)) * scale
    return np.diag(spectrum)[None] + 0.5 * (noise + np.swapaxes(noise, 1, 2))


@pytest.mark.parametrize("scale", [0.01, 0.05, 0.1])
def test_eigen_bound_against_40_digit_eigenvalues(scale):
    Y = _clustered(40, scale, seed=int(scale * 1000))
    bottom, top = vertex_bound._eigen_bound(Y, "bottom"), vertex_bound._eigen_bound(Y, "top")
    block = np.maximum(vertex_bound._block_bound(Y, 1, "bottom"), vertex_bound._block_bound(Y, 2, "bottom"))
    loss = []
    for b in range(len(Y)):
        least, largest = _exact_extremes(Y[b])
        assert bottom[b] <= least and top[b] >= largest, b
        # as sharp as the float eigendecomposition: the loss is rounding only
        assert least - bottom[b] <= 1e-12 and top[b] - largest <= 1e-12, (b, least - bottom[b], top[b] - largest)
        loss.append(least - block[b])
    # where the block bounds leave a sizeable loss (or none at all) on this clustered spectrum
    assert max(loss) > 1e-3


def test_non_orthogonal_eigenvectors_are_covered_and_their_departure_is_needed(monkeypatch):
    """Eigenvectors 0.1 % too long (Q^T Q = 1.002 I): Z = Q^T Y Q is 0.2 % too large, which the
    bound's 1 + alpha must take back; with alpha taken as 0 the bound passes lambda_min."""
    Y = _clustered(20, 0.05, seed=4)
    exact = np.array([_exact_extremes(matrix) for matrix in Y])
    original = np.linalg.eigh

    def long_vectors(matrices):
        values, vectors = original(matrices)
        return values, vectors * 1.001

    monkeypatch.setattr(vertex_bound.np.linalg, "eigh", long_vectors)
    assert np.all(vertex_bound._eigen_bound(Y, "bottom") <= exact[:, 0])
    assert np.all(vertex_bound._eigen_bound(Y, "top") >= exact[:, 1])
    monkeypatch.setattr(vertex_bound, "_orthogonality", lambda Q: np.zeros(len(Q)))
    assert np.any(vertex_bound._eigen_bound(Y, "bottom") > exact[:, 0])


def _sampled(low, high) -> tuple[float, float]:
    """(worst cond, least sigma_min) found: vertices, 1500 random poses, L-BFGS-B from the two worst."""
    found = reference.sampled_M_extremes(NEAR_33, low, high, count=1500, seed=5)
    return found["cond"], found["sigma_min"]


def _vertex_bounds(boxes, target=None):
    geometry = design_geometry(NEAR_33)
    values = FloatIntervalModel(geometry).over_many(np.array([b[0] for b in boxes]), np.array([b[1] for b in boxes]))
    arrays = [vertex_inputs(v.centre.M, v.dM, v.deviations) for v in values]
    stacked = [np.stack(parts) for parts in zip(*arrays)]
    taylor = tuple(np.stack(parts) for parts in zip(*[v.taylor for v in values]))
    return vertex_bound.vertex_bounds(*stacked, taylor=taylor, target=target)


@pytest.fixture(scope="module")
def sampled():
    return [_sampled(low, high) for low, high in BOXES]


def test_a_clustered_box_is_bounded_sharply_and_soundly(sampled, monkeypatch):
    """With the eigenbasis bound the cond bound is within 10 % of the worst found on these boxes
    (measured: 7.9, 5.5, 0.9 %); the block bounds alone leave it more than 25 % above on at least
    one (measured: 27 %, not finite, 1.4 %)."""
    _, sigma_min, cond = _vertex_bounds(BOXES)
    worst = np.array([s[0] for s in sampled])
    assert np.all(cond >= worst) and np.all(sigma_min <= [s[1] for s in sampled])
    assert np.all(cond <= 1.10 * worst), cond / worst
    monkeypatch.setattr(vertex_bound, "USE_EIGEN_BOUNDS", False)
    _, _, block_cond = _vertex_bounds(BOXES)
    assert np.all(block_cond >= cond) and np.any(block_cond > 1.25 * worst), block_cond / worst


def test_a_target_keeps_the_bounds_sound_and_decides_each_box_alike(sampled):
    """Targets a little above and below each box's sharpest bounds: with a target the bounds are
    never sharper (fewer vertices refined) and still hold, and a box whose sharpest bounds meet its
    target meets it with the target too."""
    _, sigma_none, cond_none = _vertex_bounds(BOXES)
    for factor in (0.97, 1.0, 1.03):
        target = (cond_none * factor, sigma_none / factor)
        _, sigma_t, cond_t = _vertex_bounds(BOXES, target)
        assert np.all(cond_t >= cond_none) and np.all(sigma_t <= sigma_none)
        assert np.all(cond_t >= [s[0] for s in sampled]) and np.all(sigma_t <= [s[1] for s in sampled])
        decided = (cond_none <= target[0]) & (sigma_none >= target[1])
        assert np.all((cond_t <= target[0])[decided] & (sigma_t >= target[1])[decided]), factor
