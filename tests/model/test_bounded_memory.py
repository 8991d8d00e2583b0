"""Large pose sets in bounded memory: the evaluation over poses goes block by block, and a
config whose samples could not fit is refused when it is read. Memory limits are set with
RLIMIT_AS (what `ulimit -v` sets) in a subprocess."""

import subprocess
import sys
import textwrap

import numpy as np
import pytest
import reference

from stewart_opt.model.workspace import Workspace, grid_offsets
from stewart_opt.model.workspace_indices import evaluate_over_poses

#: end-to-end multistarts, processes, signals or clusters: left out of the quick loop
pytestmark = pytest.mark.slow

DESIGN = [2.0, 0.5, 1.0, 0.2, 1.5]
FIVE_AXES = (
    "translation: {x: [-0.1, 0.1], y: [-0.1, 0.1], z: [-0.1, 0.1]}\n  rotation_deg: {roll: [-5, 5], pitch: [-5, 5]}"
)


def _limited(script: str, headroom_mb: int) -> subprocess.CompletedProcess:
    """Run `script` after importing the toolbox, with the address space capped at what the
    process already maps plus `headroom_mb` (so the cap does not depend on the libraries' size)."""
    prelude = textwrap.dedent(
        f"""
        import resource
        from stewart_opt.cli import main as cli_main  # the libraries are mapped before the cap
        size = next(int(l.split()[1]) for l in open("/proc/self/status") if l.startswith("VmSize")) * 1024
        resource.setrlimit(resource.RLIMIT_AS, (size + {headroom_mb} * 2**20, resource.RLIM_INFINITY))
        """
    )
    return subprocess.run(
        [sys.executable, "-c", prelude + textwrap.dedent(script)], capture_output=True, text=True, timeout=120
    )


def test_blocks_agree_with_an_independent_svd_across_block_boundaries():
    from stewart_opt.model.workspace_indices import BLOCK

    workspace = Workspace({"x": (-0.1, 0.1), "z": (-0.1, 0.1)}, {"roll": (-5, 5), "yaw": (-5, 5)})
    offsets = grid_offsets(workspace, 10)  # 10^4 poses: two blocks
    assert len(offsets) > BLOCK
    indices = evaluate_over_poses(DESIGN, offsets)
    base, platform = reference.joints(DESIGN)
    for row in (0, BLOCK - 1, BLOCK, len(offsets) - 1):
        pose = offsets[row] + [0, 0, DESIGN[4], 0, 0, 0]
        sigma = np.linalg.svd(reference.pose_M(base, platform, platform[[0, 2, 4], :2], pose), compute_uv=False)
        assert np.isclose(indices.cond_M[row], sigma[0] / sigma[-1], rtol=1e-10)
        legs = np.linalg.norm(reference.leg_vectors(base, platform, pose), axis=1)
        assert np.allclose(indices.leg_lengths[row], legs, rtol=1e-12)


def test_grid_offsets_are_the_itertools_product():
    import itertools

    from stewart_opt.model.workspace import sample_count

    workspace = Workspace({"x": (-0.1, 0.2), "y": (0.0, 0.0)}, {"pitch": (-3, 5), "yaw": (1, 2)})
    levels = [np.array([0.0]) if lo == hi else np.linspace(lo, hi, 3) for lo, hi in workspace.axis_ranges()]
    assert np.array_equal(grid_offsets(workspace, 3), np.array(list(itertools.product(*levels))))
    assert sample_count(Workspace(workspace.translation, workspace.rotation_deg, {"grid": 4})) == 4**3


def test_evaluate_over_sixty_thousand_poses_in_bounded_memory(tmp_path):
    # 9^5 = 59049 poses (verify grid 9 on five axes): some 500 MB of address space before the
    # evaluation went by blocks (10^5 poses: 900 MB), now well within the 250 MB allowed here
    config = tmp_path / "ws.yaml"
    config.write_text(f"workspace:\n  {FIVE_AXES}\n  verify: {{grid: 9}}\n")
    done = _limited(
        f"""
        import sys
        sys.exit(cli_main(["evaluate", "--design", "a1=2,a2=0.5,b1=1,b2=0.2,zp=1.5",
                                             "--workspace", {str(config)!r}, "--json"]))
        """,
        headroom_mb=250,
    )
    assert done.returncode == 0, done.stderr[-2000:]
    import json

    record = json.loads(done.stdout)
    assert record["all"]["poses"] == 9**5  # the corners and the neutral offset 0 are grid points
    assert 1.0 < record["all"]["worst_cond_M"] < 100.0


def test_samples_that_cannot_fit_are_refused_when_read(tmp_path):
    config = tmp_path / "ws.yaml"
    config.write_text(
        "workspace:\n  translation: {x: [-0.1, 0.1], y: [-0.1, 0.1], z: [-0.1, 0.1]}\n"
        "  rotation_deg: {roll: [-5, 5], pitch: [-5, 5], yaw: [-5, 5]}\n  samples: {grid: 10}\n"
    )
    done = subprocess.run(
        [sys.executable, "-m", "stewart_opt.cli", "evaluate", "--design", "a1=2,a2=0.5,b1=1,b2=0.2,zp=1.5"]
        + ["--workspace", str(config)],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert done.returncode == 2, done.stderr
    assert "workspace.samples" in done.stderr and "1000000 sample poses" in done.stderr
    assert len(done.stderr.strip().splitlines()) == 1
