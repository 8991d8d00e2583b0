"""Extreme singular values from a numeric eigen-decomposition: value, gradient and Hessian
against the reference model's SVD and finite differences, at generic poses and at the neutral
pose (double eigenvalues); the conditioning-index NLP does not grow with the sample count."""

import itertools
import math

import casadi as ca
import numpy as np
import pytest
import reference

from stewart_opt.model.three_points import ThreePoints
from stewart_opt.model.workspace import Workspace, sample_offsets
from stewart_opt.nlp.formulations.singular_vectors import mean_over_matrices, second_order_weights
from stewart_opt.nlp.problems.workspace_problem import build_workspace_problem, pose_matrix

DEG = math.pi / 180
DESIGNS = ([2.0, 0.5, 1.5, 0.5, 1.2], [0.9, 2.1, 1.3, 0.3, 0.8])


def _offsets(count, seed):
    rng = np.random.default_rng(seed)
    offsets = np.column_stack([rng.uniform(-0.2, 0.2, (count, 3)), rng.uniform(-10, 10, (count, 3)) * DEG])
    offsets[0] = 0.0  # the neutral pose, where the three-fold symmetry makes eigenvalues double
    return offsets


def _reference_sigma(design, offsets):
    """(sigma_max, sigma_min) (N,) by the reference model's SVD."""
    base, platform = reference.joints(design)
    points = platform[[0, 2, 4], :2]
    out = []
    for offset in offsets:
        pose = np.asarray(offset) + np.array([0, 0, design[4], 0, 0, 0])
        sigma = np.linalg.svd(reference.pose_M(base, platform, points, pose), compute_uv=False)
        out.append((sigma[0], sigma[-1]))
    return np.array(out).T


def _index(design, offsets):
    sigma_max, sigma_min = _reference_sigma(np.asarray(design, dtype=float), offsets)
    return float(np.mean(sigma_min / sigma_max))


def _functions(offsets):
    """design -> (mean sigma_max, mean sigma_min, index, its gradient, its Hessian) by the module."""
    design = ca.MX.sym("design", 5)
    matrix = pose_matrix(ThreePoints(), "M", None)
    means = [mean_over_matrices(term, matrix, offsets, design) for term in (lambda a, b: a, lambda a, b: b)]
    index = mean_over_matrices(lambda a, b: b / a, matrix, offsets, design)
    hessian, gradient = ca.hessian(index, design)
    return ca.Function("f", [design], [*means, index, gradient, hessian])


def _gradient_fd(function, x, step=1e-6):
    return np.array([(function(x + step * e) - function(x - step * e)) / (2 * step) for e in np.eye(len(x))])


def _hessian_fd(function, x, step=2e-3):
    """Central second differences of the function, Richardson-extrapolated from steps h and h/2.

    Error O(h^4) in truncation and about eps |f| / h^2 in rounding (1e-10 here); differencing a
    finite-difference gradient instead rounds to about 1e-6, the size of what is checked.
    """
    n = len(x)

    def second_differences(h):
        table = np.empty((n, n))
        for i, j in itertools.product(range(n), repeat=2):
            ei, ej = h * np.eye(n)[i], h * np.eye(n)[j]
            table[i, j] = (
                function(x + ei + ej) - function(x + ei - ej) - function(x - ei + ej) + function(x - ei - ej)
            ) / (4 * h * h)
        return table

    return (4 * second_differences(step / 2) - second_differences(step)) / 3


@pytest.mark.parametrize("design", DESIGNS)
def test_values_gradient_and_hessian_match_the_svd_and_finite_differences(design):
    offsets = _offsets(12, 3)
    design = np.array(design)
    sigma_max, sigma_min, index, gradient, hessian = (np.array(v) for v in _functions(offsets)(design))
    expected_max, expected_min = _reference_sigma(design, offsets)
    assert sigma_max.item() == pytest.approx(np.mean(expected_max), rel=1e-12)
    assert sigma_min.item() == pytest.approx(np.mean(expected_min), rel=1e-10)
    assert index.item() == pytest.approx(_index(design, offsets), rel=1e-12)
    np.testing.assert_allclose(gradient.ravel(), _gradient_fd(lambda x: _index(x, offsets), design), atol=1e-8)
    expected = _hessian_fd(lambda x: _index(x, offsets), design)
    assert np.abs(expected).max() > 1e-2  # a Hessian to compare, not zeros
    np.testing.assert_allclose(hessian, expected, atol=5e-6 * np.abs(expected).max())


def test_the_neutral_pose_alone_keeps_exact_derivatives_with_its_double_eigenvalues():
    design = np.array(DESIGNS[0])
    neutral = np.zeros((1, 6))
    sigma = np.linalg.svd(reference.neutral_M(design), compute_uv=False)
    gaps = np.diff(np.sort(sigma))
    assert np.sum(gaps < 1e-12 * sigma.max()) >= 2  # double singular values there
    _, _, index, gradient, hessian = (np.array(v) for v in _functions(neutral)(design))
    function = lambda x: _index(x, neutral)  # noqa: E731
    assert index.item() == pytest.approx(function(design), rel=1e-12)
    np.testing.assert_allclose(gradient.ravel(), _gradient_fd(function, design), atol=1e-8)
    expected = _hessian_fd(function, design)
    np.testing.assert_allclose(hessian, expected, atol=5e-6 * np.abs(expected).max())


def test_second_order_weights_leave_out_the_eigenvalue_cluster():
    values = np.array([[1.0, 1.0 + 1e-14, 2.0, 4.0]])
    np.testing.assert_array_equal(second_order_weights(values, 0), [[0.0, 0.0, -1.0, -1.0 / 3.0]])
    np.testing.assert_allclose(second_order_weights(values, -1), [[1 / 3, 1 / (3 - 1e-14), 0.5, 0.0]])


def test_the_conditioning_index_nlp_has_the_same_size_for_any_sample_count():
    sizes = []
    for grid in (2, 4):
        box = Workspace(
            translation={"x": (-0.1, 0.1), "z": (-0.1, 0.1)}, rotation_deg={"roll": (-5, 5)}, samples={"grid": grid}
        )
        offsets = sample_offsets(box)
        problem = build_workspace_problem("conditioning_index", offsets)
        sizes.append((len(offsets), problem.nlp["x"].numel(), problem.nlp["g"].numel()))
    (few, x_few, g_few), (many, x_many, g_many) = sizes
    assert many > 4 * few and (x_few, g_few) == (x_many, g_many)


@pytest.mark.slow  # compiles C
def test_the_compiled_mean_equals_the_interpreted_one(monkeypatch):
    import stewart_opt.nlp.formulations.singular_vectors as module

    offsets, design = _offsets(6, 5), np.array(DESIGNS[1])
    interpreted = [np.array(v) for v in _functions(offsets)(design)]
    monkeypatch.setattr(module, "COMPILE_COUNT", 1)
    compiled = [np.array(v) for v in _functions(offsets)(design)]
    for a, b in zip(interpreted, compiled, strict=True):
        np.testing.assert_allclose(b, a, rtol=1e-12, atol=1e-14)


def test_without_a_compiler_the_mean_stays_interpreted_after_a_notice(monkeypatch, capsys):
    import stewart_opt.nlp.compiled as compiled
    import stewart_opt.nlp.formulations.singular_vectors as module

    monkeypatch.setattr(module, "COMPILE_COUNT", 1)
    monkeypatch.setattr(compiled, "_noticed", set())
    monkeypatch.setenv("CC", "/nonexistent/cc")
    offsets, design = _offsets(4, 6), np.array(DESIGNS[0])
    index = np.array(_functions(offsets)(design)[2]).item()
    assert index == pytest.approx(_index(design, offsets), rel=1e-12)
    assert "no C compiler found" in capsys.readouterr().err
