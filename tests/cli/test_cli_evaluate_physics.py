"""`evaluate --config` (physical indices) and `--offset`, as a user runs them, against tests/reference.py."""

import json
import subprocess
import sys

import numpy as np
import pytest
import reference

from stewart_opt.cli import main

DESIGN = [2.0, 0.5, 1.0, 0.5, 1.2]
DESIGN_TEXT = "a1=2,a2=0.5,b1=1,b2=0.5,zp=1.2"
PHYSICS = """physics:
  unit_m: 0.1
  gravity_m_s2: 9.81
  payload: {mass_kg: 10, com: [0.02, 0, 0.3], inertia_kgm2: [0.05, 0.06, 0.08]}
  wrenches: [[5, 0, 0, 0, 0, 1], [0, -3, 2, 0.4, 0, 0]]
  leg_stiffness_N_per_m: 2.0e7
"""
WORKSPACE = """workspace:
  translation: {x: [-0.1, 0.1], z: [-0.1, 0.1]}
  rotation_deg: {roll: [-5, 5]}
  verify: {grid: 3}
"""


@pytest.fixture
def stewart_opt(capsys):
    """The command in this process (main, as the console script calls it): (exit status, stdout, stderr)."""

    def run(*args):
        code = main(list(args))
        out, err = capsys.readouterr()
        return subprocess.CompletedProcess(args, code, out, err)

    return run


@pytest.fixture(scope="module")
def config(tmp_path_factory):
    path = tmp_path_factory.mktemp("physics") / "physics.yaml"
    path.write_text(PHYSICS + WORKSPACE)
    return path


def _reference_physics(pose):
    base, platform = reference.joints(DESIGN)
    return reference.physics_reference(
        base,
        platform,
        pose,
        0.1,
        9.81,
        10.0,
        [0.02, 0, 0.3],
        np.diag([0.05, 0.06, 0.08]),
        [[5, 0, 0, 0, 0, 1], [0, -3, 2, 0.4, 0, 0]],
        2e7,
    )


def test_offset_is_about_the_neutral_pose_and_both_are_shown(config, stewart_opt):
    result = stewart_opt(
        "evaluate", "--design", DESIGN_TEXT, "--offset", "x=0.05,roll=3", "--config", str(config), "--json"
    )
    assert result.returncode == 0, result.stderr
    record = json.loads(result.stdout)
    assert record["pose"]["z"] == pytest.approx(1.2) and record["pose"]["x"] == pytest.approx(0.05)
    assert record["offset"]["z"] == pytest.approx(0.0) and record["offset"]["roll"] == pytest.approx(3.0)
    pose = np.array([0.05, 0, 1.2, np.radians(3.0), 0, 0])
    base, platform = reference.joints(DESIGN)
    sigma = np.linalg.svd(reference.pose_M(base, platform, platform[[0, 2, 4], :2], pose), compute_uv=False)
    assert record["cond_M"] == pytest.approx(sigma[0] / sigma[-1], rel=1e-10)
    forces, stiffness, _, frequencies = _reference_physics(pose)
    assert np.allclose(record["leg_forces_N"], forces, rtol=1e-9, atol=1e-9 * np.abs(forces).max())
    assert np.allclose(record["stiffness_SI"], stiffness, rtol=0, atol=1e-9 * np.abs(stiffness).max())
    assert np.allclose(record["natural_frequencies_hz"], frequencies, rtol=1e-9)
    # the same pose given as absolute
    absolute = stewart_opt(
        "evaluate", "--design", DESIGN_TEXT, "--pose", "x=0.05,z=1.2,roll=3", "--config", str(config), "--json"
    )
    assert json.loads(absolute.stdout)["leg_forces_N"] == record["leg_forces_N"]
    table = stewart_opt("evaluate", "--design", DESIGN_TEXT, "--offset", "x=0.05,roll=3", "--config", str(config))
    assert "pose:   x=0.05, y=0, z=1.2, roll=3" in table.stdout
    assert "offset: x=0.05, y=0, z=0, roll=3" in table.stdout
    assert "natural frequencies (Hz)" in table.stdout


def test_workspace_reports_the_worst_force_and_lowest_frequency_over_all_poses(config, stewart_opt):
    result = stewart_opt("evaluate", "--design", DESIGN_TEXT, "--workspace", str(config), "--json")
    assert result.returncode == 0, result.stderr
    record = json.loads(result.stdout)["physics"]
    # every pose of the samples (corners) and the 3-level verify grid, by the reference
    levels = [np.array([-0.1, 0.0, 0.1]), np.array([0.0]), np.array([-0.1, 0.0, 0.1]), np.radians([-5, 0, 5])]
    offsets = [[x, 0, z, roll, 0, 0] for x in levels[0] for z in levels[2] for roll in levels[3]]
    largest, first = [], []
    for offset in offsets:
        forces, _, _, frequencies = _reference_physics(np.array(offset) + [0, 0, 1.2, 0, 0, 0])
        largest.append(np.abs(forces).max())
        first.append(frequencies[0])
    assert record["poses"] == len(offsets)
    assert record["worst_leg_force"]["value_N"] == pytest.approx(max(largest), rel=1e-9)
    assert record["lowest_first_frequency"]["value_hz"] == pytest.approx(min(first), rel=1e-9)
    worst = record["worst_leg_force"]
    assert worst["pose"]["z"] == pytest.approx(worst["offset"]["z"] + 1.2)


@pytest.mark.parametrize(
    "text,key",
    [
        (
            "physics: {unit_m: 0.1, payload: {mass_kg: -1, inertia_kgm2: [1, 1, 1]}, leg_stiffness_N_per_m: 1}\n",
            "physics.payload.mass_kg",
        ),
        ("physics: {unit_m: 0.1, payload: {mass_kg: 1, inertia_kgm2: [1, 1, 1]}}\n", "physics.leg_stiffness_N_per_m"),
        (
            "physics: {unit_m: 0.1, payload: {mass_kg: 1, inertia_kgm2: [1, 1, 3]}, leg_stiffness_N_per_m: 1}\n",
            "physics.payload.inertia_kgm2",
        ),
        ("workspace: {translation: {x: [0, 1]}}\n", "physics"),
    ],
)
def test_bad_physics_is_one_line_naming_file_and_key(tmp_path, stewart_opt, text, key):
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    result = stewart_opt("evaluate", "--design", DESIGN_TEXT, "--config", str(path))
    assert result.returncode == 2
    assert len(result.stderr.strip().splitlines()) == 1 and "Traceback" not in result.stderr
    assert str(path) in result.stderr and f"{key}:" in result.stderr


def test_offset_conflicts_are_clean_errors(config, stewart_opt):
    both = stewart_opt("evaluate", "--design", DESIGN_TEXT, "--offset", "x=0.1", "--pose", "z=1")
    assert both.returncode == 2 and "--offset" in both.stderr
    with_workspace = stewart_opt("evaluate", "--design", DESIGN_TEXT, "--offset", "x=0.1", "--workspace", str(config))
    assert with_workspace.returncode == 2 and "--offset" in with_workspace.stderr
    bad = stewart_opt("evaluate", "--design", DESIGN_TEXT, "--offset", "x=a")
    assert bad.returncode == 2 and "--offset" in bad.stderr and len(bad.stderr.strip().splitlines()) == 1


def test_bad_physics_file_as_a_user_sees_it(tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text("physics: {unit_m: 0, payload: {mass_kg: 1, inertia_kgm2: [1, 1, 1]}, leg_stiffness_N_per_m: 1}\n")
    result = subprocess.run(
        [sys.executable, "-m", "stewart_opt.cli", "evaluate", "--design", DESIGN_TEXT, "--config", str(path)],
        capture_output=True,
        text=True,
    )
    assert result.returncode == 2 and result.stdout == ""
    expected = "physics.unit_m: expected metres per design unit in [1e-06, 1000], got 0"
    assert result.stderr.strip() == f"error: {path}: {expected}"


def test_cubic_architecture_frequencies_in_closed_form(tmp_path, stewart_opt):
    edge, unit, k, m, moments = 2.0, 0.05, 1e6, 3.0, (0.01, 0.012, 0.02)
    base, platform, height = reference.cubic_configuration(edge)
    path = tmp_path / "cube.yaml"
    path.write_text(json.dumps({"base": base[:, :2].tolist(), "platform": platform.tolist()}))
    physics = tmp_path / "physics.yaml"
    physics.write_text(
        f"physics: {{unit_m: {unit}, payload: {{mass_kg: {m}, inertia_kgm2: {list(moments)}}}, "
        f"leg_stiffness_N_per_m: {k}}}\n"
    )
    args = ("evaluate", "--architecture", str(path), "--pose", f"z={height!r}", "--config", str(physics), "--json")
    result = stewart_opt(*args)
    assert result.returncode == 0, result.stderr
    record = json.loads(result.stdout)
    d = edge * unit
    stiffness = k * np.array([2, 2, 2, d**2 / 2, d**2 / 2, 2 * d**2])
    assert np.allclose(np.diag(record["stiffness_SI"]), stiffness, rtol=1e-10)
    expected = np.sort(np.sqrt(stiffness / np.array([m, m, m, *moments]))) / (2 * np.pi)
    assert np.allclose(record["natural_frequencies_hz"], expected, rtol=1e-10)
    # the payload at the cube centre: every leg carries m g / (6 n_z) and n_z = 1 / sqrt(3) for cube edges
    assert np.allclose(record["leg_forces_N"][0], m * 9.81 * np.sqrt(3) / 6, rtol=1e-10)


def test_physical_costs_and_limits_need_physics():
    from stewart_opt.study.config.run_config import parse_config
    from stewart_opt.study.errors import ConfigError

    base = {"random_starts": {"count": 1}, "workspace": {"translation": {"x": [-0.1, 0.1]}}}
    with pytest.raises(ConfigError, match=r"costs\[0\]: worst_leg_force is a physical cost; add a physics key"):
        parse_config(base | {"costs": ["worst_leg_force"]})
    with pytest.raises(ConfigError, match=r"constraints.natural_frequency_hz: needs a physics key"):
        parse_config(base | {"constraints": {"natural_frequency_hz": {"min": 100}}})
    with pytest.raises(ConfigError, match="constraints: constraints are imposed on the workspace's poses"):
        physics = {"unit_m": 0.1, "payload": {"mass_kg": 1, "inertia_kgm2": [1, 1, 1]}, "leg_stiffness_N_per_m": 1}
        parse_config({"random_starts": {"count": 1}, "physics": physics, "constraints": {"leg_force_N": {"max": 5}}})
