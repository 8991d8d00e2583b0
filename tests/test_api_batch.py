"""evaluate_designs and evaluate_designs_over_poses against an independent numpy model
(tests/reference.py) and against the one-design functions, pair by pair."""

import numpy as np
import pytest
import reference

import stewart_opt as so

RNG = np.random.default_rng(7)
DESIGNS = RNG.uniform(0.2, 3.0, size=(300, 5))
FIG4A = [3.464, 0.0, 1.732, 0.0, 1.732]


def _reference_pose_sigma(design, pose, length):
    base, platform = reference.joints(design)
    points = platform[[0, 2, 4], :2]
    sigma_M = np.linalg.svd(reference.pose_M(base, platform, points, pose), compute_uv=False)
    sigma_J = np.linalg.svd(reference.pose_J(base, platform, pose, length), compute_uv=False)
    return sigma_M, sigma_J


def test_neutral_pose_values_are_the_reference_svd_of_M_and_J():
    batch = so.evaluate_designs(DESIGNS)
    assert batch.cond_M.shape == (len(DESIGNS),) and batch.sigma_M.shape == (len(DESIGNS), 9)
    for row, design in enumerate(DESIGNS[:60]):
        sigma = reference.singular_values(design)
        radius = reference.hexagon(design[2], design[3])[0]
        sigma_J = np.linalg.svd(reference.classical_J(design, radius), compute_uv=False)
        np.testing.assert_allclose(batch.sigma_M[row], sigma, rtol=1e-9, atol=1e-12 * sigma[0])
        np.testing.assert_allclose(batch.sigma_J[row], sigma_J, rtol=1e-9, atol=1e-12 * sigma_J[0])
        assert batch.cond_M[row] == pytest.approx(sigma[0] / sigma[-1], rel=1e-8)
        assert batch.det_M[row] == pytest.approx(np.prod(sigma), rel=1e-8)


def test_poses_give_designs_by_poses_and_match_the_reference():
    poses = np.array([[0.1, -0.05, 1.4, 0.1, -0.05, 0.2], [0.0, 0.0, 2.0, 0.0, 0.0, -0.3]])
    batch = so.evaluate_designs(DESIGNS[:20], poses, length=1.5)
    assert batch.cond_M.shape == (20, 2) and batch.sigma_J.shape == (20, 2, 6)
    for row, design in enumerate(DESIGNS[:20]):
        for column, pose in enumerate(poses):
            sigma_M, sigma_J = _reference_pose_sigma(design, pose, 1.5)
            np.testing.assert_allclose(batch.sigma_M[row, column], sigma_M, rtol=1e-9, atol=1e-12 * sigma_M[0])
            np.testing.assert_allclose(batch.sigma_J[row, column], sigma_J, rtol=1e-9, atol=1e-12 * sigma_J[0])


def test_every_pair_equals_evaluate_design_including_degenerate_designs():
    designs = np.vstack(
        [DESIGNS[:40], [FIG4A, [0, 0, 1, 0, 1], [1, 0.5, 0, 0, 1], [1, 1, 1, 1, 0], [2.0, 0.0, 2.0, 0.0, 1e-300]]]
    )
    pose = [0.05, 0.0, 1.2, 0.0, 0.1, 0.0]
    for batch, poses in ((so.evaluate_designs(designs), None), (so.evaluate_designs(designs, pose), pose)):
        for row, design in enumerate(designs):
            one = so.evaluate_design(design, pose_rad=poses)
            assert (batch.singular[row], batch.reason[row]) == (one.singular, one.reason), row
            for name in ("cond_M", "cond_J"):
                value, expected = getattr(batch, name)[row], getattr(one, name)
                assert value == expected or abs(value - expected) <= 1e-12 * abs(expected), (row, name)
            for name in ("sigma_M", "sigma_J"):
                expected = getattr(one, name)
                if expected is None:
                    assert np.all(np.isnan(getattr(batch, name)[row])), (row, name)
                else:
                    np.testing.assert_allclose(getattr(batch, name)[row], expected, rtol=0, atol=1e-12 * expected[0])


def test_a_table_of_designs_is_read_by_its_columns_and_to_frame_names_them_as_load_results():
    pandas = pytest.importorskip("pandas")
    table = pandas.DataFrame(DESIGNS[:5], columns=so.DESIGN_NAMES).assign(cost="x")
    frame = so.evaluate_designs(table).to_frame()
    assert list(frame.columns[:5]) == list(so.DESIGN_NAMES)
    assert {"cond_M", "cond_J", "det_M", "min_sigma_M", "singular", "sigma_M_9", "sigma_J_6"} <= set(frame.columns)
    np.testing.assert_array_equal(frame["cond_M"], so.evaluate_designs(DESIGNS[:5]).cond_M)


def test_blocks_bound_the_memory_and_keep_every_value(monkeypatch):
    """A batch larger than a block gives the same values as one block."""
    from stewart_opt.model import batch as batch_module

    whole = so.evaluate_designs(DESIGNS)
    monkeypatch.setattr(batch_module, "BLOCK", 64)
    np.testing.assert_array_equal(so.evaluate_designs(DESIGNS).sigma_M, whole.sigma_M)


def test_designs_over_poses_equal_evaluate_over_poses_and_the_reference():
    box = so.Workspace(translation={"x": (-0.2, 0.2)}, rotation_deg={"roll": (-10, 10), "yaw": (0, 30)})
    offsets = box.sample_offsets_rad()
    many = so.evaluate_designs_over_poses(DESIGNS[:15], offsets, length=1.2)
    for row, design in enumerate(DESIGNS[:15]):
        one = so.evaluate_over_poses(design, offsets, length=1.2, clearance=False)
        for name in ("cond_M", "min_sigma_M", "cond_J", "leg_lengths"):
            np.testing.assert_array_equal(getattr(many, name)[row], getattr(one, name))
        assert many.worst_cond_M[row] == one.worst_cond_M
    design, offset = DESIGNS[3], offsets[-1]
    pose = offset + [0, 0, design[4], 0, 0, 0]
    sigma_M, _ = _reference_pose_sigma(design, pose, 1.2)
    assert many.cond_M[3, -1] == pytest.approx(sigma_M[0] / sigma_M[-1], rel=1e-8)


def test_poses_in_degrees_are_the_same_poses_as_in_radians():
    poses_deg = np.array([[0.1, 0.0, 1.4, 5.0, -3.0, 30.0], [0.0, 0.05, 1.6, 0.0, 10.0, 0.0]])
    poses_rad = np.column_stack([poses_deg[:, :3], np.radians(poses_deg[:, 3:])])
    in_degrees = so.evaluate_designs(DESIGNS[:10], poses_deg=poses_deg)
    np.testing.assert_array_equal(in_degrees.cond_M, so.evaluate_designs(DESIGNS[:10], poses_rad).cond_M)
    one = so.evaluate_design(DESIGNS[0], pose_deg=poses_deg[0])
    sigma_M, _ = _reference_pose_sigma(DESIGNS[0], poses_rad[0], 1.0)
    assert one.cond_M == pytest.approx(sigma_M[0] / sigma_M[-1], rel=1e-9)
