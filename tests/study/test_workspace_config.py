"""The workspace and constraints keys: resolved values, and every class of bad input as one line, exit 2."""

import math
import textwrap

import numpy as np
import pytest

from stewart_opt.cli import main
from stewart_opt.model.limits import PoseLimits
from stewart_opt.model.workspace import sample_offsets
from stewart_opt.study.config.run_config import load_config
from stewart_opt.study.config.workspace_config import parse_constraints, parse_workspace

GOOD = """
name: tiny
costs: [worst_condition_number, condition_number]
initial_guesses:
  - {name: g, a1: 2.0, a2: 0.5, b1: 1.5, b2: 0.2, zp: 1.0}
workspace:
  translation: {x: [-0.2, 0.2], z: [-0.1, 0.1]}
  rotation_deg: {yaw: [-10, 10]}
  samples: corners
  verify: {grid: 3}
constraints:
  stroke_ratio: 1.6
  leg_length: {min: 0.5, max: 2.5}
  joint_angle_deg: {base: 60, platform: 70}
  base_radius: {max: 3.0}
  leg_clearance: 0.05
"""


def _write(tmp_path, text):
    path = tmp_path / "ws.yaml"
    path.write_text(textwrap.dedent(text))
    return path


def test_good_config_resolves_every_key(tmp_path):
    config = load_config(_write(tmp_path, GOOD + "jacobian: J\nlength: 1.5\n"))
    assert config.costs == ("worst_condition_number", "condition_number")
    assert config.workspace.translation == {"x": (-0.2, 0.2), "z": (-0.1, 0.1)}
    assert config.workspace.verify_grid == 3
    assert sample_offsets(config.workspace).shape == (1 + 8, 6)
    assert config.constraints == PoseLimits(1.6, (0.5, 2.5), (60.0, 70.0), 3.0, 0.05)
    assert config.constraints.active()
    assert (config.jacobian, config.length) == ("J", 1.5)
    resolved = config.to_dict()
    assert resolved["workspace"]["rotation_deg"] == {"yaw": [-10.0, 10.0]}
    assert resolved["constraints"]["joint_angle_deg"] == {"base": 60.0, "platform": 70.0}
    # the resolved form parses back to the same values
    assert parse_workspace(resolved["workspace"], "x") == config.workspace
    assert parse_constraints(resolved["constraints"], "x") == config.constraints


def test_defaults_without_the_new_keys(tmp_path):
    config = load_config(_write(tmp_path, "initial_guesses: [{a1: 2, a2: 0.5, b1: 1.5, b2: 0.2, zp: 1}]\n"))
    assert config.workspace is None and not config.constraints.active()
    assert (config.jacobian, config.length) == ("M", None)
    assert config.to_dict()["constraints"] == {}


def test_task_poses_scale_and_one_sided_angle_limits():
    workspace = parse_workspace({"samples": {"poses": [[0.1, 0, 0, 0, 5, 0]]}, "scale": 2}, "f.yaml")
    assert np.allclose(sample_offsets(workspace), [[0.2, 0, 0, 0, math.radians(10), 0]])
    constraints = parse_constraints({"leg_length": {"min": 1, "max": 2.0}, "joint_angle_deg": {"platform": 45}}, "f")
    assert constraints.leg_length == (1.0, 2.0) and constraints.joint_angle_deg == (None, 45.0)
    assert constraints.to_config() == {"leg_length": {"min": 1.0, "max": 2.0}, "joint_angle_deg": {"platform": 45.0}}


def _ws(text):
    return GOOD.replace("  verify: {grid: 3}\n", "  verify: {grid: 3}\n" + text)


# one case per class of bad input: (yaml, text the error must name)
CASES = {
    "range reversed": (
        GOOD.replace("x: [-0.2, 0.2]", "x: [0.2, -0.2]"),
        "workspace.translation.x: expected low <= high",
    ),
    "rotation reversed": (GOOD.replace("[-10, 10]", "[10, -10]"), "workspace.rotation_deg.yaw"),
    "range not a pair": (GOOD.replace("x: [-0.2, 0.2]", "x: [-0.2]"), "workspace.translation.x"),
    "non-finite range": (GOOD.replace("x: [-0.2, 0.2]", "x: [-.inf, 0.2]"), "workspace.translation.x[0]"),
    "range not a number": (GOOD.replace("z: [-0.1, 0.1]", "z: [low, 0.1]"), "workspace.translation.z[0]"),
    "grid below 2": (GOOD.replace("samples: corners", "samples: {grid: 1}"), "workspace.samples.grid"),
    "verify grid below 2": (GOOD.replace("verify: {grid: 3}", "verify: {grid: 1}"), "workspace.verify.grid"),
    "grid not an integer": (GOOD.replace("samples: corners", "samples: {grid: 2.5}"), "workspace.samples.grid"),
    "grid too dense": (GOOD.replace("samples: corners", "samples: {grid: 11}"), "workspace.samples.grid"),
    "verify grid too dense": (GOOD.replace("verify: {grid: 3}", "verify: {grid: 40}"), "workspace.verify.grid"),
    "unknown sampler": (GOOD.replace("samples: corners", "samples: edges"), "workspace.samples"),
    "task pose of 5 values": (
        GOOD.replace("samples: corners", "samples: {poses: [[0, 0, 0, 0, 0]]}"),
        "workspace.samples.poses[0]",
    ),
    "task pose non-finite": (
        GOOD.replace("samples: corners", "samples: {poses: [[0, 0, .nan, 0, 0, 0]]}"),
        "workspace.samples.poses[0][2]",
    ),
    "negative scale": (_ws("  scale: -1\n"), "workspace.scale"),
    "unknown workspace key": (_ws("  rotations_deg: {}\n"), "did you mean 'rotation_deg'"),
    "unknown axis": (GOOD.replace("yaw: [-10, 10]", "yew: [-10, 10]"), "workspace.rotation_deg.yew"),
    "unknown constraint": (GOOD.replace("stroke_ratio:", "stroke_ration:"), "did you mean 'stroke_ratio'"),
    "stroke ratio below 1": (GOOD.replace("stroke_ratio: 1.6", "stroke_ratio: 0.5"), "constraints.stroke_ratio"),
    "leg length reversed": (GOOD.replace("{min: 0.5, max: 2.5}", "{min: 3, max: 2.5}"), "min <= max"),
    "negative leg length": (GOOD.replace("{min: 0.5, max: 2.5}", "{min: -1, max: 2}"), "constraints.leg_length.min"),
    "leg length one-sided": (GOOD.replace("{min: 0.5, max: 2.5}", "{max: 2.5}"), "constraints.leg_length.min: missing"),
    "joint angle out of range": (GOOD.replace("base: 60", "base: 200"), "constraints.joint_angle_deg.base"),
    "negative joint angle": (GOOD.replace("platform: 70", "platform: -5"), "constraints.joint_angle_deg.platform"),
    "negative base radius": (GOOD.replace("{max: 3.0}", "{max: -3.0}"), "constraints.base_radius.max"),
    "negative clearance": (GOOD.replace("leg_clearance: 0.05", "leg_clearance: -0.05"), "constraints.leg_clearance"),
    "non-finite clearance": (GOOD.replace("leg_clearance: 0.05", "leg_clearance: .inf"), "constraints.leg_clearance"),
    "workspace cost without workspace": (
        "costs: [conditioning_index]\ninitial_guesses: [{a1: 2, a2: 0.5, b1: 1.5, b2: 0.2, zp: 1}]\n",
        "costs[0]: conditioning_index is a cost over a workspace",
    ),
    "constraints without workspace": (
        "constraints: {stroke_ratio: 2}\ninitial_guesses: [{a1: 2, a2: 0.5, b1: 1.5, b2: 0.2, zp: 1}]\n",
        "constraints:",
    ),
    "unknown workspace cost": (GOOD.replace("worst_condition_number,", "worst_cond_number,"), "did you mean"),
    "jacobian J without length": (GOOD + "jacobian: J\n", "length: missing"),
    "bad jacobian": (GOOD + "jacobian: K\n", "jacobian: expected M"),
    "negative length": (GOOD + "jacobian: J\nlength: -2\n", "length: expected a characteristic length > 0"),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_bad_workspace_input_is_one_line_exit_2(case, tmp_path, capsys):
    text, expected = CASES[case]
    path = _write(tmp_path, text)
    code = main(["run", str(path), "--out", str(tmp_path / "out"), "--quiet"])
    err = capsys.readouterr().err
    assert code == 2
    assert "Traceback" not in err
    assert len(err.strip().splitlines()) == 1
    assert str(path) in err
    assert expected in err, err
    assert not (tmp_path / "out").exists()
