"""`stewart-opt evaluate --architecture` and `evaluate --design --workspace`, against tests/reference.py."""

import itertools
import json
import math
import subprocess
import sys

import numpy as np
import pytest
import reference
import yaml

from stewart_opt.cli import main

FIG4A = [3.464, 0.0, 1.732, 0.0, 1.732]


def _architecture_file(tmp_path, base, platform, name="arch.yaml", **extra):
    path = tmp_path / name
    document = {"base": np.asarray(base).tolist(), "platform": np.asarray(platform).tolist(), **extra}
    path.write_text(yaml.safe_dump(document))
    return path


def _run_json(capsys, *args):
    code = main(["evaluate", *args, "--json"])
    out, err = capsys.readouterr()
    assert code == 0, err
    return json.loads(out)


def _svd(matrix):
    return np.linalg.svd(matrix, compute_uv=False)


def test_general_architecture_at_a_pose_matches_reference(tmp_path, capsys):
    base, platform, points = reference.general_architecture()
    # T given as coordinates in units of the platform radius (largest joint distance from the axis)
    radius = np.max(np.linalg.norm(platform[:, :2], axis=1))
    path = _architecture_file(
        tmp_path, base[:, :2], platform[:, :2], three_points={"coordinates": (points / radius).tolist()}
    )
    pose_text = "x=0.1,y=-0.15,z=1.4,roll=7,pitch=-4,yaw=12"
    record = _run_json(capsys, "--architecture", str(path), "--pose", pose_text, "--length", "1.3")
    pose = np.array([0.1, -0.15, 1.4, math.radians(7), math.radians(-4), math.radians(12)])
    sigma_M = _svd(reference.pose_M(base, platform, points, pose))
    sigma_J = _svd(reference.pose_J(base, platform, pose, 1.3))
    assert np.allclose(record["sigma_M"], sigma_M, rtol=1e-10)
    assert np.allclose(record["sigma_J"], sigma_J, rtol=1e-10)
    assert record["cond_M"] == pytest.approx(sigma_M[0] / sigma_M[-1], rel=1e-10)
    assert record["cond_J"] == pytest.approx(sigma_J[0] / sigma_J[-1], rel=1e-10)
    legs = np.linalg.norm(reference.leg_vectors(base, platform, pose), axis=1)
    assert np.allclose(record["leg_lengths"], legs, rtol=1e-12)
    base_angles, platform_angles = reference.joint_angles_deg(base, platform, pose)
    assert np.allclose(record["base_angle_deg"], base_angles, atol=1e-9)
    assert np.allclose(record["platform_angle_deg"], platform_angles, atol=1e-9)
    assert record["pose"]["yaw"] == pytest.approx(12.0)


def test_semi_regular_joints_as_an_architecture_give_the_design_indices(tmp_path, capsys):
    base, platform = reference.joints(FIG4A)
    path = _architecture_file(tmp_path, base[:, :2], platform[:, :2])
    as_architecture = _run_json(capsys, "--architecture", str(path), "--pose", f"z={FIG4A[4]}")
    as_design = _run_json(capsys, "--design", "a1=3.464,a2=0,b1=1.732,b2=0,zp=1.732")
    sigma = reference.singular_values(FIG4A)
    assert np.allclose(as_architecture["sigma_M"], sigma, rtol=1e-10)
    assert as_architecture["cond_M"] == pytest.approx(as_design["cond_M"], rel=1e-10)
    # default L is the platform radius, as for a design
    assert as_architecture["cond_J"] == pytest.approx(as_design["cond_J"], rel=1e-10)


def test_cubic_architecture_has_the_closed_form_singular_values_of_J(tmp_path, capsys):
    edge = 2.0
    base, platform, height = reference.cubic_configuration(edge)
    path = _architecture_file(tmp_path, base[:, :2], platform)  # platform rows [x, y, z], z = D / (2 sqrt 3)
    record = _run_json(capsys, "--architecture", str(path), "--pose", f"z={height!r}", "--length", "1")
    expected = np.sort(np.sqrt([2, 2, 2, edge**2 / 2, edge**2 / 2, 2 * edge**2]))[::-1]
    assert np.allclose(record["sigma_J"], expected, rtol=1e-12)
    assert np.allclose(record["leg_lengths"], edge)
    assert record["leg_clearance"] == pytest.approx(0.0, abs=1e-12)  # legs meet in pairs at the joints


def _grid(ranges, levels):
    axes = [np.array([low]) if low == high else np.linspace(low, high, levels) for low, high in ranges]
    return np.array(list(itertools.product(*axes)))


def test_design_over_a_workspace_matches_reference(tmp_path, capsys):
    config = tmp_path / "ws.yaml"
    config.write_text(
        "workspace:\n"
        "  translation: {x: [-0.2, 0.2], z: [-0.3, 0.1]}\n"
        "  rotation_deg: {roll: [-8, 8], yaw: [-12, 12]}\n"
        "  verify: {grid: 3}\n"
        "three_points: {joints: [2, 4, 6]}\n"
        "length: 1.5\n"
    )
    design = [2.4495, 0.0, 1.414, 0.518, 1.0]
    record = _run_json(capsys, "--design", "a1=2.4495,a2=0,b1=1.414,b2=0.518,zp=1", "--workspace", str(config))
    ranges = [(-0.2, 0.2), (0, 0), (-0.3, 0.1), (math.radians(-8), math.radians(8)), (0, 0)]
    ranges.append((math.radians(-12), math.radians(12)))
    corners = [np.zeros(6)] + [np.array(v) for v in itertools.product(*[sorted({a, b}) for a, b in ranges])]
    offsets = np.unique(np.vstack([corners, _grid(ranges, 3)]), axis=0)
    base, platform = reference.joints(design)
    points = platform[[1, 3, 5], :2]
    conds, conds_J, legs = [], [], []
    for offset in offsets:
        pose = offset + [0, 0, design[4], 0, 0, 0]
        sigma = _svd(reference.pose_M(base, platform, points, pose))
        sigma_J = _svd(reference.pose_J(base, platform, pose, 1.5))
        conds.append(sigma[0] / sigma[-1])
        conds_J.append(sigma_J[0] / sigma_J[-1])
        legs.append(np.linalg.norm(reference.leg_vectors(base, platform, pose), axis=1))
    conds, legs = np.array(conds), np.array(legs)
    summary = record["all"]
    assert summary["poses"] == len(offsets) and record["samples"]["poses"] == 1 + 16
    assert summary["worst_cond_M"] == pytest.approx(conds.max(), rel=1e-10)
    assert summary["mean_cond_M"] == pytest.approx(conds.mean(), rel=1e-10)
    assert summary["conditioning_index"] == pytest.approx(np.mean(1 / conds), rel=1e-10)
    assert summary["worst_cond_J"] == pytest.approx(max(conds_J), rel=1e-10)
    # symmetric designs tie at several poses: the reported one must attain the maximum
    reported = summary["worst_pose"]
    worst = np.array(
        [reported[k] for k in ("x", "y", "z")] + [math.radians(reported[k]) for k in ("roll", "pitch", "yaw")]
    )
    assert np.min(np.abs(offsets - worst).max(axis=1)) < 1e-12
    sigma = _svd(reference.pose_M(base, platform, points, worst + [0, 0, design[4], 0, 0, 0]))
    assert sigma[0] / sigma[-1] == pytest.approx(conds.max(), rel=1e-10)
    assert np.allclose(summary["leg_range"], np.stack([legs.min(0), legs.max(0)], axis=1), rtol=1e-12)
    assert np.allclose(summary["stroke_ratio"], legs.max(0) / legs.min(0), rtol=1e-12)
    assert summary["base_radius"] == pytest.approx(reference.hexagon(design[0], design[1])[0])


def test_workspace_table_is_readable():
    config_text = "workspace: {translation: {z: [-0.2, 0.2]}, verify: {grid: 3}}\n"
    result = subprocess.run(
        [sys.executable, "-m", "stewart_opt.cli", "evaluate", "--design", "a1=2,a2=0.7321,b1=1.7321,b2=0,zp=1",
         "--workspace", "/dev/stdin"],
        input=config_text, capture_output=True, text=True,
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    for text in ("worst cond(M)", "at offset", "conditioning index", "leg 6", "max joint angle", "min leg clearance"):
        assert text in result.stdout


def _bad(tmp_path, capsys, args, expected):
    code = main(["evaluate", *args])
    err = capsys.readouterr().err
    assert code == 2
    assert "Traceback" not in err
    assert len(err.strip().splitlines()) == 1, err
    assert expected in err, err
    return err


GOOD_BASE = [[2.0 * math.cos(a), 2.0 * math.sin(a)] for a in np.radians([0, 40, 120, 160, 240, 280])]
GOOD_PLATFORM = [[math.cos(a), math.sin(a)] for a in np.radians([-40, 80, 80, 200, 200, 320])]

ARCHITECTURE_CASES = {
    "five base joints": ({"base": GOOD_BASE[:5], "platform": GOOD_PLATFORM}, "base: expected six"),
    "joint of four numbers": ({"base": GOOD_BASE, "platform": GOOD_PLATFORM[:5] + [[0, 0, 0, 0]]}, "platform[5]"),
    "non-finite joint": ({"base": GOOD_BASE[:5] + [[".nan", 0]], "platform": GOOD_PLATFORM}, "base[5]"),
    "unknown key": ({"base": GOOD_BASE, "platform": GOOD_PLATFORM, "platfrom": []}, "platfrom: unknown key"),
    "missing platform": ({"base": GOOD_BASE}, "platform: missing"),
    "platform not planar": (
        {"base": GOOD_BASE, "platform": [p + [0.1 * i] for i, p in enumerate(GOOD_PLATFORM)]},
        "one plane",
    ),
    "collinear joints for T": (
        {"base": GOOD_BASE, "platform": GOOD_PLATFORM, "three_points": {"joints": [2, 3, 1]}},
        "three_points.joints",
    ),
    "bad three points": (
        {"base": GOOD_BASE, "platform": GOOD_PLATFORM, "three_points": {"joints": [1, 1, 2]}},
        "three_points",
    ),
}


@pytest.mark.parametrize("case", sorted(ARCHITECTURE_CASES))
def test_bad_architecture_file_is_one_line_exit_2(case, tmp_path, capsys):
    document, expected = ARCHITECTURE_CASES[case]
    path = tmp_path / "arch.yaml"
    path.write_text(yaml.safe_dump(document).replace("'.nan'", ".nan"))
    err = _bad(tmp_path, capsys, ["--architecture", str(path), "--pose", "z=1"], expected)
    assert str(path) in err


def test_bad_options_are_one_line_exit_2(tmp_path, capsys):
    path = _architecture_file(tmp_path, GOOD_BASE, GOOD_PLATFORM)
    _bad(tmp_path, capsys, ["--architecture", str(path)], "--pose: missing")
    _bad(tmp_path, capsys, ["--architecture", str(path), "--pose", "z=1,tilt=3"], "unknown pose coordinate 'tilt'")
    _bad(tmp_path, capsys, ["--architecture", str(path), "--pose", "z=high"], "--pose")
    _bad(tmp_path, capsys, ["--architecture", str(path), "--pose", "z=1", "--length", "-1"], "--length")
    _bad(tmp_path, capsys, ["--architecture", str(tmp_path / "none.yaml"), "--pose", "z=1"], "file not found")
    (tmp_path / "broken.yaml").write_text("base: [[1, 2]\n")
    _bad(tmp_path, capsys, ["--architecture", str(tmp_path / "broken.yaml"), "--pose", "z=1"], "malformed YAML")
    design = ["--design", "a1=2,a2=0.7,b1=1.7,b2=0,zp=1"]
    no_workspace = tmp_path / "plain.yaml"
    no_workspace.write_text("name: x\n")
    _bad(tmp_path, capsys, design + ["--workspace", str(no_workspace)], "workspace: missing")
    reversed_range = tmp_path / "reversed.yaml"
    reversed_range.write_text("workspace: {translation: {x: [0.2, -0.2]}}\n")
    _bad(tmp_path, capsys, design + ["--workspace", str(reversed_range)], "workspace.translation.x")
    good = tmp_path / "good.yaml"
    good.write_text("workspace: {translation: {x: [-0.2, 0.2]}}\n")
    _bad(tmp_path, capsys, design + ["--workspace", str(good), "--pose", "z=1"], "--pose")
    _bad(tmp_path, capsys, ["--architecture", str(path), "--pose", "z=1", "--workspace", str(good)], "--workspace")
