"""The MJCF leaves the toolbox in SI whatever the design's unit: a design in millimetres gives a
model in metres, kg and N with gravity -9.81 m/s^2, and MuJoCo's actuator forces at the settled
pose are the leg forces in N (from tests/reference.py's independent equilibrium)."""

import math

import numpy as np
import pytest
import reference

from stewart_opt.interop.mjcf import Dynamics, mjcf
from stewart_opt.model.physics import Physics

mujoco = pytest.importorskip("mujoco", reason="mujoco is not installed (pip install -e '.[sim]')")

MM = 1e-3
DESIGN_MM = np.array([200.0, 50.0, 100.0, 50.0, 120.0])
PHYSICS_MM = Physics(
    unit_m=MM,
    mass_kg=10.0,
    com=(2.0, 0.0, 30.0),
    inertia_kgm2=((0.05, 0.0, 0.0), (0.0, 0.06, 0.0), (0.0, 0.0, 0.08)),
    leg_stiffness_N_per_m=2e7,
)


def _settled_pose_mm(model, data) -> np.ndarray:
    """The platform's pose [x, y, z (mm), roll, pitch, yaw (rad)] read off the simulation
    (R = Rz(yaw) Ry(pitch) Rx(roll))."""
    body = model.body("platform").id
    rotation = data.xmat[body].reshape(3, 3)
    roll = math.atan2(rotation[2, 1], rotation[2, 2])
    pitch = -math.asin(rotation[2, 0])
    yaw = math.atan2(rotation[1, 0], rotation[0, 0])
    return np.concatenate([data.xpos[body] / MM, [roll, pitch, yaw]])


def test_a_millimetre_design_gives_a_model_in_metres_with_gravity_in_si():
    model = mujoco.MjModel.from_xml_string(mjcf(DESIGN_MM, dynamics=Dynamics(unit_m=MM)))
    assert model.opt.gravity[2] == pytest.approx(-9.81)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    base, platform = reference.joints(DESIGN_MM)
    assert np.allclose(data.xpos[model.body("platform").id], [0, 0, DESIGN_MM[4] * MM], atol=1e-12)
    for i in range(6):
        assert np.allclose(data.site(f"A{i + 1}").xpos, base[i] * MM, atol=1e-12)
    lengths = np.linalg.norm(platform + [0, 0, DESIGN_MM[4]] - base, axis=1) * MM
    assert np.allclose(model.key("neutral").ctrl, lengths, atol=1e-12)  # a control is a length in m


@pytest.mark.parametrize("offset_mm", [(0, 0, 0), (6, -4, 3)], ids=["neutral", "offset"])
def test_mujoco_leg_forces_are_the_toolbox_forces_in_newtons(offset_mm):
    model = mujoco.MjModel.from_xml_string(mjcf(DESIGN_MM, physics=PHYSICS_MM))
    assert model.opt.gravity[2] == pytest.approx(-9.81)
    platform_body = model.body("platform")
    assert platform_body.mass[0] == pytest.approx(10.0)
    assert np.allclose(platform_body.ipos, [0.002, 0.0, 0.03])  # the com in m
    assert np.allclose(np.sort(platform_body.inertia), [0.05, 0.06, 0.08])  # kg m^2 (principal moments)
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("neutral").id)
    base, platform = reference.joints(DESIGN_MM)
    neutral = np.array([0, 0, DESIGN_MM[4], 0, 0, 0])
    target = neutral + [*offset_mm, 0.0, 0.0, 0.0]
    expected, *_ = reference.physics_of(base, platform, target, PHYSICS_MM)
    # the servos (kp = k N/m) preloaded by the static forces, ramped smoothly to the target's lengths (m)
    for _ in range(round(0.6 / model.opt.timestep)):
        ramp = min(1.0, data.time / 0.3)
        pose = neutral + ramp * ramp * (3 - 2 * ramp) * (target - neutral)
        lengths = np.linalg.norm(pose[:3] + platform - base, axis=1) * MM
        data.ctrl[:] = lengths + expected[0] / PHYSICS_MM.leg_stiffness_N_per_m
        mujoco.mj_step(model, data)
    free = model.joint("platform_free").dofadr[0]
    assert np.max(np.abs(data.qvel[free : free + 6])) < 1e-4  # the platform at rest (m/s, rad/s)
    settled = _settled_pose_mm(model, data)
    assert np.allclose(settled[:3], target[:3], atol=0.05)  # within 50 um of the commanded pose
    forces, *_ = reference.physics_of(base, platform, settled, PHYSICS_MM)
    error = np.max(np.abs(data.actuator_force / forces[0] - 1))
    print(f"largest relative leg-force difference {error:.2e}")
    assert error <= 1e-3, (data.actuator_force, forces[0])
