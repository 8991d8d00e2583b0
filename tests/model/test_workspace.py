"""Workspace sampling: counts, corners, degenerate axes, scale and task poses."""

import itertools
import math

import numpy as np
import pytest

from stewart_opt.model.workspace import (
    Workspace,
    absolute_pose,
    grid_offsets,
    offset_record,
    sample_offsets,
    verify_offsets,
)

FULL = Workspace(
    translation={"x": (-0.2, 0.2), "y": (-0.1, 0.3), "z": (-0.2, 0.1)},
    rotation_deg={"roll": (-10, 10), "pitch": (-5, 15), "yaw": (-20, 20)},
)


def _as_set(rows):
    return {tuple(np.round(row, 12)) for row in rows}


def test_corners_are_the_64_vertices_and_the_neutral_offset():
    offsets = sample_offsets(FULL)
    assert offsets.shape == (65, 6)
    assert np.all(offsets[0] == 0.0)
    bounds = [(-0.2, 0.2), (-0.1, 0.3), (-0.2, 0.1)] + [
        (math.radians(a), math.radians(b)) for a, b in ((-10, 10), (-5, 15), (-20, 20))
    ]
    expected = _as_set(itertools.product(*bounds))
    assert _as_set(offsets[1:]) == expected


def test_omitted_and_degenerate_axes_are_fixed():
    workspace = Workspace(translation={"x": (-1.0, 1.0), "z": (0.25, 0.25)}, rotation_deg={"yaw": (-30, 30)})
    offsets = sample_offsets(workspace)
    assert offsets.shape == (4, 6)  # z = 0.25 fixed: the neutral offset is not in the workspace
    assert np.all(offsets[:, 2] == 0.25)  # degenerate z at its value
    assert np.all(offsets[:, [1, 3, 4]] == 0.0)  # omitted y, roll, pitch
    assert _as_set(offsets[:, [0, 5]]) == _as_set(itertools.product((-1, 1), (-math.pi / 6, math.pi / 6)))
    grid = grid_offsets(workspace, 4)
    assert grid.shape == (16, 6)  # z collapsed: 4 levels of x times 4 of yaw
    assert np.all(grid[:, 2] == 0.25)
    assert sorted(set(np.round(grid[:, 0], 12))) == pytest.approx([-1, -1 / 3, 1 / 3, 1])


def test_corner_at_zero_is_not_repeated_and_empty_workspace_is_the_neutral_pose():
    one_sided = Workspace(translation={"z": (0.0, 0.5)})
    assert sample_offsets(one_sided).tolist() == [[0.0] * 6, [0, 0, 0.5, 0, 0, 0]]
    empty = Workspace()
    assert sample_offsets(empty).shape == (1, 6)
    assert grid_offsets(empty, 7).shape == (1, 6)


def test_corners_leave_out_the_neutral_offset_outside_the_box():
    """yaw 80..95 deg does not hold yaw 0: the samples are the workspace's two vertices only."""
    offsets = sample_offsets(Workspace(rotation_deg={"yaw": (80, 95)}))
    assert offsets.shape == (2, 6)
    assert np.allclose(np.degrees(offsets[:, 5]), [80, 95]) and np.all(offsets[:, :5] == 0.0)
    shifted = sample_offsets(Workspace(translation={"x": (0.1, 0.2), "y": (-0.1, 0.1)}))
    assert shifted.shape == (4, 6) and not np.any(np.all(shifted == 0.0, axis=1))


def test_grid_counts_and_verify_grid():
    workspace = Workspace(translation=FULL.translation, rotation_deg=FULL.rotation_deg, samples={"grid": 3})
    offsets = sample_offsets(workspace)
    assert offsets.shape == (3**6, 6)
    assert len(_as_set(offsets)) == 3**6
    assert np.allclose(offsets.min(axis=0), [-0.2, -0.1, -0.2] + list(np.radians([-10, -5, -20])))
    assert np.allclose(offsets.max(axis=0), [0.2, 0.3, 0.1] + list(np.radians([10, 15, 20])))
    assert verify_offsets(workspace).shape == (5**6, 6)
    assert verify_offsets(Workspace(translation={"x": (0, 1)}, verify_grid=9)).shape == (9, 6)


def test_scale_multiplies_ranges_and_task_poses():
    scaled = Workspace(translation=FULL.translation, rotation_deg=FULL.rotation_deg, scale=2.5)
    assert np.allclose(sample_offsets(scaled), 2.5 * sample_offsets(FULL))
    poses = ((0.1, 0.0, -0.05, 5.0, 0.0, -10.0), (0.0, 0.2, 0.0, 0.0, 3.0, 0.0))
    task = Workspace(samples={"poses": poses}, scale=0.5)
    expected = 0.5 * np.array(
        [[0.1, 0, -0.05, math.radians(5), 0, math.radians(-10)], [0, 0.2, 0, 0, math.radians(3), 0]]
    )
    assert np.allclose(sample_offsets(task), expected, rtol=0, atol=1e-15)
    assert np.allclose(sample_offsets(Workspace(samples={"poses": poses}, scale=0.0)), 0.0)


def test_absolute_pose_and_record():
    offsets = sample_offsets(FULL)
    poses = absolute_pose(1.5, offsets)
    assert poses.shape == offsets.shape
    assert np.allclose(poses[:, 2] - offsets[:, 2], 1.5) and np.all(
        poses[:, [0, 1, 3, 4, 5]] == offsets[:, [0, 1, 3, 4, 5]]
    )
    assert absolute_pose(2.0, np.zeros(6)).tolist() == [0, 0, 2, 0, 0, 0]
    record = offset_record([0.1, 0.2, 0.3, math.radians(10), 0, math.radians(-45)])
    assert record == pytest.approx({"x": 0.1, "y": 0.2, "z": 0.3, "roll": 10, "pitch": 0, "yaw": -45})


@pytest.mark.parametrize(
    "kwargs",
    [
        {"translation": {"x": (1.0, -1.0)}},
        {"translation": {"w": (0.0, 1.0)}},
        {"rotation_deg": {"roll": (0.0, math.inf)}},
        {"samples": {"grid": 1}},
        {"samples": "edges"},
        {"samples": {"poses": ((0, 0, 0, 0, 0),)}},
        {"verify_grid": 1},
        {"scale": -1.0},
    ],
)
def test_bad_workspace_is_a_value_error(kwargs):
    with pytest.raises(ValueError):
        Workspace(**kwargs)


def test_workspace_is_hashable_and_round_trips_its_config():
    assert hash(FULL) == hash(Workspace(translation=dict(FULL.translation), rotation_deg=dict(FULL.rotation_deg)))
    config = Workspace(translation={"x": (0, 1)}, samples={"poses": ((0, 0, 0, 1, 2, 3),)}, verify_grid=3).to_config()
    assert config == {
        "translation": {"x": [0.0, 1.0]},
        "rotation_deg": {},
        "samples": {"poses": [[0.0, 0.0, 0.0, 1.0, 2.0, 3.0]]},
        "verify": {"grid": 3},
        "scale": 1.0,
    }
