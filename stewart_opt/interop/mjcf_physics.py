"""Masses and gains of the MuJoCo model from a config's physics, so that the simulated statics and
resonance are the computed ones (model/physics.py).

Model units: SI (m, kg, s, N) whatever the design's unit: the com is the config's times unit_m,
gravity and the inertia are the config's own, the servo gain kp is the leg stiffness k in N/m and
kv is in N s/m, so MuJoCo's actuator forces are the leg forces in N. The platform body carries
the payload's inertial (mass at the com, inertia about it); the plate and the legs are
(nearly) massless, as the computation assumes: each leg body weighs LEG_MASS_RATIO of the
payload (MuJoCo needs a mass on every moving body; lighter legs make the chains unstable at this
time step), which moves the frequencies by less than 1e-3.
The servo damping kv gives the first mode the damping ratio `damping_ratio` (leg damping is
proportional to K, so the other modes are damped in proportion to their frequency); the time
step resolves the highest mode (omega_max h = TIME_STEP_RATIO).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..model.physics import Physics, evaluate_design_physics

#: Mass of each leg body (cylinder, rod) over the payload mass.
LEG_MASS_RATIO = 1e-4
#: omega_max * time step: the integrator's frequency error is of order its square.
TIME_STEP_RATIO = 0.02


@dataclass(frozen=True)
class PhysicalGains:
    """What the MJCF takes from the physics: gravity (m/s^2), kp (N/m), kv (N s/m), time step (s), leg
    body mass (kg), the platform's inertial: com (3,) (m), mass (kg), full inertia (6,) [xx yy zz xy xz yz]
    (kg m^2)."""

    gravity: float
    kp: float
    kv: float
    timestep: float
    leg_mass: float
    com: tuple[float, float, float]
    mass: float
    fullinertia: tuple[float, ...]


def physical_gains(design, physics: Physics, damping_ratio: float = 0.02) -> PhysicalGains:
    """Gains and masses for `design` (5,) with `physics`, from its modes at the neutral pose."""
    if not 0 <= damping_ratio < 1:
        raise ValueError(f"damping_ratio must be in [0, 1), got {damping_ratio}")
    design = np.asarray(design, dtype=float)
    neutral = evaluate_design_physics(design, [0, 0, design[4], 0, 0, 0], physics)
    omega = 2 * math.pi * neutral.natural_frequencies_hz
    if not np.all(np.isfinite(omega)) or omega[0] <= 0:
        raise ValueError("the design has no finite positive natural frequencies at its neutral pose (singular)")
    k = physics.leg_stiffness_N_per_m
    unit = physics.unit_m
    inertia = np.asarray(physics.inertia_kgm2, dtype=float)
    return PhysicalGains(
        gravity=physics.gravity_m_s2,
        kp=k,
        # modal damping of leg dampers kv J^T J: zeta_i = kv omega_i / (2 k)
        kv=2 * damping_ratio * k / omega[0],
        timestep=min(1e-3, TIME_STEP_RATIO / omega[-1]),
        leg_mass=LEG_MASS_RATIO * physics.mass_kg,
        com=tuple(float(v) * unit for v in physics.com),
        mass=physics.mass_kg,
        fullinertia=(inertia[0, 0], inertia[1, 1], inertia[2, 2], inertia[0, 1], inertia[0, 2], inertia[1, 2]),
    )
