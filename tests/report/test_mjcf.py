"""MuJoCo round trip: the exported model is the design, and its actuators move the platform to the
poses whose inverse-kinematics leg lengths they are given (lengths from tests/reference.py)."""

import json
import re

import numpy as np
import pytest
import reference

from stewart_opt.cli.main import main
from stewart_opt.interop.mjcf import Dynamics, mjcf, write_mjcf
from stewart_opt.model.workspace import Workspace, absolute_pose, sample_offsets

mujoco = pytest.importorskip("mujoco", reason="mujoco is not installed (pip install -e '.[sim]')")

FIG4A = [3.464, 0.0, 1.732, 0.0, 1.732]
# the toolbox's cond(M) optimum: a low, regular-hexagon platform, the harder case for the chains
CONDITION_OPTIMUM = [1.569952, 0.430048, 1.0, 1.0, 0.293462]


def load(design, **kwargs):
    model = mujoco.MjModel.from_xml_string(mjcf(design, **kwargs))
    return model, mujoco.MjData(model)


def ik_lengths(design, pose):
    """Leg lengths |p + R b_i - a_i| (6,) of `pose` [x, y, z, roll, pitch, yaw], from the reference joints."""
    base, platform = reference.joints(design)
    return np.linalg.norm(pose[:3] + platform @ reference.rotation(*pose[3:]).T - base, axis=1)


def platform_error(model, data, pose, radius):
    """(position error in platform radii, rotation error in degrees) of the simulated platform."""
    body = model.body("platform").id
    rotation = data.xmat[body].reshape(3, 3)
    target = reference.rotation(*pose[3:])
    cos_angle = np.clip((np.trace(target.T @ rotation) - 1) / 2, -1.0, 1.0)
    return np.linalg.norm(data.xpos[body] - pose[:3]) / radius, np.degrees(np.arccos(cos_angle))


def drive_to(model, data, design, pose, ramp_s=0.4, settle_s=0.6):
    """From the neutral keyframe, command the IK lengths of a smooth pose path, then hold the target."""
    mujoco.mj_resetDataKeyframe(model, data, model.key("neutral").id)
    neutral = np.array([0, 0, design[4], 0, 0, 0], dtype=float)
    steps = round((ramp_s + settle_s) / model.opt.timestep)
    for _ in range(steps):
        s = min(1.0, data.time / ramp_s)
        s = s * s * (3 - 2 * s)
        data.ctrl[:] = ik_lengths(design, neutral + s * (pose - neutral))
        mujoco.mj_step(model, data)


def test_model_loads_from_a_file_with_the_named_parts(tmp_path):
    path = write_mjcf(FIG4A, tmp_path / "fig4a.xml")
    model = mujoco.MjModel.from_xml_path(str(path))
    assert [model.actuator(i).name for i in range(model.nu)] == [f"leg{i}" for i in range(1, 7)]
    assert model.neq == 6 and all(model.eq_type[i] == mujoco.mjtEq.mjEQ_CONNECT for i in range(6))
    assert model.body("base").parentid == 0 and model.body("base").jntnum == 0
    assert np.allclose(model.body("base").pos, 0) and np.allclose(model.body("base").quat, [1, 0, 0, 0])
    assert model.opt.gravity[2] < 0


@pytest.mark.parametrize("design", [FIG4A, CONDITION_OPTIMUM], ids=["fig4a", "cond_optimum"])
def test_reset_state_is_the_neutral_pose_and_the_joints_are_the_design(design):
    model, data = load(design)
    mujoco.mj_resetData(model, data)
    mujoco.mj_forward(model, data)
    base, platform = reference.joints(design)
    body = model.body("platform").id
    assert np.allclose(data.xpos[body], [0, 0, design[4]], atol=1e-12)
    assert np.allclose(data.xmat[body].reshape(3, 3), np.eye(3), atol=1e-12)
    for i in range(6):
        assert np.allclose(data.site(f"A{i + 1}").xpos, base[i], atol=1e-9)
        assert np.allclose(data.site(f"B{i + 1}").xpos, platform[i] + [0, 0, design[4]], atol=1e-9)
    neutral = ik_lengths(design, np.array([0, 0, design[4], 0, 0, 0]))
    assert np.allclose(data.actuator_length, neutral, atol=1e-9)
    assert np.allclose(model.key("neutral").ctrl, neutral, atol=1e-9)
    # every closed chain is closed at qpos0
    assert np.max(np.abs(data.efc_pos[: 3 * model.neq])) < 1e-9


def _poses(design):
    """Neutral, one interior pose and workspace corners of a box of +-0.1 R, +-5 deg."""
    radius = reference.hexagon(design[2], design[3])[0]
    box = Workspace(
        translation={axis: (-0.1 * radius, 0.1 * radius) for axis in "xyz"},
        rotation_deg={axis: (-5.0, 5.0) for axis in ("roll", "pitch", "yaw")},
    )
    corners = sample_offsets(box)[1:]
    chosen = corners[[0, 21, 42, len(corners) - 1]]
    interior = np.array([0.03 * radius, -0.05 * radius, 0.02 * radius, np.radians(2), np.radians(-3), np.radians(1)])
    offsets = np.vstack([np.zeros(6), interior, chosen])
    return radius, [absolute_pose(design[4], offset) for offset in offsets]


@pytest.mark.parametrize("design", [FIG4A, CONDITION_OPTIMUM], ids=["fig4a", "cond_optimum"])
def test_actuated_to_ik_lengths_the_platform_settles_at_the_pose(design):
    model, data = load(design)
    radius, poses = _poses(design)
    for pose in poses:
        drive_to(model, data, design, pose)
        position_error, angle_error = platform_error(model, data, pose, radius)
        assert position_error < 1e-3, (pose, position_error)
        assert angle_error < 0.1, (pose, angle_error)
        assert np.max(np.abs(data.qvel)) < 1e-6  # settled, not passing through
        # the actuator's length is the distance between the joint centres
        sites = [np.linalg.norm(data.site(f"B{i}").xpos - data.site(f"A{i}").xpos) for i in range(1, 7)]
        assert np.allclose(data.actuator_length, sites, atol=1e-6 * radius)


def test_ctrlrange_is_the_given_leg_length_range():
    leg_range = np.column_stack([np.linspace(1.5, 1.6, 6), np.linspace(2.1, 2.2, 6)])
    model, _ = load(FIG4A, leg_range=leg_range)
    assert np.allclose(model.actuator_ctrlrange, leg_range)
    assert all(model.actuator_ctrllimited)
    unlimited, _ = load(FIG4A)
    assert not any(unlimited.actuator_ctrllimited)


def _results_dir(tmp_path, records, config):
    directory = tmp_path / "run"
    directory.mkdir()
    (directory / "results.json").write_text(json.dumps({"config": config, "runs": records}))
    return directory


def _record(cost, start, objective, design, success=True, **extra):
    return {
        "cost": cost,
        "start": start,
        "status": "Solve_Succeeded" if success else "Maximum_Iterations_Exceeded",
        "success": success,
        "objective": objective,
        "design": dict(zip(("a1", "a2", "b1", "b2", "zp"), design)),
        **extra,
    }


def test_export_from_a_workspace_run_takes_the_best_design_and_its_leg_range(tmp_path, capsys):
    radius, poses = _poses(FIG4A)
    lengths = np.array([ik_lengths(FIG4A, pose) for pose in poses])
    leg_range = np.column_stack([lengths.min(axis=0), lengths.max(axis=0)])
    other = [3.3, 0.15, 1.8, 0.1, 1.6]
    records = [
        _record(
            "worst_condition_number", "a", 3.0, other, verified_objective=3.1, workspace={"leg_range": [[1, 2]] * 6}
        ),
        _record(
            "worst_condition_number",
            "b",
            2.9,
            FIG4A,
            verified_objective=3.0,
            workspace={"leg_range": leg_range.tolist()},
        ),
        _record("worst_condition_number", "c", 1.0, other, success=False, verified_objective=1.0),
    ]
    directory = _results_dir(tmp_path, records, {"costs": ["worst_condition_number"]})
    out = tmp_path / "best.xml"
    assert main(["export", "--from", str(directory), "--mjcf", str(out)]) == 0
    model = mujoco.MjModel.from_xml_path(str(out))
    assert np.allclose(model.actuator_ctrlrange, leg_range)
    mujoco.mj_forward(model, data := mujoco.MjData(model))
    assert np.allclose(data.actuator_length, ik_lengths(FIG4A, poses[0]), atol=1e-9)
    assert "start b" in capsys.readouterr().out


def test_export_from_a_run_with_several_costs_needs_cost(tmp_path, capsys):
    records = [_record("condition_number", "a", 2.5, FIG4A), _record("determinant", "a", 1.2, FIG4A)]
    directory = _results_dir(tmp_path, records, {"costs": ["condition_number", "determinant"]})
    assert main(["export", "--from", str(directory), "--mjcf", str(tmp_path / "x.xml")]) == 2
    error = capsys.readouterr().err.strip()
    assert "--cost" in error and "condition_number" in error and "\n" not in error
    assert main(["export", "--from", str(directory), "--cost", "determinant", "--mjcf", str(tmp_path / "x.xml")]) == 0
    assert main(["export", "--design", "a1=1,a2=0", "--mjcf", str(tmp_path / "y.xml")]) == 2
    assert main(["export", "--design", "a1=3.464,a2=0,b1=1.732,b2=0,zp=1.732", "--mjcf", str(tmp_path / "z.xml")]) == 0
    mujoco.MjModel.from_xml_path(str(tmp_path / "z.xml"))


def test_export_from_a_run_with_a_workspace_computes_the_leg_range(tmp_path):
    workspace = {"translation": {"x": [-0.1, 0.1], "z": [-0.1, 0.1]}, "rotation_deg": {"yaw": [-5, 5]}}
    records = [_record("condition_number", "a", 2.9, FIG4A)]
    directory = _results_dir(tmp_path, records, {"costs": ["condition_number"], "workspace": workspace})
    out = tmp_path / "ws.xml"
    assert main(["export", "--from", str(directory), "--mjcf", str(out)]) == 0
    # the leg lengths over the corners and the 5-level verification grid, from the reference joints
    levels = [
        np.linspace(-0.1, 0.1, 5),
        [0.0],
        np.linspace(-0.1, 0.1, 5),
        [0.0],
        [0.0],
        np.radians(np.linspace(-5, 5, 5)),
    ]
    grid = np.array(np.meshgrid(*levels, indexing="ij")).reshape(6, -1).T
    lengths = np.array([ik_lengths(FIG4A, offset + [0, 0, FIG4A[4], 0, 0, 0]) for offset in grid])
    model = mujoco.MjModel.from_xml_path(str(out))
    assert np.allclose(model.actuator_ctrlrange, np.column_stack([lengths.min(axis=0), lengths.max(axis=0)]), atol=1e-9)


def test_the_stiffened_chains_are_what_keeps_the_sag_small():
    stiff = mjcf(FIG4A)
    default = re.sub(r"<equality solref=\"[^\"]*\" solimp=\"[^\"]*\" />", "", stiff)
    assert default != stiff
    sags = []
    for xml in (stiff, default):
        model = mujoco.MjModel.from_xml_string(xml)
        data = mujoco.MjData(model)
        mujoco.mj_resetDataKeyframe(model, data, model.key("neutral").id)
        mujoco.mj_step(model, data, nstep=round(1.0 / model.opt.timestep))
        sags.append(FIG4A[4] - data.xpos[model.body("platform").id][2])
    radius = reference.hexagon(FIG4A[2], FIG4A[3])[0]
    # the servo alone compresses each leg by `sag` radii under a sixth of the weight
    assert 0 < sags[0] / radius < 5 * Dynamics().sag
    assert sags[1] / radius > 1e-3  # MuJoCo's default softness would miss the accuracy asked


def test_a_design_in_millimetres_settles_as_accurately(tmp_path):
    design = [1000 * v for v in FIG4A]
    path = write_mjcf(design, tmp_path / "mm.xml", dynamics=Dynamics(unit_m=1e-3))
    model = mujoco.MjModel.from_xml_path(str(path))
    assert model.opt.gravity[2] == pytest.approx(-9.81)  # SI whatever the design's unit
    data = mujoco.MjData(model)
    metres = [1e-3 * v for v in design]  # the model's lengths are in m
    radius, poses = _poses(metres)
    drive_to(model, data, metres, poses[-1])
    position_error, angle_error = platform_error(model, data, poses[-1], radius)
    assert position_error < 1e-3 and angle_error < 0.1
