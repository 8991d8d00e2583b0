"""A MuJoCo model (MJCF) of a design: base, platform, six actuated legs in closed chains.

Units: SI whatever the design's unit. Lengths are the design's times `unit_m` (metres), masses kg,
forces N, gravity 9.81 m/s^2, so MuJoCo's `actuator_force` is the leg force in N and a control is a
leg length in m.

Layout of the model (lengths in metres):

- body `base` at the world origin, with no joint (fixed), frame = the base frame (joints A_i at z = 0);
- body `platform` with a free joint `platform_free`; its frame is the platform frame (origin at the
  platform centre, z along its normal) and its model pose, hence `qpos0` (what `mj_resetData`
  gives), is the neutral pose [0, 0, zp];
- leg i (i = 1..6): body `leg{i}_cylinder` on a ball joint `leg{i}_base` at A_i (z axis along the
  leg), child body `leg{i}_rod` on a slide joint `leg{i}_slide` along it. The slide joint's
  value *is* the leg length (distance between the joint centres): its `ref` is the neutral
  length. The rod's far end is tied to the platform's joint B_i by a `connect` equality
  constraint `leg{i}_platform` (a ball joint closing the chain);
- position actuators `leg1` .. `leg6` on the slide joints: the control of `leg{i}` is the length
  of leg i in m. `ctrlrange` is the leg-length range when one is given (a workspace run's, given
  in design units and written in m).
- sites `A{i}` (base) and `B{i}` (platform) mark the joint centres;
- keyframe `neutral`: qpos0 with every control at its neutral length (`mj_resetData` sets the
  controls to 0, which would pull every leg to zero length: start from this keyframe).

Dynamics, documented defaults: masses in kg (platform 1 kg, each cylinder 0.1 kg, each rod
0.05 kg; inertias from the geoms); gravity 9.81 m/s^2 along -z; `unit_m` metres per design unit
scales every length. Gains: each leg's kp makes the static compression
under a sixth of the whole weight `sag` platform radii (default 5e-5), kv damps the platform's
heave critically. MuJoCo's default equality softness (solref 0.02 s, solimp 0.9..0.95) lets the
platform of Fig. 4 (a) sag by 1.4e-3 platform radii under its weight, so the connect constraints
are stiffened
(solref = 2 time steps, critically damped; solimp close to 1). The time step resolves the
servo's natural period; the integrator is `implicitfast` (damping treated implicitly).
Contacts are off (contype = conaffinity = 0): legs meet at shared joints by design.

With a config's `physics` (mjcf(..., physics=...)), masses, gravity and gains are the physics'
instead (interop/mjcf_physics.py): the platform body carries the payload, the legs are nearly
massless, kp is the leg stiffness, so that the simulated leg forces and ringing are the computed ones.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..model.design import DESIGN_NAMES, design_vector
from ..model.functions import semi_regular_model
from .mjcf_physics import physical_gains

STANDARD_GRAVITY = 9.81  # m/s^2


@dataclass(frozen=True)
class Dynamics:
    """Masses (kg), servo stiffness as a static sag (platform radii) and the length unit (m)."""

    platform_mass: float = 1.0
    cylinder_mass: float = 0.1
    rod_mass: float = 0.05
    sag: float = 5e-5
    unit_m: float = 1.0
    # passive damping of the ball joints (N m s/rad in SI): stops the legs' free spin about their axes
    ball_damping: float = 1e-3


def joints(design) -> tuple[np.ndarray, np.ndarray]:
    """(base joints A (6, 3) in the base frame, platform joints b (6, 3) in the platform frame)."""
    design = design_vector(design)
    out = semi_regular_model()(design=design, pose=[0, 0, design[4], 0, 0, 0], length=1.0)
    return np.array(out["base"]), np.array(out["platform"])


#: Limits of the model's lengths (platform and base radii, zp) in design units, and of unit_m:
#: MuJoCo works in double precision but refuses sizes below 1e-15 and beyond 1e10, and the
#: model's smallest geoms are 0.03 platform radii.
LENGTH_RANGE = (1e-6, 1e6)
UNIT_M_RANGE = (1e-6, 1e6)


def _vec(values, resolution: float = 0.0) -> str:
    """Kinematic values (positions, lengths): 12 significant digits, so that the closed chains
    close to 1e-12; a value within `resolution` of 0 is written 0 (no 6e-17 or -0 from trigonometry)."""
    return " ".join(f"{(0.0 if abs(float(v)) <= resolution else float(v)) + 0.0:.12g}" for v in values)


def _size(values) -> str:
    """Sizes of the drawn geoms and sites (cosmetic, no effect on the kinematics): 4 significant
    digits, as a reader would choose them, not the design's float noise."""
    return " ".join(f"{float(v):.4g}" for v in values)


def _design_text(design) -> str:
    return ", ".join(f"{n}={float(v):.10g}" for n, v in zip(DESIGN_NAMES, design))


def check_model_inputs(design, unit_m: float) -> None:
    """ValueError (one line) unless `design` (5,) gives a platform, a base and a height MuJoCo can
    represent (each within LENGTH_RANGE design units) and `unit_m` is within UNIT_M_RANGE."""
    design = np.asarray(design, dtype=float)
    if design.shape != (5,) or not np.all(np.isfinite(design)) or np.any(design < 0):
        raise ValueError(f"a design is five finite numbers >= 0, got {_design_text(design.ravel()[:5])}")
    low, high = UNIT_M_RANGE
    if not (math.isfinite(unit_m) and low <= unit_m <= high):
        raise ValueError(f"unit_m (metres per design unit) must be within [{low:g}, {high:g}], got {unit_m:g}")
    from ..model.design import hexagon_radius

    low, high = LENGTH_RANGE
    with np.errstate(over="ignore", invalid="ignore"):
        lengths = {
            "base radius (a1, a2)": hexagon_radius(design[0], design[1]),
            "platform radius (b1, b2)": hexagon_radius(design[2], design[3]),
            "height zp": design[4],
        }
    for what, value in lengths.items():
        if not (math.isfinite(value) and low <= value <= high):
            raise ValueError(
                f"a model needs a {what} within [{low:g}, {high:g}] design units, got {value:.6g} "
                f"({_design_text(design)})"
            )


def _radius(points: np.ndarray) -> float:
    return float(np.max(np.linalg.norm(points[:, :2], axis=1)))


def mjcf(
    design,
    leg_range=None,
    dynamics: Dynamics = Dynamics(),
    name: str = "stewart_platform",
    physics=None,
    damping_ratio: float = 0.02,
) -> str:
    """MJCF text of `design` (5,) [a1, a2, b1, b2, zp]; leg_range (6, 2) [min, max] per leg gives
    the actuators' ctrlrange; physics (model.physics.Physics) replaces `dynamics`' masses, gravity
    and gains, the servos then damping the first mode by `damping_ratio`. See the module docstring
    for the model's layout and dynamics."""
    design = design_vector(design)
    # the model in metres: every length of the design scales by unit_m (a physics' own unit_m)
    unit_m = dynamics.unit_m if physics is None else physics.unit_m
    check_model_inputs(design, unit_m)
    base, platform = joints(design * unit_m)
    zp = design[4] * unit_m
    platform_radius = _radius(platform)
    base_radius = _radius(base)
    top = platform + [0.0, 0.0, zp]
    lengths = np.linalg.norm(top - base, axis=1)
    if leg_range is not None:
        leg_range = np.asarray(leg_range, dtype=float)
        if leg_range.shape != (6, 2) or not np.all(np.isfinite(leg_range)) or np.any(leg_range[:, 0] > leg_range[:, 1]):
            raise ValueError(f"leg_range must be (6, 2) rows [min, max], got {leg_range.tolist()}")
        leg_range = leg_range * unit_m

    for field in ("platform_mass", "cylinder_mass", "rod_mass", "sag", "unit_m"):
        value = getattr(dynamics, field)
        if not (value > 0 and math.isfinite(value)):
            raise ValueError(f"Dynamics.{field} must be a finite number > 0, got {value}")
    gravity = STANDARD_GRAVITY  # m/s^2
    moving_mass = dynamics.platform_mass + 6 * (dynamics.rod_mass + dynamics.cylinder_mass / 2)
    kp = moving_mass * gravity / 6 / (dynamics.sag * platform_radius)
    # heave of the platform on six servos: omega^2 = 6 kp / m; critical damping per leg
    omega = math.sqrt(6 * kp / dynamics.platform_mass)
    kv = 2 * math.sqrt(kp * dynamics.platform_mass / 6)
    timestep = min(1e-3, 0.1 / omega)
    gains = None
    if physics is not None:
        gains = physical_gains(design, physics, damping_ratio)
        gravity, kp, kv, timestep = gains.gravity, gains.kp, gains.kv, gains.timestep
        dynamics = Dynamics(0.0, gains.leg_mass, gains.leg_mass, dynamics.sag, physics.unit_m, dynamics.ball_damping)
    size = max(platform_radius, base_radius, zp)
    tiny = 1e-13 * size  # below the model's double-precision accuracy: written 0

    root = ET.Element("mujoco", model=name)
    ET.SubElement(root, "compiler", angle="radian", autolimits="true")
    ET.SubElement(root, "option", timestep=f"{timestep:.6g}", integrator="implicitfast", gravity=_vec([0, 0, -gravity]))
    ET.SubElement(root, "statistic", center=_size([0, 0, zp / 2]), extent=_size([2 * size]))
    default = ET.SubElement(root, "default")
    ET.SubElement(default, "geom", contype="0", conaffinity="0")
    ET.SubElement(default, "site", size=_size([0.03 * platform_radius]))
    ET.SubElement(default, "equality", solref=_vec([2 * timestep, 1.0]), solimp="0.9999 0.9999 0.001 0.5 2")
    visual = ET.SubElement(root, "visual")
    ET.SubElement(visual, "global", offwidth="1280", offheight="960")

    world = ET.SubElement(root, "worldbody")
    ET.SubElement(world, "light", pos=_size([0, 0, 4 * size]), dir="0 0 -1", directional="true")
    base_body = ET.SubElement(world, "body", name="base", pos="0 0 0")
    thickness = 0.04 * platform_radius
    ET.SubElement(
        base_body,
        "geom",
        name="base_plate",
        type="cylinder",
        size=_size([1.1 * base_radius, thickness / 2]),
        pos=_size([0, 0, -thickness / 2]),
        rgba="0.31 0.47 0.65 1",
    )
    for i, joint in enumerate(base, 1):
        ET.SubElement(base_body, "site", name=f"A{i}", pos=_vec(joint, tiny), rgba="0.18 0.35 0.52 1")

    for i, (a, b, length) in enumerate(zip(base, top, lengths), 1):
        axis = (b - a) / length
        cylinder = ET.SubElement(base_body, "body", name=f"leg{i}_cylinder", pos=_vec(a, tiny), zaxis=_vec(axis, 1e-13))
        ET.SubElement(cylinder, "joint", name=f"leg{i}_base", type="ball", damping=_vec([dynamics.ball_damping]))
        ET.SubElement(
            cylinder,
            "geom",
            name=f"leg{i}_cylinder",
            type="cylinder",
            fromto=_vec([0, 0, 0, 0, 0, 0.55 * length]),
            size=_size([0.05 * platform_radius]),
            mass=_vec([dynamics.cylinder_mass]),
            rgba="0.5 0.5 0.55 1",
        )
        rod = ET.SubElement(cylinder, "body", name=f"leg{i}_rod", pos="0 0 0")
        # ref = the neutral length: the joint value is the leg length at every configuration
        ET.SubElement(rod, "joint", name=f"leg{i}_slide", type="slide", axis="0 0 1", ref=_vec([length]))
        ET.SubElement(
            rod,
            "geom",
            name=f"leg{i}_rod",
            type="cylinder",
            fromto=_vec([0, 0, 0.45 * length, 0, 0, length]),
            size=_size([0.03 * platform_radius]),
            mass=_vec([dynamics.rod_mass]),
            rgba="0.8 0.8 0.82 1",
        )

    platform_body = ET.SubElement(world, "body", name="platform", pos=_vec([0, 0, zp]))
    ET.SubElement(platform_body, "freejoint", name="platform_free")
    if gains is not None:
        # the payload (the whole moving mass): the plate's geom is then only drawn
        ET.SubElement(
            platform_body, "inertial", pos=_vec(gains.com), mass=_vec([gains.mass]), fullinertia=_vec(gains.fullinertia)
        )
    ET.SubElement(
        platform_body,
        "geom",
        name="platform_plate",
        type="cylinder",
        size=_size([platform_radius, thickness / 2]),
        mass=_vec([dynamics.platform_mass]),
        rgba="0.95 0.56 0.17 1",
    )
    for i, joint in enumerate(platform, 1):
        ET.SubElement(platform_body, "site", name=f"B{i}", pos=_vec(joint, tiny), rgba="0.83 0.4 0.11 1")

    equality = ET.SubElement(root, "equality")
    for i, length in enumerate(lengths, 1):
        ET.SubElement(
            equality,
            "connect",
            name=f"leg{i}_platform",
            body1=f"leg{i}_rod",
            body2="platform",
            anchor=_vec([0, 0, length]),
        )

    actuators = ET.SubElement(root, "actuator")
    for i in range(1, 7):
        attributes = dict(name=f"leg{i}", joint=f"leg{i}_slide", kp=f"{kp:.9g}", kv=f"{kv:.9g}")
        if leg_range is not None:
            attributes["ctrlrange"] = _vec(leg_range[i - 1])
        ET.SubElement(actuators, "position", **attributes)

    keyframe = ET.SubElement(root, "keyframe")
    # the neutral pose with the legs held at their neutral lengths
    ET.SubElement(keyframe, "key", name="neutral", ctrl=_vec(lengths), qpos=_neutral_qpos(zp, lengths))
    ET.indent(root)
    comment = (
        f"stewart_opt design {_design_text(design)}; "
        f"SI units (design unit = {unit_m:g} m); control of leg{{i}} = length of leg i (m); "
        f"kp = {kp:.6g} N/m, kv = {kv:.6g} N s/m"
    )
    return f"<!-- {comment} -->\n" + ET.tostring(root, encoding="unicode") + "\n"


def _neutral_qpos(zp: float, lengths: np.ndarray) -> str:
    # qpos layout follows the tree order: the six legs (ball: 4 quaternion entries, slide: 1), then the platform
    legs = [value for length in lengths for value in (1.0, 0.0, 0.0, 0.0, length)]
    return _vec(legs + [0.0, 0.0, zp, 1.0, 0.0, 0.0, 0.0])


def check_loads(text: str) -> None:
    """ValueError (one line, MuJoCo's reason) when MuJoCo is installed and refuses the MJCF `text`;
    nothing to check without MuJoCo (the `sim` extra)."""
    try:
        import mujoco
    except ModuleNotFoundError:
        return
    try:
        mujoco.MjModel.from_xml_string(text)
    except ValueError as error:
        reason = " ".join(str(error).split())[:200]
        raise ValueError(f"MuJoCo refuses the model: {reason}") from None


def write_mjcf(design, path: str | Path, leg_range=None, dynamics: Dynamics = Dynamics(), physics=None) -> Path:
    """Write `mjcf(design, leg_range, dynamics, physics=physics)` to `path` (a .xml file MuJoCo loads), atomically:
    the model is checked first (MuJoCo loads it, when installed), then written to a temporary
    file renamed to `path`, so a refused model or a full disk leaves any previous file intact."""
    from ..study.records.run_records import write_text_atomic

    text = mjcf(design, leg_range, dynamics, physics=physics)
    check_loads(text)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    write_text_atomic(path, text)
    return path
