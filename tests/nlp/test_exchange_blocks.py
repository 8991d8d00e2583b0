"""The exchange method's pose pool and its J values over many poses, in bounded memory: the
same rows and values as a plain computation (a set of rounded tuples; numpy's SVD per pose)."""

import numpy as np
import reference

from stewart_opt.model.three_points import ThreePoints
from stewart_opt.model.workspace import Workspace, grid_offsets
from stewart_opt.model.workspace_indices import BLOCK
from stewart_opt.nlp.formulations.pose_sets import unique_rows
from stewart_opt.nlp.workspace.verification import pose_values

DESIGN = [2.0, 0.5, 1.0, 0.2, 1.5]


def test_unique_rows_keep_the_first_of_each_in_order():
    rng = np.random.default_rng(3)
    first, second = (rng.integers(-2, 3, size=(n, 6)) * 0.1 for n in (400, 700))
    first[0], second[5] = -0.0, 0.0  # -0 and 0 are one row
    expected, seen = [], set()
    for row in np.vstack([first, second]):
        key = tuple(float(v) + 0.0 for v in np.round(row, 12))
        if key not in seen:
            seen.add(key)
            expected.append(row)
    assert np.array_equal(unique_rows(first, second), np.array(expected))


def test_j_values_across_a_block_boundary_match_numpy_svd():
    workspace = Workspace({"x": (-0.1, 0.1), "z": (-0.1, 0.1)}, {"roll": (-5, 5), "yaw": (-5, 5)})
    offsets = grid_offsets(workspace, 10)  # 10^4 poses: two blocks
    assert len(offsets) > BLOCK
    cond, sigma_min = pose_values(DESIGN, offsets, ThreePoints(), "J", 1.3)
    base, platform = reference.joints(DESIGN)
    for row in (0, BLOCK - 1, BLOCK, len(offsets) - 1):
        pose = offsets[row] + [0, 0, DESIGN[4], 0, 0, 0]
        sigma = np.linalg.svd(reference.pose_J(base, platform, pose, 1.3), compute_uv=False)
        assert np.isclose(cond[row], sigma[0] / sigma[-1], rtol=1e-10)
        assert np.isclose(sigma_min[row], sigma[-1], rtol=1e-10)
