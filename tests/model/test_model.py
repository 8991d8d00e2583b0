"""The core model against an independent numpy model and finite differences."""

import math

import numpy as np
import pytest
import reference
from conftest import FIG4

from stewart_opt import ThreePoints, evaluate_design, evaluate_general, general_model, semi_regular_model
from stewart_opt.model.design import hexagon_radius


def _random_pose(rng, height):
    return np.concatenate([rng.uniform(-0.3, 0.3, 2), [height], rng.uniform(-0.35, 0.35, 3)])


def _q_of(points):
    return np.asarray(points).reshape(-1)


@pytest.mark.parametrize("trial", range(6))
def test_M_is_the_jacobian_of_leg_lengths_and_rigid_distances_general(rng, trial):
    # random general 6-6 architecture, random T, random non-neutral pose
    base = np.hstack([rng.uniform(-2, 2, (6, 2)), np.zeros((6, 1))])
    platform = np.hstack([rng.uniform(-1, 1, (6, 2)), np.zeros((6, 1))])
    points = rng.uniform(-1, 1, (3, 2))
    pose = _random_pose(rng, rng.uniform(0.8, 2.0))
    out = general_model()(base=base, platform=platform, points=points, pose=pose, length=1.0)
    t = np.array(out["t"])
    k = reference.barycentric(platform[:, :2], points)
    expected = reference.finite_difference_jacobian(_q_of(t), base, k)
    np.testing.assert_allclose(np.array(out["M"]), expected, atol=1e-7, rtol=0)


@pytest.mark.parametrize("trial", range(6))
def test_M_is_the_jacobian_of_leg_lengths_and_rigid_distances_semi_regular(rng, trial):
    design = rng.uniform(0.2, 3.0, 5)
    pose = _random_pose(rng, design[4] + 0.5)
    out = semi_regular_model()(design=design, pose=pose, length=1.0)
    base, platform = reference.joints(design)
    points = platform[[0, 2, 4], :2]
    k = reference.barycentric(platform[:, :2], points)
    expected = reference.finite_difference_jacobian(_q_of(np.array(out["t"])), base, k)
    np.testing.assert_allclose(np.array(out["M"]), expected, atol=1e-7, rtol=0)
    # the joints of the toolbox are those of the conventions, rebuilt independently
    np.testing.assert_allclose(np.array(out["base"]), base, atol=1e-12)
    np.testing.assert_allclose(np.array(out["platform"]), platform, atol=1e-12)


@pytest.mark.parametrize(
    "choice",
    [
        ThreePoints(),
        ThreePoints(joints=(2, 3, 6)),
        ThreePoints(joints=None, coordinates=((0.3, 0.1), (-0.5, 0.6), (-0.2, -0.7))),
    ],
)
def test_coefficients_sum_to_one_and_rebuild_the_joints(rng, choice):
    design = rng.uniform(0.2, 3.0, 5)
    pose = _random_pose(rng, 1.5)
    out = semi_regular_model(choice)(design=design, pose=pose, length=1.0)
    k, t = np.array(out["k"]), np.array(out["t"])
    np.testing.assert_allclose(k.sum(axis=1), 1.0, atol=1e-12)
    _, platform = reference.joints(design)
    world = pose[:3] + platform @ reference.rotation(*pose[3:]).T
    np.testing.assert_allclose(k @ t, world, atol=1e-12)


@pytest.mark.parametrize("case", sorted(FIG4))
def test_cond_J_is_sqrt2_at_the_fig4_designs(case):
    design = FIG4[case]
    indices = evaluate_design(design)
    assert indices.cond_J == pytest.approx(math.sqrt(2), abs=3e-3)
    # and J itself is the independent one, with L = platform circumradius
    radius = hexagon_radius(design[2], design[3])
    expected = np.linalg.svd(reference.classical_J(design, radius), compute_uv=False)
    np.testing.assert_allclose(indices.sigma_J, expected, rtol=1e-12)


def test_singular_values_of_M_match_the_independent_model(rng):
    for design in rng.uniform(0.2, 3.0, (5, 5)):
        np.testing.assert_allclose(evaluate_design(design).sigma_M, reference.singular_values(design), rtol=1e-12)


def test_M_is_unit_free_while_J_with_fixed_L_is_not(rng):
    design = rng.uniform(0.2, 3.0, 5)
    pose = _random_pose(rng, design[4] + 0.3)
    model = semi_regular_model()
    metres = model(design=design, pose=pose, length=1.0)
    scaled_pose = np.concatenate([1000 * pose[:3], pose[3:]])
    millimetres = model(design=1000 * design, pose=scaled_pose, length=1.0)
    sigma_m = np.linalg.svd(np.array(metres["M"]), compute_uv=False)
    sigma_mm = np.linalg.svd(np.array(millimetres["M"]), compute_uv=False)
    np.testing.assert_allclose(sigma_mm, sigma_m, rtol=1e-9)
    cond_J_m = np.linalg.cond(np.array(metres["J"]))
    cond_J_mm = np.linalg.cond(np.array(millimetres["J"]))
    assert abs(cond_J_mm - cond_J_m) > 1e-2 * cond_J_m


@pytest.mark.parametrize(
    "design, reason",
    [
        ([3.0, 0.0, 1.0, 0.0, 0.0], "zp = 0"),
        ([3.0, 1.0, 0.0, 0.0, 1.0], "zero-size platform"),
        ([0.0, 0.0, 1.0, 0.5, 1.0], "zero-size base"),
    ],
)
def test_degenerate_designs_are_reported_singular(design, reason):
    indices = evaluate_design(design)
    assert indices.singular and reason in indices.reason
    assert indices.cond_M == math.inf
    record = indices.to_json()
    assert record["cond_M"] is None and reason in record["reason"]
    assert all(v is None or np.isfinite(v) for v in record.values() if isinstance(v, float))


def test_collinear_three_points_are_rejected():
    with pytest.raises(ValueError, match="collinear"):
        ThreePoints(joints=None, coordinates=((0, 0), (1, 1), (2, 2)))
    base = np.hstack([np.random.default_rng(0).uniform(-2, 2, (6, 2)), np.zeros((6, 1))])
    platform = np.hstack([np.random.default_rng(1).uniform(-1, 1, (6, 2)), np.zeros((6, 1))])
    indices = evaluate_general(base, platform, [[0, 0], [1, 1], [2, 2]], [0, 0, 1, 0, 0, 0], 1.0)
    assert indices.singular and "collinear" in indices.reason


def test_negative_lengths_are_rejected():
    with pytest.raises(ValueError, match="a2"):
        evaluate_design([1.0, -0.5, 1.0, 0.0, 1.0])
