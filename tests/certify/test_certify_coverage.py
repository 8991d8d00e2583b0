"""What a certification covers: exactly the task poses given, the box and the poses of a mixed
workspace, and a singular pose inside a box found and named. Expected values come from the tests'
own numpy model (reference.py): SVDs at the poses, random samples and a local maximisation."""

import json
import math
import os
import subprocess
import sys
import time

import numpy as np
import pytest
import reference
import yaml
from scipy.optimize import minimize

from stewart_opt.certify import certify_workspace
from stewart_opt.model.workspace import Workspace

#: The constrained cond(M) optimum of configs/workspace_demo.yaml and the Fig. 4 (b) design.
OPTIMUM = [3.1701, 0.2, 1.6234, 0.2, 2.0016]
FIG4B = [2.0, 0.7321, 1.7321, 0.0, 1.0]
TASK_POSES = [[0.3, 0, 0, 0, 0, 0], [-0.3, 0.2, 0.1, 10, 0, 20]]
GAP = 0.01


def _design_text(design) -> str:
    return ",".join(f"{name}={value:g}" for name, value in zip(("a1", "a2", "b1", "b2", "zp"), design))


def _cond(design, offset_deg) -> float:
    """cond(M) by numpy's SVD at an offset [x, y, z, roll, pitch, yaw] (length, degrees)."""
    base, platform = reference.joints(design)
    pose = np.concatenate([offset_deg[:3], np.radians(offset_deg[3:])]) + [0, 0, design[4], 0, 0, 0]
    return float(np.linalg.cond(reference.pose_M(base, platform, platform[[0, 2, 4], :2], pose)))


def _legs(design, offset_deg) -> np.ndarray:
    """Leg lengths (6,) at an offset (length, degrees)."""
    base, platform = reference.joints(design)
    pose = np.concatenate([offset_deg[:3], np.radians(offset_deg[3:])]) + [0, 0, design[4], 0, 0, 0]
    return np.linalg.norm(reference.leg_vectors(base, platform, pose), axis=1)


def _worst_in_box(design, low, high, rng, count=400) -> float:
    """The largest cond(M) over random offsets in [low, high] (degrees) and a local maximisation
    (Nelder-Mead on -cond, clipped to the box) from the three worst of them."""
    low, high = np.asarray(low, float), np.asarray(high, float)
    samples = low + rng.random((count, 6)) * (high - low)
    values = np.array([_cond(design, s) for s in samples])
    worst = float(values.max())
    for start in samples[np.argsort(values)[-3:]]:
        found = minimize(lambda p: -_cond(design, np.clip(p, low, high)), start, method="Nelder-Mead",
                         options={"maxiter": 400, "xatol": 1e-9, "fatol": 1e-12})  # fmt: skip
        worst = max(worst, -float(found.fun))
    return worst


def _cli(arguments, cwd, timeout=120) -> tuple[int, str, str, float]:
    """(exit status, stdout, stderr, seconds) of `stewart-opt ARGUMENTS` in a new interpreter."""
    started = time.perf_counter()
    done = subprocess.run(
        [sys.executable, "-m", "stewart_opt.cli", *arguments],
        capture_output=True,
        text=True,
        timeout=timeout,
        cwd=cwd,
        env=dict(os.environ, PYTHONDONTWRITEBYTECODE="1"),
    )
    return done.returncode, done.stdout, done.stderr, time.perf_counter() - started


def _file(tmp_path, name, content) -> str:
    path = tmp_path / name
    path.write_text(yaml.safe_dump(content))
    return str(path)


def test_task_poses_are_certified_exactly_where_given():
    result = certify_workspace(OPTIMUM, Workspace(samples={"poses": TASK_POSES}), gap=GAP)
    conds = [_cond(OPTIMUM, np.array(p, float)) for p in TASK_POSES]
    # every pose under the bound (a pose left out would leave its larger cond above it), and tight
    assert max(conds) * (1 - 1e-12) <= result.cond_upper <= max(conds) * (1 + GAP)
    assert result.cond_lower == pytest.approx(max(conds), rel=1e-9)
    # each pose holds an extreme length of some leg: every one of them must be inside the ranges, tightly
    lengths = np.array([_legs(OPTIMUM, np.array(p, float)) for p in TASK_POSES])  # (poses, 6)
    np.testing.assert_allclose(result.leg_length[:, 0], lengths.min(axis=0), rtol=1e-9)
    np.testing.assert_allclose(result.leg_length[:, 1], lengths.max(axis=0), rtol=1e-9)
    assert np.all(result.leg_length[:, 0] <= lengths.min(axis=0)) and np.all(
        result.leg_length[:, 1] >= lengths.max(axis=0)
    )
    assert result.status == "certified" and result.covers == "at the 2 task poses"
    assert "at the 2 task poses" in result.message and "box" not in result.message


def test_a_mixed_workspace_certifies_its_box_and_its_poses(rng):
    # a pose far outside the box: its cond(M) is the largest, and the bound must hold it
    poses = [[0.25, -0.25, 0.2, 15, -15, 10], [0, 0, 0, 0, 0, 0]]
    workspace = Workspace(translation={"x": (-0.05, 0.05)}, rotation_deg={"roll": (-3, 3)}, samples={"poses": poses})
    result = certify_workspace(OPTIMUM, workspace, gap=GAP)
    at_poses = max(_cond(OPTIMUM, np.array(p, float)) for p in poses)
    in_box = _worst_in_box(OPTIMUM, [-0.05, 0, 0, -3, 0, 0], [0.05, 0, 0, 3, 0, 0], rng)
    assert at_poses > in_box  # the poses matter: the box alone would certify less than they reach
    assert max(at_poses, in_box) * (1 - 1e-12) <= result.cond_upper <= max(at_poses, in_box) * (1 + GAP)
    assert result.status == "certified" and result.covers == "over the box and at the 2 task poses"


def test_a_run_on_task_poses_certifies_them_not_the_neutral_pose(tmp_path):
    config = yaml.safe_load(open(os.path.join(os.path.dirname(__file__), "../../configs/workspace_demo.yaml")))
    config.update(
        name="task_poses",
        workspace={"samples": {"poses": TASK_POSES}},
        constraints={"stroke_ratio": 1.3},
        costs=["worst_condition_number"],
        initial_guesses=[config["initial_guesses"][1]],
        certify={"gap": GAP},
    )
    config.pop("random_starts")
    path = _file(tmp_path, "run.yaml", config)
    code, out, err, _ = _cli(["run", path, "--out", str(tmp_path / "out"), "--quiet"], tmp_path, timeout=300)
    assert code == 0, err
    record = json.loads((tmp_path / "out" / "runs.jsonl").read_text().splitlines()[-1])
    design = [record["design"][name] for name in ("a1", "a2", "b1", "b2", "zp")]
    worst = max(_cond(design, np.array(p, float)) for p in TASK_POSES)
    certified = record["certified"]
    assert certified["cond_M"]["upper"] >= worst * (1 - 1e-12)  # not below what the run sampled
    assert certified["covers"] == "at the 2 task poses" and certified["status"] == "certified"
    assert "certified at the 2 task poses" in out and "over the box" not in out


def test_evaluate_says_what_it_certified(tmp_path):
    path = _file(tmp_path, "poses.yaml", {"workspace": {"samples": {"poses": TASK_POSES}}})
    arguments = ["evaluate", "--design", _design_text(OPTIMUM), "--workspace", path, "--certify", "--json"]
    code, out, err, _ = _cli(arguments, tmp_path)
    assert code == 0, err
    certified = json.loads(out)["certified"]
    worst = max(_cond(OPTIMUM, np.array(p, float)) for p in TASK_POSES)
    assert worst * (1 - 1e-12) <= certified["cond_M"]["upper"] <= worst * (1 + GAP)
    assert certified["covers"] == "at the 2 task poses"


def test_a_singular_pose_inside_a_six_axis_box_is_found_and_named(tmp_path):
    """Fig. 4 (b), translations +-0.01, roll and pitch within 1 deg, yaw 85..97 deg: singular at
    yaw 90 deg (its branch and bound alone spent its whole budget there without naming a pose)."""
    ranges = {"x": [-0.01, 0.01], "y": [-0.01, 0.01], "z": [-0.01, 0.01]}
    angles = {"roll": [-1, 1], "pitch": [-1, 1], "yaw": [85, 97]}
    path = _file(
        tmp_path, "w.yaml", {"workspace": {"translation": ranges, "rotation_deg": angles, "verify": {"grid": 2}}}
    )
    code, out, err, seconds = _cli(
        ["evaluate", "--design", _design_text(FIG4B), "--workspace", path, "--certify", "--json"], tmp_path
    )
    assert code == 7, err
    assert seconds <= 10
    certified = json.loads(out)["certified"]
    assert certified["cond_M"]["upper"] is None and certified["status"] == "singular"
    assert certified["singular_found"] is True
    pose = certified["singular_pose"]
    offset = np.array([pose[k] for k in ("x", "y", "z", "roll", "pitch", "yaw")])
    low = np.array([-0.01, -0.01, -0.01, -1, -1, 85])
    high = np.array([0.01, 0.01, 0.01, 1, 1, 97])
    assert np.all(low <= offset) and np.all(offset <= high)
    assert _cond(FIG4B, offset) >= 1e12  # singular by the tests' own SVD
    assert "one lies at offset" in certified["message"]


def test_a_certified_box_holds_every_sampled_and_locally_maximised_pose(rng):
    """Soundness beside the new searches: a regular box is still certified and nothing found beats its bound."""
    workspace = Workspace(rotation_deg={"yaw": (0, 30), "roll": (-5, 5)}, translation={"z": (-0.1, 0.1)})
    result = certify_workspace(FIG4B, workspace, gap=GAP)
    worst = _worst_in_box(FIG4B, [0, 0, -0.1, -5, 0, 0], [0, 0, 0.1, 5, 0, 30], rng)
    assert result.status == "certified" and result.covers == "over the box"
    assert worst * (1 - 1e-12) <= result.cond_upper <= worst * (1 + GAP) + 1e-12
    assert math.isfinite(result.sigma_min_lower) and result.sigma_min_lower > 0
