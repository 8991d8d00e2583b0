"""The interval model's enclosures and the singular-value bounds, against independent float values.

M's entries from the model's CasADi Functions at 10^5 random poses must lie in the box
enclosures; singular values of matrices from mpmath at 40 digits must lie in the point bounds;
a mutation (the float SVD taken as exact, Weyl's margin dropped) must make a check fail.
"""

import itertools
import math

import mpmath
import numpy as np
import pytest
from conftest import FIG4

from stewart_opt.certify import singular_bounds
from stewart_opt.certify.interval_model import IntervalModel, design_geometry
from stewart_opt.certify.singular_bounds import point_singular_values, spectral_norm_upper, weyl_bounds
from stewart_opt.model.functions import semi_regular_model
from stewart_opt.model.workspace_indices import evaluate_mapped

DEG = math.pi / 180

#: (design, low offset, high offset): three designs, boxes over different axes.
BOXES = [
    (FIG4["b"], [-0.05, 0, 0, 0, 0, 20 * DEG], [0.05, 0, 0, 0, 0, 26 * DEG]),
    (FIG4["a"], [0, -0.1, -0.1, -5 * DEG, 0, 0], [0, 0.1, 0.05, 5 * DEG, 0, 0]),
    (FIG4["c"], [-0.1, -0.1, -0.1, -4 * DEG, -4 * DEG, -4 * DEG], [0.1, 0.1, 0.1, 4 * DEG, 4 * DEG, 4 * DEG]),
    ([2.2, 0.4, 1.5, 0.3, 1.3], [0.02, 0, 0, -8 * DEG, 2 * DEG, 0], [0.06, 0, 0, 0, 6 * DEG, 0]),
]


def _ball_matrix(matrix):
    """(low, high) float arrays of an arb_mat's balls."""
    rows, cols = matrix.nrows(), matrix.ncols()
    low = np.array([[float(matrix[r, c].lower()) for c in range(cols)] for r in range(rows)])
    high = np.array([[float(matrix[r, c].upper()) for c in range(cols)] for r in range(rows)])
    return low, high


@pytest.mark.parametrize("case", range(len(BOXES)))
def test_box_enclosures_contain_random_poses(case):
    design, low, high = BOXES[case]
    low, high = np.array(low), np.array(high)
    geometry = design_geometry(design, length=1.3)
    box = IntervalModel(geometry).over(low, high)
    count = 25_000  # 10^5 poses over the four boxes
    offsets = np.random.default_rng(case).uniform(low, high, size=(count, 6))
    poses = offsets + [0, 0, design[4], 0, 0, 0]
    out = evaluate_mapped(semi_regular_model(), {"design": np.array(design), "pose": poses, "length": 1.3}, count)
    slack = 1e-12  # the float model's own rounding
    for name, enclosure in (("M", box.M), ("J", box.J)):
        lo, hi = _ball_matrix(enclosure)
        values = out[name]
        assert np.all(values >= lo - slack) and np.all(values <= hi + slack), name
        # quadratic tightness is not asserted here; the enclosure must not be vacuous either
        assert np.max(hi - lo) < 1.0
    legs = out["leg_lengths"][:, :, 0]
    lo = np.array([float(v.lower()) for v in box.legs])
    hi = np.array([float(v.upper()) for v in box.legs])
    assert np.all(legs >= lo - slack) and np.all(legs <= hi + slack)


def test_centred_form_tightens_quadratically():
    """Halving the box about a pose: the M enclosure's excess over the sampled range shrinks ~4x."""
    design = FIG4["c"]
    model = IntervalModel(design_geometry(design))
    centre = np.array([0.02, -0.01, 0.03, 2 * DEG, -1 * DEG, 3 * DEG])
    excess = []
    for half in (0.02, 0.01, 0.005):
        width = np.array([half, half, half, half, half, half])
        box = model.over(centre - width, centre + width)
        lo, hi = _ball_matrix(box.M)
        # the 64 vertices (where near-linear entries peak) and random points
        vertices = centre + width * np.array(list(itertools.product((-1, 1), repeat=6)))
        offsets = np.vstack([vertices, np.random.default_rng(1).uniform(centre - width, centre + width, (3936, 6))])
        out = evaluate_mapped(
            semi_regular_model(),
            {"design": np.array(design), "pose": offsets + [0, 0, design[4], 0, 0, 0], "length": 1.0},
            4000,
        )
        sampled = out["M"].max(axis=0) - out["M"].min(axis=0)
        excess.append(np.max((hi - lo) - sampled))
    assert excess[1] / excess[0] < 0.35 and excess[2] / excess[1] < 0.35, excess


def _exact_singular_values(matrix):
    mpmath.mp.dps = 40
    return np.array(
        sorted((float(s) for s in mpmath.svd_r(mpmath.matrix(matrix.tolist()), compute_uv=False)), reverse=True)
    )


def _graded_matrices(count=6):
    rng = np.random.default_rng(7)
    for _ in range(count):
        q1, _ = np.linalg.qr(rng.normal(size=(9, 9)))
        q2, _ = np.linalg.qr(rng.normal(size=(9, 9)))
        yield q1 @ np.diag(np.logspace(0, -10, 9)) @ q2.T  # sigma from 1 to 1e-10: float SVD errs ~1e-16 absolute


def test_point_bounds_contain_the_exact_singular_values():
    for matrix in _graded_matrices():
        lower, upper, _ = point_singular_values(matrix)
        exact = _exact_singular_values(matrix)
        assert np.all(lower <= exact) and np.all(exact <= upper)
        assert np.all(upper - lower < 1e-13)


def test_float_svd_taken_as_exact_is_caught():
    """Mutation: rounding turned off (numpy's S as exact bounds) misses an exact singular value."""
    missed = 0
    for matrix in _graded_matrices():
        S = np.linalg.svd(matrix, compute_uv=False)
        exact = _exact_singular_values(matrix)
        missed += int(np.any((exact < S) | (exact > S)))
    assert missed > 0


def test_spectral_norm_bound_is_above_the_norm():
    rng = np.random.default_rng(3)
    for shape in ((9, 9), (6, 6), (9, 9), (4, 7)):
        radius = np.abs(rng.normal(size=shape)) * rng.uniform(0, 1, size=shape)
        bound = spectral_norm_upper(radius)
        assert bound >= np.linalg.norm(radius, 2)
        assert bound <= 1.01 * np.linalg.norm(radius, "fro")


def test_weyl_bounds_contain_perturbed_matrices_and_fail_without_margin(monkeypatch):
    """Every matrix of a ball matrix has its singular values in the Weyl bounds; dropping the margin breaks that."""
    from flint import arb, arb_mat

    rng = np.random.default_rng(11)
    centre = rng.normal(size=(9, 9))
    radius = 1e-3 * rng.uniform(size=(9, 9))
    ball = arb_mat([[arb(float(centre[r, c]), float(radius[r, c])) for c in range(9)] for r in range(9)])
    samples = centre + radius * rng.uniform(-1, 1, size=(500, 9, 9))
    sigma = np.linalg.svd(samples, compute_uv=False)
    low, high, _ = weyl_bounds(ball, centre)
    assert np.all(sigma >= low) and np.all(sigma <= high)
    monkeypatch.setattr(singular_bounds, "spectral_norm_upper", lambda radius: 0.0)
    low, high, _ = singular_bounds.weyl_bounds(ball, centre)
    assert not (np.all(sigma >= low) and np.all(sigma <= high))
