"""A design's own data sheet in SI: travel per axis, load capacity, stiffness, first frequency,
resolution and speed, over a set of poses (the workspace's samples and verify grid).

J (6, 6) is J_SI of model/physics.py: rows [n_i, (R b_i) x n_i] in metres, mapping the twist
[v; w] (velocity of the platform centre, angular velocity, both in the base frame; m/s, rad/s)
to the leg rates (m/s). "Worst" is over the poses given. With an actuator (model/actuator.py):

- load capacity: the largest payload mass (kg), its weight alone at the payload's com, with every
  |f_i| <= force_N at every pose; the leg forces are linear in the mass, so it is
  force_N m / max |f_i(m)| for the physics' mass m;
- resolution along axis j: resolution_m sum_i |(J^-1)_ji| (m or rad), the largest over the poses;
- speed along axis j alone: speed_m_s / max_i |J_ij| (m/s or rad/s), the least over the poses.

Stiffness 1 / (K^-1)_jj (N/m) and the first natural frequency (Hz) are those of
workspace_physics.physics_over_poses, the least over the poses. Travel along one axis alone
(others zero) is the interval containing the neutral pose on which every pose keeps the legs
within their length window, the joint angles within their limits and the leg clearance (when
set) above its limit: a scan of TRAVEL_STEPS steps outward, then bisection of the first step
that leaves, to TRAVEL_TOLERANCE platform radii (radians for the rotations).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .design import hexagon_radius
from .json_numbers import strict
from .physics import SINGULAR_RTOL, Physics, semi_regular_physics
from .workspace import absolute_pose
from .workspace_indices import evaluate_mapped, evaluate_over_poses
from .workspace_physics import physics_over_poses

AXES = ("x", "y", "z", "roll", "pitch", "yaw")
#: Steps of the outward scan of each travel direction, and the bisection's tolerance (platform
#: radii for translations, radians for rotations).
TRAVEL_STEPS = 200
TRAVEL_TOLERANCE = 1e-6
#: How far the scan looks: translations up to TRAVEL_REACH platform radii, rotations up to 180 deg.
TRAVEL_REACH = 4.0


@dataclass(frozen=True)
class TravelLimits:
    """What bounds the travel, design units: leg_window (6, 2) [min, max] length per leg (None: no
    length limit); joint_angle_deg (base, platform), either None; clearance: least leg distance."""

    leg_window: np.ndarray | None = None
    joint_angle_deg: tuple[float | None, float | None] | None = None
    clearance: float | None = None


def leg_window(leg_length=None, stroke_ratio=None, leg_range=None) -> np.ndarray | None:
    """(6, 2) the length window of each leg: leg_length (min, max) (an actuator's lengths), within
    [hi_i / rho, lo_i rho] for a stroke ratio rho and the legs' range (6, 2) [lo_i, hi_i] over the
    workspace (a pose whose lengths lie there keeps each leg's ratio over the workspace and it
    within rho); None without either limit."""
    window = np.tile([0.0, math.inf], (6, 1))
    if leg_length is not None:
        window[:] = leg_length
    if stroke_ratio is not None and leg_range is not None:
        leg_range = np.asarray(leg_range, dtype=float)
        window[:, 0] = np.maximum(window[:, 0], leg_range[:, 1] / stroke_ratio)
        window[:, 1] = np.minimum(window[:, 1], leg_range[:, 0] * stroke_ratio)
    return None if leg_length is None and stroke_ratio is None else window


def feasible(design, offsets_rad: np.ndarray, limits: TravelLimits) -> np.ndarray:
    """(N,) whether each offset (N, 6) keeps every limit of `limits`."""
    indices = evaluate_over_poses(design, offsets_rad, clearance=limits.clearance is not None)
    ok = np.ones(len(offsets_rad), dtype=bool)
    if limits.leg_window is not None:
        window = np.asarray(limits.leg_window, dtype=float)
        ok &= np.all((indices.leg_lengths >= window[:, 0]) & (indices.leg_lengths <= window[:, 1]), axis=1)
    base_limit, platform_limit = limits.joint_angle_deg or (None, None)
    if base_limit is not None:
        ok &= np.all(indices.base_angle_deg <= base_limit, axis=1)
    if platform_limit is not None:
        ok &= np.all(indices.platform_angle_deg <= platform_limit, axis=1)
    if limits.clearance is not None:
        ok &= indices.clearance >= limits.clearance
    return ok


def _along(axis: int, values: np.ndarray) -> np.ndarray:
    offsets = np.zeros((len(values), 6))
    offsets[:, axis] = values
    return offsets


def axis_travel(design, axis: int, limits: TravelLimits) -> tuple[float, float] | None:
    """[lo, hi] (design units or radians) of `axis` (0..5) alone about the neutral pose; None when
    the neutral pose itself breaks a limit. A direction that never leaves within the scan ends at
    its reach (TRAVEL_REACH platform radii, or pi)."""
    design = np.asarray(design, dtype=float)
    if not feasible(design, np.zeros((1, 6)), limits)[0]:
        return None
    radius = hexagon_radius(design[2], design[3])
    reach, tolerance = (TRAVEL_REACH * radius, TRAVEL_TOLERANCE * radius) if axis < 3 else (math.pi, TRAVEL_TOLERANCE)
    ends = []
    for sign in (-1.0, 1.0):
        steps = sign * np.linspace(0.0, reach, TRAVEL_STEPS + 1)
        ok = feasible(design, _along(axis, steps), limits)
        leaving = np.flatnonzero(~ok)
        if not len(leaving):
            ends.append(steps[-1])
            continue
        inside, outside = steps[leaving[0] - 1], steps[leaving[0]]
        while abs(outside - inside) > tolerance:
            middle = 0.5 * (inside + outside)
            if feasible(design, _along(axis, np.array([middle])), limits)[0]:
                inside = middle
            else:
                outside = middle
        ends.append(inside)
    return float(ends[0]), float(ends[1])


def jacobians_SI(design, offsets_rad: np.ndarray, physics: Physics) -> np.ndarray:
    """(N, 6, 6) J_SI at each offset (N, 6) from the neutral pose (model/physics.py)."""
    design = np.asarray(design, dtype=float)
    poses = absolute_pose(design[4], offsets_rad)
    arguments = {"design": design, "pose": poses[:, :, None], "wrench": np.zeros(6)} | physics.parameters()
    arguments = {name: np.asarray(value, dtype=float) for name, value in arguments.items()}
    return np.asarray(evaluate_mapped(semi_regular_physics(), arguments, len(poses))["J_SI"])


def resolution(jacobians: np.ndarray, step_m: float) -> np.ndarray:
    """(6,) the largest platform error along x, y, z (m) and about them (rad) over the poses when
    every leg errs by at most `step_m`: step_m sum_i |(J^-1)_ji|; inf where J is singular."""
    sigma = np.linalg.svd(jacobians, compute_uv=False)
    regular = sigma[:, -1] > SINGULAR_RTOL * sigma[:, 0]
    if not regular.all():
        return np.full(6, math.inf)
    inverse = np.linalg.inv(jacobians)
    return step_m * np.max(np.abs(inverse).sum(axis=2), axis=0)


def velocity(jacobians: np.ndarray, speed_m_s: float) -> np.ndarray:
    """(6,) the least speed along x, y, z (m/s) and about them (rad/s) over the poses with every
    leg at most `speed_m_s`: speed_m_s / max_i |J_ij|."""
    return speed_m_s / np.max(np.abs(jacobians), axis=(0, 1))


def _pairs(values, names, scale: float = 1.0) -> dict:
    return {name: float(value) * scale for name, value in zip(names, values)}


def datasheet(design, offsets_rad, physics: Physics, actuator=None, limits: TravelLimits = TravelLimits()) -> dict:
    """The data sheet (a JSON-safe dict, SI) of `design` (5,) over offsets (N, 6) (radians) with
    `physics` and `actuator` (model/actuator.py, or None): travel_m, travel_deg, stiffness_N_per_m,
    first_frequency_hz, and with an actuator load_capacity_kg, resolution_m, resolution_rad,
    velocity_m_s, velocity_rad_s (each only when the actuator gives what it needs); `absent`
    names each figure left out and why. Infinite values (a singular pose) are None, named under
    non_finite (json_numbers.strict)."""
    design = np.asarray(design, dtype=float)
    offsets_rad = np.asarray(offsets_rad, dtype=float).reshape(-1, 6)
    unit = physics.unit_m
    travel = [axis_travel(design, axis, limits) for axis in range(6)]
    metres = {a: None if t is None else [t[0] * unit, t[1] * unit] for a, t in zip(AXES[:3], travel[:3])}
    degrees = {a: None if t is None else [math.degrees(t[0]), math.degrees(t[1])] for a, t in zip(AXES[3:], travel[3:])}
    sheet: dict = {"unit_m": unit, "poses": len(offsets_rad), "travel_m": metres, "travel_deg": degrees}
    over = physics_over_poses(design, offsets_rad, physics)
    sheet["stiffness_N_per_m"] = _pairs(np.min(over.translational_stiffness_N_per_m, axis=0), AXES[:3])
    sheet["first_frequency_hz"] = float(np.min(over.first_frequency))
    absent = {}
    need = {
        "load_capacity_kg": "force_N",
        "resolution_m": "resolution_m",
        "resolution_rad": "resolution_m",
        "velocity_m_s": "speed_m_s",
        "velocity_rad_s": "speed_m_s",
    }
    jacobians = jacobians_SI(design, offsets_rad, physics)
    for key, field in need.items():
        value = None if actuator is None else getattr(actuator, field)
        if value is None:
            absent[key] = f"needs the actuator's {field}" + ("" if actuator is not None else " (no physics.actuator)")
            continue
        if key == "load_capacity_kg":
            # weight alone (load case 0) at the payload's com: forces proportional to the mass
            worst = float(np.max(np.abs(over.leg_forces_N[:, 0, :])))
            sheet[key] = value * physics.mass_kg / worst
        elif key.startswith("resolution"):
            errors = resolution(jacobians, value)
            sheet[key] = _pairs(errors[:3], AXES[:3]) if key == "resolution_m" else _pairs(errors[3:], AXES[3:])
        else:
            speeds = velocity(jacobians, value)
            sheet[key] = _pairs(speeds[:3], AXES[:3]) if key == "velocity_m_s" else _pairs(speeds[3:], AXES[3:])
    sheet["absent"] = absent
    return strict(sheet)
