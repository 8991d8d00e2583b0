"""The workspace API speaks degrees, as configs and JSON do; radians only under names that say so."""

import numpy as np
import pytest
import reference

import stewart_opt as so

BOX = so.Workspace(translation={"x": (-0.1, 0.1)}, rotation_deg={"roll": (-5, 5), "yaw": (0, 30)}, verify_grid=3)
DESIGN = [2.0, 0.5, 1.7, 0.3, 1.0]


def test_samples_and_grids_are_in_degrees_and_the_rad_forms_in_radians():
    samples = BOX.sample_offsets()
    assert set(samples[:, 5]) == {0.0, 30.0} and set(samples[:, 3]) == {-5.0, 0.0, 5.0}
    assert set(BOX.verify_offsets()[:, 5]) == {0.0, 15.0, 30.0}
    assert BOX.grid_offsets(4).shape == (4**3, 6)
    np.testing.assert_allclose(BOX.sample_offsets_rad()[:, 3:], np.radians(samples[:, 3:]), rtol=1e-15)
    np.testing.assert_array_equal(BOX.verify_offsets_rad()[:, :3], BOX.verify_offsets()[:, :3])


def test_indices_over_poses_give_offsets_and_worst_pose_in_degrees():
    indices = so.evaluate_over_poses(DESIGN, offsets_deg=BOX.verify_offsets())
    same = so.evaluate_over_poses(DESIGN, BOX.verify_offsets_rad())
    np.testing.assert_allclose(indices.cond_M, same.cond_M, rtol=1e-13)
    np.testing.assert_allclose(indices.offsets, BOX.verify_offsets(), rtol=1e-13, atol=1e-15)
    worst = indices.worst_pose
    record = indices.to_json()["worst_pose"]
    assert [record[axis] for axis in ("x", "y", "z", "roll", "pitch", "yaw")] == pytest.approx(list(worst), abs=1e-12)
    assert indices.worst_pose_rad[3:] == pytest.approx(np.radians(worst[3:]), rel=1e-14)
    # the worst pose's cond(M) from the reference model, at the offset read in degrees
    base, platform = reference.joints(DESIGN)
    pose = np.concatenate([worst[:3] + [0, 0, DESIGN[4]], np.radians(worst[3:])])
    sigma = np.linalg.svd(reference.pose_M(base, platform, platform[[0, 2, 4], :2], pose), compute_uv=False)
    assert indices.worst_cond_M == pytest.approx(sigma[0] / sigma[-1], rel=1e-9)


def test_a_workspace_solve_reports_its_worst_pose_in_degrees():
    solver = so.WorkspaceSolver("worst_condition_number", BOX)
    result = solver.solve(DESIGN)
    assert result.success and set(result.worst_pose) == {"x", "y", "z", "roll", "pitch", "yaw"}
    # on the samples or the verify grid: yaw one of its levels in degrees (JSON's conversion from radians)
    assert min(abs(result.worst_pose["yaw"] - level) for level in (0.0, 15.0, 30.0)) <= 1e-12
    assert -5.0 - 1e-12 <= result.worst_pose["roll"] <= 5.0 + 1e-12
    assert result.jacobian == "M" and result.to_json()["jacobian"] == "M"
