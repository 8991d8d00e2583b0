"""Indices over poses against the independent numpy model (tests/reference.py) and closed forms."""

import json
import math

import numpy as np
import pytest
import reference

from stewart_opt.model.clearance import leg_clearance, segment_distance
from stewart_opt.model.functions import general_model
from stewart_opt.model.three_points import ThreePoints
from stewart_opt.model.workspace import Workspace, absolute_pose, sample_offsets
from stewart_opt.model.workspace_indices import (
    CHUNK,
    architecture_indices,
    architecture_points,
    evaluate_architecture_over_poses,
    evaluate_over_poses,
)

DESIGNS = {
    "fig4a": [3.464, 0.0, 1.732, 0.0, 1.732],
    "fig4c": [2.4495, 0.0, 1.414, 0.518, 1.0],
    "irregular": [2.3, 0.4, 1.1, 0.6, 1.3],
}


def _random_offsets(rng, count, translation=0.3, angle_deg=20.0):
    offsets = rng.uniform(-1, 1, size=(count, 6))
    offsets[:, :3] *= translation
    offsets[:, 3:] *= math.radians(angle_deg)
    return offsets


def _svd(matrix):
    return np.linalg.svd(matrix, compute_uv=False)


@pytest.mark.parametrize("name", sorted(DESIGNS))
def test_semi_regular_indices_at_arbitrary_poses_match_reference(name, rng):
    design = DESIGNS[name]
    offsets = _random_offsets(rng, 12)
    length = 0.8
    result = evaluate_over_poses(design, offsets, length=length)
    base, platform = reference.joints(design)
    points = platform[[0, 2, 4], :2]
    for row, offset in enumerate(offsets):
        pose = offset + [0, 0, design[4], 0, 0, 0]
        sigma_M = _svd(reference.pose_M(base, platform, points, pose))
        sigma_J = _svd(reference.pose_J(base, platform, pose, length))
        assert result.cond_M[row] == pytest.approx(sigma_M[0] / sigma_M[-1], rel=1e-10)
        assert result.min_sigma_M[row] == pytest.approx(sigma_M[-1], rel=1e-10)
        assert result.cond_J[row] == pytest.approx(sigma_J[0] / sigma_J[-1], rel=1e-10)
        legs = np.linalg.norm(reference.leg_vectors(base, platform, pose), axis=1)
        assert np.allclose(result.leg_lengths[row], legs, rtol=1e-12)
    assert result.worst_cond_M == pytest.approx(result.cond_M.max())
    assert np.array_equal(result.worst_pose_rad, offsets[np.argmax(result.cond_M)])
    assert result.conditioning_index == pytest.approx(np.mean(1 / result.cond_M))


@pytest.mark.parametrize(
    "three_points",
    [ThreePoints(joints=(2, 3, 6)), ThreePoints(joints=None, coordinates=((0.5, 0.1), (-0.3, 0.6), (-0.2, -0.7)))],
)
def test_other_three_points_at_poses_match_reference(three_points, rng):
    design = DESIGNS["irregular"]
    offsets = _random_offsets(rng, 5)
    result = evaluate_over_poses(design, offsets, three_points)
    base, platform = reference.joints(design)
    if three_points.joints is not None:
        points = platform[[j - 1 for j in three_points.joints], :2]
    else:  # coordinates are in units of the platform circumradius
        points = reference.hexagon(design[2], design[3])[0] * np.array(three_points.coordinates)
    for row, offset in enumerate(offsets):
        sigma = _svd(reference.pose_M(base, platform, points, offset + [0, 0, design[4], 0, 0, 0]))
        assert result.cond_M[row] == pytest.approx(sigma[0] / sigma[-1], rel=1e-10)
        assert result.min_sigma_M[row] == pytest.approx(sigma[-1], rel=1e-10)


def test_reference_M_at_a_pose_is_the_derivative_of_the_lengths(rng):
    # The reference's closed-form M is itself checked against central differences at a tilted pose.
    base, platform, points = reference.general_architecture()
    pose = np.array([0.1, -0.2, 1.4, 0.2, -0.15, 0.3])
    q, k = reference.pose_q_and_k(base, platform, points, pose)
    assert np.allclose(
        reference.pose_M(base, platform, points, pose), reference.finite_difference_jacobian(q, base, k), atol=1e-8
    )


def test_general_architecture_M_and_J_at_poses_match_reference(rng):
    base, platform, points = reference.general_architecture()
    poses = absolute_pose(1.5, _random_offsets(rng, 6, 0.4, 25.0))
    result = evaluate_architecture_over_poses(base[:, :2], platform[:, :2], points, poses, length=1.3)
    for row, pose in enumerate(poses):
        indices, legs = architecture_indices(base, platform, points, pose, 1.3)
        sigma_M = _svd(reference.pose_M(base, platform, points, pose))
        sigma_J = _svd(reference.pose_J(base, platform, pose, 1.3))
        assert np.allclose(indices.sigma_M, sigma_M, rtol=1e-10)
        assert np.allclose(indices.sigma_J, sigma_J, rtol=1e-10)
        assert result.cond_M[row] == pytest.approx(sigma_M[0] / sigma_M[-1], rel=1e-10)
        assert result.cond_J[row] == pytest.approx(sigma_J[0] / sigma_J[-1], rel=1e-10)
        assert np.allclose(legs, np.linalg.norm(reference.leg_vectors(base, platform, pose), axis=1), rtol=1e-12)


def test_raised_platform_plane_gives_the_exact_M(rng):
    # Joints at z = h in the platform frame: M from the toolbox's plane shift vs the reference.
    base, platform, points = reference.general_architecture()
    platform = platform + [0.0, 0.0, 0.35]
    pose = np.array([0.05, 0.1, 1.2, -0.1, 0.2, 0.05])
    indices, _ = architecture_indices(base, platform, points, pose, 1.0)
    assert np.allclose(indices.sigma_M, _svd(reference.pose_M(base, platform, points, pose)), rtol=1e-10)
    assert np.allclose(indices.sigma_J, _svd(reference.pose_J(base, platform, pose, 1.0)), rtol=1e-10)
    with pytest.raises(ValueError, match="one plane"):
        architecture_indices(base, platform + np.linspace(0, 0.1, 6)[:, None] * [0, 0, 1], points, pose, 1.0)


@pytest.mark.parametrize("edge", [1.0, 0.4, 3.0])
def test_cubic_configuration_JtJ_at_cube_centre(edge):
    base, platform, height = reference.cubic_configuration(edge)
    pose = [0.0, 0.0, height, 0.0, 0.0, 0.0]
    J = np.array(
        general_model()(base=base, platform=platform, points=platform[[0, 2, 4], :2], pose=pose, length=1.0)["J"]
    )
    # Geng and Haynes: legs along cube edges, L = 1.
    expected = np.diag([2.0, 2.0, 2.0, edge**2 / 2, edge**2 / 2, 2 * edge**2])
    assert np.allclose(J.T @ J, expected, atol=1e-12 * max(1, edge**2))
    indices, legs = architecture_indices(base, platform, architecture_points(platform), pose, 1.0)
    assert np.allclose(legs, edge)
    assert np.allclose(indices.sigma_J, np.sort(np.sqrt(np.diag(expected)))[::-1], rtol=1e-12)
    # the platform joints are at z = D / (2 sqrt 3) in the platform frame; M must still be exact
    assert np.allclose(indices.sigma_M, _svd(reference.pose_M(base, platform, platform[[0, 2, 4], :2], pose)))


def test_joint_angles_match_arccos(rng):
    design = DESIGNS["irregular"]
    offsets = _random_offsets(rng, 20, 0.3, 30.0)
    result = evaluate_over_poses(design, offsets)
    base, platform = reference.joints(design)
    for row, offset in enumerate(offsets):
        base_angles, platform_angles = reference.joint_angles_deg(base, platform, offset + [0, 0, design[4], 0, 0, 0])
        assert np.allclose(result.base_angle_deg[row], base_angles, atol=1e-9)
        assert np.allclose(result.platform_angle_deg[row], platform_angles, atol=1e-9)
    assert result.max_base_angle_deg == pytest.approx(result.base_angle_deg.max())
    # at the neutral pose the platform normal is z: both angles agree
    neutral = evaluate_over_poses(design, np.zeros((1, 6)))
    assert np.allclose(neutral.base_angle_deg, neutral.platform_angle_deg)


def test_stroke_ratio_and_leg_range_from_reference_lengths():
    design = DESIGNS["fig4c"]
    workspace = Workspace(translation={"z": (-0.3, 0.2), "x": (-0.1, 0.1)}, rotation_deg={"pitch": (-8, 8)})
    offsets = sample_offsets(workspace)
    result = evaluate_over_poses(design, offsets)
    base, platform = reference.joints(design)
    lengths = np.array(
        [np.linalg.norm(reference.leg_vectors(base, platform, o + [0, 0, design[4], 0, 0, 0]), axis=1) for o in offsets]
    )
    assert np.allclose(result.leg_range[:, 0], lengths.min(axis=0), rtol=1e-12)
    assert np.allclose(result.leg_range[:, 1], lengths.max(axis=0), rtol=1e-12)
    assert np.allclose(result.stroke_ratio, lengths.max(axis=0) / lengths.min(axis=0), rtol=1e-12)
    assert result.base_radius == pytest.approx(reference.hexagon(design[0], design[1])[0])


def _segments_cases(rng):
    cases = [rng.normal(size=(4, 3)) for _ in range(40)]
    p0, p1 = np.array([0.0, 0, 0]), np.array([1.0, 0, 0])
    cases += [
        np.array([p0, p1, [0.2, 1, 0], [0.9, 1, 0]]),  # parallel, overlapping
        np.array([p0, p1, [1.5, 1, 0], [2.5, 1, 0]]),  # parallel, apart along the axis
        np.array([p0, p1, [0.5, -1, 0], [0.5, 1, 0]]),  # crossing
        np.array([p0, p1, [1.0, 0, 0], [1.0, 2, 5]]),  # touching at an end
        np.array([p0, p1, [0.3, 0.5, 2], [0.3, 0.5, 2]]),  # second segment a point
        np.array([[2.0, 1, 1], [2.0, 1, 1], p0, p1]),  # first segment a point
        np.array([p0, p1, [-1.0, 0.5, 0.5], [-1.0, 0.2, -3]]),  # closest beyond p0
    ]
    return cases


def test_segment_distance_matches_dense_sampling(rng):
    cases = _segments_cases(rng)
    exact = segment_distance(*np.array(cases).transpose(1, 0, 2))
    for case, value in zip(cases, exact):
        sampled = reference.segment_distance_sampled(*case, count=501)
        scale = np.linalg.norm(case[1] - case[0]) + np.linalg.norm(case[3] - case[2])
        # each closest point is within half a sample spacing of a sample: the sampled distance
        # overestimates by at most scale / (2 * 500); the exact one is never above it
        assert value <= sampled + 1e-12
        assert sampled - value <= scale / 1000 + 1e-12


def test_leg_clearance_is_the_least_pair_distance(rng):
    design = DESIGNS["irregular"]
    offsets = _random_offsets(rng, 3, 0.3, 20.0)
    result = evaluate_over_poses(design, offsets)
    base, platform = reference.joints(design)
    for row, offset in enumerate(offsets):
        joints = reference.world_joints(platform, offset + [0, 0, design[4], 0, 0, 0])
        sampled = min(
            reference.segment_distance_sampled(base[i], joints[i], base[j], joints[j], count=401)
            for i in range(6)
            for j in range(i + 1, 6)
        )
        longest = np.linalg.norm(joints - base, axis=1).max()
        assert result.clearance[row] <= sampled + 1e-12
        assert sampled - result.clearance[row] <= 2 * longest / (2 * 400) + 1e-12
        assert leg_clearance(base, joints) == pytest.approx(result.clearance[row], rel=1e-12)
    # a triangular platform makes two legs share a joint: clearance 0
    assert evaluate_over_poses(DESIGNS["fig4a"], offsets).min_clearance == pytest.approx(0.0, abs=1e-12)


def test_more_poses_than_one_chunk_agree_with_one_pose_at_a_time(rng):
    offsets = _random_offsets(rng, CHUNK + 37)
    design = DESIGNS["irregular"]
    together = evaluate_over_poses(design, offsets, ThreePoints(joints=(2, 3, 6)), length=1.0)
    for row in (0, CHUNK - 1, CHUNK, CHUNK + 36):
        alone = evaluate_over_poses(design, offsets[row : row + 1], ThreePoints(joints=(2, 3, 6)), length=1.0)
        assert together.cond_M[row] == pytest.approx(alone.cond_M[0], rel=1e-13)
        assert together.cond_J[row] == pytest.approx(alone.cond_J[0], rel=1e-13)
        assert np.allclose(together.leg_lengths[row], alone.leg_lengths[0], rtol=1e-14)


def test_singular_poses_are_inf_and_null_in_json():
    result = evaluate_over_poses([2.0, 0.5, 0.0, 0.0, 1.0], np.zeros((2, 6)))  # zero-size platform
    assert np.all(np.isinf(result.cond_M))
    record = json.loads(json.dumps(result.to_json(per_pose=True), allow_nan=False))
    assert record["worst_cond_M"] is None and record["conditioning_index"] == 0.0
    assert record["worst_cond_J"] is None  # no length given
    design = DESIGNS["fig4a"]
    flat = evaluate_over_poses(design, np.array([[0, 0, -design[4], 0, 0, 0]]))  # platform in the base plane
    assert flat.worst_cond_M == math.inf


def test_bad_input_is_a_value_error():
    with pytest.raises(ValueError, match="offsets"):
        evaluate_over_poses(DESIGNS["fig4a"], np.zeros((3, 5)))
    with pytest.raises(ValueError, match=">= 0"):
        evaluate_over_poses([1, -1, 1, 0, 1], np.zeros((1, 6)))
    base, platform, points = reference.general_architecture()
    with pytest.raises(ValueError, match="collinear"):
        architecture_indices(base, platform, [[0, 0], [1, 1], [2, 2]], [0, 0, 1, 0, 0, 0], 1.0)
    with pytest.raises(ValueError, match="six"):
        architecture_indices(base[:5], platform, points, [0, 0, 1, 0, 0, 0], 1.0)
