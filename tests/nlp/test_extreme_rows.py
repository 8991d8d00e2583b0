"""Rows on the extreme singular values (the worst-case costs' NLP form): values against the
reference model's SVD, gradients and Hessians against finite differences of those values
(poses with double eigenvalues included), and mutations of the derivatives that must fail."""

import math

import numpy as np
import pytest
import reference

from stewart_opt.model.three_points import ThreePoints
from stewart_opt.nlp.costs.workspace_costs import get_workspace_cost
from stewart_opt.nlp.formulations import extreme_rows
from stewart_opt.nlp.formulations.extreme_rows import ExtremeRows
from stewart_opt.nlp.problems.workspace_problem import pose_matrix

DEG = math.pi / 180
DESIGN = np.array([2.0, 0.5, 1.5, 0.5, 1.2])
#: the neutral pose and a z + yaw offset keep the three-fold symmetry: a double smallest
#: eigenvalue of M^T M
OFFSETS = np.array(
    [
        [0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [0.0, 0.0, 0.1, 0.0, 0.0, 7 * DEG],
        [0.12, 0.0, 0.1, 0.0, 8 * DEG, 0.0],
        [-0.1, 0.12, -0.1, 8 * DEG, 0.0, 5 * DEG],
        [0.05, -0.15, 0.0, -6 * DEG, -6 * DEG, 3 * DEG],
    ]
)
COSTS = ("worst_condition_number", "worst_min_singular_value")


def reference_rows(cost_name, design, offsets=OFFSETS):
    """The rows by the reference model's SVD: log cond(M)^2, or sigma_min(M)^2."""
    base, platform = reference.joints(design)
    points = platform[[0, 2, 4], :2]
    rows = []
    for offset in offsets:
        pose = np.asarray(offset, dtype=float) + np.array([0, 0, design[4], 0, 0, 0])
        sigma = np.linalg.svd(reference.pose_M(base, platform, points, pose), compute_uv=False)
        rows.append(2 * math.log(sigma[0] / sigma[-1]) if cost_name == COSTS[0] else sigma[-1] ** 2)
    return np.array(rows)


def reference_derivatives(cost_name, design, h1=1e-6, h2=1e-4):
    """Central finite differences of the reference rows: gradient (K, 5), Hessian (K, 5, 5)."""
    eye = np.eye(5)
    steps = [(reference_rows(cost_name, design + h1 * e), reference_rows(cost_name, design - h1 * e)) for e in eye]
    gradient = np.array([(up - down) / (2 * h1) for up, down in steps]).T
    hessian = np.zeros((len(OFFSETS), 5, 5))
    for j in range(5):
        for m in range(5):
            a, b = h2 * eye[j], h2 * eye[m]
            hessian[:, j, m] = (
                reference_rows(cost_name, design + a + b)
                - reference_rows(cost_name, design + a - b)
                - reference_rows(cost_name, design - a + b)
                + reference_rows(cost_name, design - a - b)
            ) / (4 * h2 * h2)
    return gradient, hessian


@pytest.fixture(scope="module")
def rows():
    matrix = pose_matrix(ThreePoints(), "M", None)
    return {c: ExtremeRows(matrix, len(OFFSETS), get_workspace_cost(c).rows, f"test_{c}") for c in COSTS}


@pytest.fixture(scope="module")
def finite_differences():
    return {c: reference_derivatives(c, DESIGN) for c in COSTS}


def _evaluated(rows, design=DESIGN):
    rows._last.clear()
    value, gradient, stacked = rows._evaluate(np.asarray(design, dtype=float), OFFSETS.ravel())
    hessian = stacked.reshape(5, len(OFFSETS), 5).transpose(1, 0, 2)  # back from d vec(J) / dx
    return value.ravel(), gradient, hessian


def test_the_symmetric_poses_have_double_eigenvalues():
    # the cluster case is really exercised: the two smallest singular values of M coincide (the
    # largest, sqrt(3) at the neutral pose, is simple)
    base, platform = reference.joints(DESIGN)
    for offset in OFFSETS[:2]:
        pose = offset + np.array([0, 0, DESIGN[4], 0, 0, 0])
        sigma = np.linalg.svd(reference.pose_M(base, platform, platform[[0, 2, 4], :2], pose), compute_uv=False)
        assert abs(sigma[-1] - sigma[-2]) < 1e-12 * sigma[0]


@pytest.mark.parametrize("cost", COSTS)
def test_rows_are_the_reference_svd_values(rows, cost):
    value, _, _ = _evaluated(rows[cost])
    expected = reference_rows(cost, DESIGN)
    np.testing.assert_allclose(value, expected, rtol=1e-12, atol=1e-13)
    np.testing.assert_allclose(rows[cost].values(DESIGN, OFFSETS.ravel()), expected, rtol=1e-12, atol=1e-13)


@pytest.mark.parametrize("cost", COSTS)
def test_gradient_and_hessian_match_finite_differences(rows, finite_differences, cost):
    _, gradient, hessian = _evaluated(rows[cost])
    fd_gradient, fd_hessian = finite_differences[cost]
    np.testing.assert_allclose(gradient, fd_gradient, rtol=0, atol=1e-7 * np.abs(fd_gradient).max())
    np.testing.assert_allclose(hessian, fd_hessian, rtol=0, atol=1e-5 * np.abs(fd_hessian).max())


def _drop_couplings(a, da, d2a, indices=(0, -1)):
    # the mutation: the perturbation sum over the other eigenvalues left out of the Hessian
    saved = extreme_rows.second_order_weights
    try:
        extreme_rows.second_order_weights = lambda values, index: np.zeros_like(values)
        return ORIGINAL(a, da, d2a, indices)
    finally:
        extreme_rows.second_order_weights = saved


ORIGINAL = extreme_rows.eigen_derivatives


@pytest.mark.parametrize("cost", COSTS)
def test_a_wrong_derivative_fails_the_comparison(rows, finite_differences, cost, monkeypatch):
    fd_gradient, fd_hessian = finite_differences[cost]
    monkeypatch.setattr(extreme_rows, "eigen_derivatives", _drop_couplings)
    _, gradient, hessian = _evaluated(rows[cost])
    np.testing.assert_allclose(gradient, fd_gradient, rtol=0, atol=1e-7 * np.abs(fd_gradient).max())
    with pytest.raises(AssertionError):
        np.testing.assert_allclose(hessian, fd_hessian, rtol=0, atol=1e-5 * np.abs(fd_hessian).max())

    def scaled_gradient(*args):
        return [(v, 1.001 * g, h) for v, g, h in ORIGINAL(*args)]

    monkeypatch.setattr(extreme_rows, "eigen_derivatives", scaled_gradient)
    _, gradient, _ = _evaluated(rows[cost])
    with pytest.raises(AssertionError):
        np.testing.assert_allclose(gradient, fd_gradient, rtol=0, atol=1e-7 * np.abs(fd_gradient).max())
