"""The MJCF model with a config's physics: held at a pose under the payload (and a load case) its
leg forces are the computed ones, and its ringing after a small push is the first computed mode
(frequencies by scipy's generalised eigensolver, independent of the toolbox's)."""

import math

import numpy as np
import pytest
import reference
import scipy.linalg

from stewart_opt.interop.mjcf import mjcf
from stewart_opt.model.physics import Physics, evaluate_design_physics

#: end-to-end multistarts, processes, signals or clusters: left out of the quick loop
pytestmark = pytest.mark.slow

mujoco = pytest.importorskip("mujoco", reason="mujoco is not installed (pip install -e '.[sim]')")

PHYSICS = Physics(
    unit_m=0.1,
    mass_kg=10.0,
    com=(0.02, 0.0, 0.3),
    inertia_kgm2=((0.05, 0.0, 0.0), (0.0, 0.06, 0.0), (0.0, 0.0, 0.08)),
    wrenches=((5.0, 0.0, 0.0, 0.0, 0.0, 1.0),),
    leg_stiffness_N_per_m=2e7,
)
DESIGN = np.array([2.0, 0.5, 1.0, 0.5, 1.2])
POSE = np.array([0.05, 0.0, 1.2, np.radians(3.0), 0.0, 0.0])


@pytest.fixture(scope="module")
def model():
    model = mujoco.MjModel.from_xml_string(mjcf(DESIGN, physics=PHYSICS))
    return model, mujoco.MjData(model)


def _quaternion_between(a, b) -> np.ndarray:
    axis = np.cross(a, b)
    sine = np.linalg.norm(axis)
    if sine < 1e-15:
        return np.array([1.0, 0.0, 0.0, 0.0])
    angle = math.atan2(sine, a @ b)
    return np.concatenate([[math.cos(angle / 2)], math.sin(angle / 2) * axis / sine])


def _hold_at(model, data, pose, forces, wrench=None):
    """Put the chains at `pose` (reference IK) with every servo preloaded by the given leg forces
    (N) and the load case's wrench applied; the simulation then finds its own equilibrium."""
    wrench = np.zeros(6) if wrench is None else np.asarray(wrench)
    base, platform = reference.joints(DESIGN)
    mujoco.mj_resetDataKeyframe(model, data, model.key("neutral").id)
    mujoco.mj_forward(model, data)
    rotation = reference.rotation(*pose[3:])
    # the model is in SI: lengths in m
    legs = (pose[:3] + platform @ rotation.T - base) * PHYSICS.unit_m
    lengths = np.linalg.norm(legs, axis=1)
    for i in range(6):
        frame = data.xmat[model.body(f"leg{i + 1}_cylinder").id].reshape(3, 3)  # the ball joint at identity
        ball, slide = model.joint(f"leg{i + 1}_base").qposadr[0], model.joint(f"leg{i + 1}_slide").qposadr[0]
        data.qpos[ball : ball + 4] = _quaternion_between(np.array([0.0, 0.0, 1.0]), frame.T @ legs[i] / lengths[i])
        data.qpos[slide] = lengths[i]
    free = model.joint("platform_free").qposadr[0]
    data.qpos[free : free + 3] = pose[:3] * PHYSICS.unit_m
    mujoco.mju_mat2Quat(quaternion := np.zeros(4), rotation.ravel())
    data.qpos[free + 3 : free + 7] = quaternion
    data.qvel[:] = 0.0
    data.ctrl[:] = lengths + np.asarray(forces) / PHYSICS.leg_stiffness_N_per_m
    mujoco.mj_forward(model, data)
    body = model.body("platform").id
    # the wrench acts at the platform centre; MuJoCo applies it at the body's com (N, N m)
    force = np.asarray(wrench[:3])
    torque = np.asarray(wrench[3:]) + np.cross(data.xpos[body] - data.xipos[body], force)
    data.xfrc_applied[body] = np.concatenate([force, torque])


def test_held_at_a_pose_the_leg_forces_are_the_computed_ones(model):
    model, data = model
    computed = evaluate_design_physics(DESIGN, POSE, PHYSICS)
    for case, wrench in enumerate(PHYSICS.load_cases):
        # start preloaded 10 % off the computed forces: the equilibrium is the simulation's own
        _hold_at(model, data, POSE, 0.9 * computed.leg_forces_N[case], wrench)
        for _ in range(round(0.15 / model.opt.timestep)):
            mujoco.mj_step(model, data)
        assert np.max(np.abs(data.qvel)) < 1e-3
        simulated = data.actuator_force  # N; > 0: the servo pushes the leg apart (compression)
        error = np.max(np.abs(simulated / computed.leg_forces_N[case] - 1))
        print(f"load case {case}: largest relative leg-force difference {error:.2e}")
        assert error <= 1e-2, (case, simulated)
    data.xfrc_applied[:] = 0.0


def test_a_small_push_rings_at_the_first_natural_frequency(model):
    model, data = model
    computed = evaluate_design_physics(DESIGN, POSE, PHYSICS)
    _hold_at(model, data, POSE, computed.leg_forces_N[0])
    for _ in range(round(0.05 / model.opt.timestep)):
        mujoco.mj_step(model, data)
    body = model.body("platform").id
    centre, orientation = data.xpos[body].copy(), data.xmat[body].reshape(3, 3).copy()
    eigenvalues, modes = scipy.linalg.eigh(computed.stiffness_SI, computed.mass_matrix)
    first, mode = math.sqrt(eigenvalues[0]) / (2 * math.pi), modes[:, 0]
    assert first == pytest.approx(computed.natural_frequencies_hz[0], rel=1e-9)
    # push along the first mode: twist of the platform centre, MuJoCo's free joint takes the
    # linear velocity in the world frame (m/s) and the angular one in the body frame
    free = model.joint("platform_free").dofadr[0]
    data.qvel[free : free + 3] = 1e-3 * mode[:3]
    data.qvel[free + 3 : free + 6] = orientation.T @ (1e-3 * mode[3:])
    times, amplitude = [], []
    for _ in range(round(12 / first / model.opt.timestep)):
        mujoco.mj_step(model, data)
        turn = data.xmat[body].reshape(3, 3) @ orientation.T
        angle = 0.5 * np.array([turn[2, 1] - turn[1, 2], turn[0, 2] - turn[2, 0], turn[1, 0] - turn[0, 1]])
        offset = np.concatenate([data.xpos[body] - centre, angle])
        times.append(data.time)
        amplitude.append(mode @ computed.mass_matrix @ offset)  # the first modal coordinate
    times, amplitude = np.array(times), np.array(amplitude)
    up = np.flatnonzero((amplitude[:-1] < 0) & (amplitude[1:] >= 0))
    crossings = times[up] - amplitude[up] * (times[up + 1] - times[up]) / (amplitude[up + 1] - amplitude[up])
    assert len(crossings) >= 10
    ringing = (len(crossings) - 1) / (crossings[-1] - crossings[0])
    print(f"ringing {ringing:.6g} Hz, first natural frequency {first:.6g} Hz ({ringing / first - 1:+.2e})")
    assert ringing == pytest.approx(first, rel=2e-2)


def test_export_takes_the_physics_of_a_config(tmp_path, capsys):
    from stewart_opt.cli.main import main

    config = tmp_path / "physics.yaml"
    config.write_text(
        "physics: {unit_m: 0.1, payload: {mass_kg: 10, com: [0.02, 0, 0.3], inertia_kgm2: [0.05, 0.06, 0.08]},"
        " leg_stiffness_N_per_m: 2.0e7}\n"
    )
    out = tmp_path / "model.xml"
    assert (
        main(["export", "--design", "a1=2,a2=0.5,b1=1,b2=0.5,zp=1.2", "--config", str(config), "--mjcf", str(out)]) == 0
    )
    assert "from the physics" in capsys.readouterr().out
    exported = mujoco.MjModel.from_xml_path(str(out))
    platform = exported.body("platform")
    assert platform.mass[0] == pytest.approx(10.0)
    assert np.allclose(platform.ipos, [0.002, 0.0, 0.03])  # m: the com [0.02, 0, 0.3] in units of 0.1 m
    assert np.allclose(exported.actuator_gainprm[:, 0], 2e7)
    assert exported.opt.gravity[2] == pytest.approx(-9.81)  # SI whatever the design's unit
