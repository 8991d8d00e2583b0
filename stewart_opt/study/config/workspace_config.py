"""The `workspace` and `constraints` config keys: schema, validation, resolved form.

YAML (every key optional; lengths in the design's unit, angles in degrees):
  workspace:
    translation   {x, y, z: [low, high]}: offsets from the neutral pose [0, 0, zp]; omitted axes 0
    rotation_deg  {roll, pitch, yaw: [low, high]}: R = Rz(yaw) Ry(pitch) Rx(roll) about the platform centre
    samples       corners [default] | {grid: N} (N >= 2 levels per axis) | {poses: [[x, y, z, roll, pitch, yaw], ...]}
                  (at most 15625 poses)
    verify        {grid: N} [5]: the grid every optimum is checked on (N <= 10)
    scale         factor >= 0 on every range, task pose and travel [1.0]
    travel        {x, y, z, roll, pitch, yaw: [low, high]}, each holding 0 (length, degrees): a data
                  sheet's travel, each axis alone from the neutral pose (translation/rotation_deg
                  are one box of all axes at once); with or without a box or task poses
    pivot         [px, py, pz] (platform frame, length): the point the rotations of the box and of
                  the travel turn about [0, 0, 0, the platform centre]; task poses stay poses of
                  the centre; certify needs the centre
  Translations within +-1e12, rotations within +-360 degrees (after the scale).
  constraints:
    stroke_ratio     rho >= 1: every leg's max / min length over the workspace <= rho
    leg_length       {min: Lmin > 0, max: Lmax}: every leg length within [Lmin, Lmax] at every pose
    joint_angle_deg  {base: a, platform: b} in (0, 180]: leg vs base normal z, leg vs platform normal R e_z
    base_radius      {max: Rmax > 0}: the base circumradius
    leg_clearance    d >= 0: least distance between any two leg segments at every pose
Errors are ConfigError(file, dotted key, what is expected).
"""

from __future__ import annotations

import difflib
import math

import numpy as np

from ...model.design import MAX_LENGTH
from ...model.limits import PoseLimits
from ...model.workspace import OFFSET_AXES, ROTATION_AXES, TRANSLATION_AXES, Workspace, sample_count, travel_segments
from ..errors import ConfigError

WORKSPACE_KEYS = ("translation", "rotation_deg", "samples", "verify", "scale", "travel", "pivot")
CONSTRAINT_KEYS = ("stroke_ratio", "leg_length", "joint_angle_deg", "base_radius", "leg_clearance")


def _kind(value) -> str:
    return {dict: "a mapping", list: "a list", str: "a string", type(None): "nothing"}.get(type(value), repr(value))


def checked_mapping(source: str, value, key: str, allowed: tuple[str, ...]) -> dict:
    if not isinstance(value, dict):
        raise ConfigError(source, key, f"expected a mapping with keys from {', '.join(allowed)}, got {_kind(value)}")
    for name in value:
        if not isinstance(name, str) or name not in allowed:
            hint = difflib.get_close_matches(str(name), allowed, n=1)
            suggestion = f" (did you mean '{hint[0]}'?)" if hint else ""
            raise ConfigError(source, f"{key}.{name}", f"unknown key{suggestion}; expected one of {', '.join(allowed)}")
    return value


def checked_number(source: str, value, key: str, minimum: float | None = None, strict: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ConfigError(source, key, f"expected a finite number, got {value!r}")
    if minimum is not None and (value <= minimum if strict else value < minimum):
        raise ConfigError(source, key, f"expected a number {'>' if strict else '>='} {minimum}, got {value}")
    return float(value)


def _integer(source: str, value, key: str, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise ConfigError(source, key, f"expected an integer, got {value!r}")
    if value < minimum:
        raise ConfigError(source, key, f"expected an integer >= {minimum}, got {value}")
    return int(value)


def _within(source: str, values, key: str, limit: float, unit: str) -> None:
    for value in values:
        if abs(value) > limit:
            raise ConfigError(source, key, f"expected values within +-{limit:g} {unit}, got {value:g}")


def _ranges(
    source: str, raw, key: str, axes: tuple[str, ...], unit: str, limit: float
) -> dict[str, tuple[float, float]]:
    if raw is None:
        return {}
    raw = checked_mapping(source, raw, key, axes)
    ranges = {}
    for axis in axes:
        if axis not in raw:
            continue
        bounds = raw[axis]
        if not isinstance(bounds, list) or len(bounds) != 2:
            raise ConfigError(source, f"{key}.{axis}", f"expected a range [low, high] ({unit}), got {bounds!r}")
        low = checked_number(source, bounds[0], f"{key}.{axis}[0]")
        high = checked_number(source, bounds[1], f"{key}.{axis}[1]")
        _within(source, (low, high), f"{key}.{axis}", limit, unit)
        if low > high:
            raise ConfigError(source, f"{key}.{axis}", f"expected low <= high, got [{low}, {high}]")
        ranges[axis] = (low, high)
    return ranges


#: Most levels per axis of a grid: 10^6 poses already take about half a minute to evaluate
#: (the verification grid is evaluated in blocks: 10^6 poses in 360 MB).
MAX_GRID_LEVELS = 10
#: Most sample poses: every one is a set of constraints in the NLP. 15625 (5^6) is the largest
#: the scaling study measured (all three workspace costs within 300 MB); 10^6 ran out of 8 GB.
MAX_SAMPLE_POSES = 15625
#: Largest |translation| (design units) and |rotation| (degrees) of a range or task pose: the
#: design's own bound (squared lengths stay finite; 1e300 overflowed) and one full turn.
MAX_TRANSLATION = MAX_LENGTH
MAX_ROTATION_DEG = 360.0
#: Largest workspace scale (the scaled offsets are bounded as well).
MAX_SCALE = 1e6


def _grid_levels(source: str, value, key: str) -> int:
    levels = _integer(source, value, key, 2)
    if levels > MAX_GRID_LEVELS:
        raise ConfigError(source, key, f"expected at most {MAX_GRID_LEVELS} levels per axis (N^6 poses), got {levels}")
    return levels


def _grid(source: str, raw, key: str) -> int:
    raw = checked_mapping(source, raw, key, ("grid",))
    if "grid" not in raw:
        raise ConfigError(source, f"{key}.grid", "missing; expected an integer >= 2 (levels per axis)")
    return _grid_levels(source, raw["grid"], f"{key}.grid")


def _samples(source: str, raw, key: str):
    if raw is None or raw == "corners":
        return "corners"
    expected = "expected corners, {grid: N} or {poses: [[x, y, z, roll, pitch, yaw], ...]}"
    if not isinstance(raw, dict):
        raise ConfigError(source, key, f"{expected}, got {raw!r}")
    raw = checked_mapping(source, raw, key, ("grid", "poses"))
    if len(raw) != 1:
        raise ConfigError(source, key, f"{expected} (exactly one of grid, poses)")
    if "grid" in raw:
        return {"grid": _grid_levels(source, raw["grid"], f"{key}.grid")}
    poses = raw["poses"]
    if not isinstance(poses, list) or not poses:
        raise ConfigError(
            source, f"{key}.poses", f"expected a non-empty list of [x, y, z, roll, pitch, yaw], got {poses!r}"
        )
    rows = []
    for index, pose in enumerate(poses):
        pose_key = f"{key}.poses[{index}]"
        if not isinstance(pose, list) or len(pose) != 6:
            raise ConfigError(source, pose_key, f"expected [x, y, z, roll, pitch, yaw] (length, degrees), got {pose!r}")
        row = tuple(checked_number(source, value, f"{pose_key}[{axis}]") for axis, value in enumerate(pose))
        _within(source, row[:3], pose_key, MAX_TRANSLATION, "(length)")
        _within(source, row[3:], pose_key, MAX_ROTATION_DEG, "degrees")
        rows.append(row)
    return {"poses": tuple(rows)}


def parse_workspace(raw, source: str) -> Workspace:
    """Validate the `workspace` mapping of a config file into a Workspace; ConfigError on any problem."""
    raw = checked_mapping(source, raw, "workspace", WORKSPACE_KEYS)
    translation = _ranges(
        source, raw.get("translation"), "workspace.translation", TRANSLATION_AXES, "length", MAX_TRANSLATION
    )
    rotation = _ranges(
        source, raw.get("rotation_deg"), "workspace.rotation_deg", ROTATION_AXES, "degrees", MAX_ROTATION_DEG
    )
    travel = _travel(source, raw.get("travel"))
    pivot = _pivot(source, raw.get("pivot"))
    samples = _samples(source, raw.get("samples"), "workspace.samples")
    verify = 5 if raw.get("verify") is None else _grid(source, raw["verify"], "workspace.verify")
    scale = checked_number(source, raw.get("scale", 1.0), "workspace.scale", 0.0)
    if scale > MAX_SCALE:
        raise ConfigError(source, "workspace.scale", f"expected a factor in [0, {MAX_SCALE:g}], got {scale:g}")
    try:
        workspace = Workspace(
            translation, rotation, samples, verify_grid=verify, scale=scale, travel=travel, pivot=pivot
        )
    except ValueError as error:  # anything the checks above let through
        raise ConfigError(source, "workspace", str(error)) from None
    # the scaled offsets too: a scale of 1000 on 1 degree would be 1000 degrees
    ranges = np.abs(
        np.hstack([workspace.axis_ranges(), *(np.stack(pair, axis=1) for pair in travel_segments(workspace))])
    )
    if workspace.samples != "corners" and "poses" in workspace.samples:
        poses = np.abs(np.array(workspace.samples["poses"])) * scale
        poses[:, 3:] = np.radians(poses[:, 3:])
        ranges = np.hstack([ranges, poses.T])
    if ranges[:3].max() > MAX_TRANSLATION or np.degrees(ranges[3:].max()) > MAX_ROTATION_DEG + 1e-9:
        raise ConfigError(
            source,
            "workspace.scale",
            f"scaled offsets must stay within +-{MAX_TRANSLATION:g} (length) and +-{MAX_ROTATION_DEG:g} degrees, "
            f"got scale {scale:g}",
        )
    count = sample_count(workspace)
    if count > MAX_SAMPLE_POSES:
        raise ConfigError(
            source,
            "workspace.samples",
            f"{count} sample poses, expected at most {MAX_SAMPLE_POSES} (each is a set of NLP constraints; "
            "use fewer grid levels, and a finer verify grid)",
        )
    return workspace


def _travel(source: str, raw) -> dict[str, tuple[float, float]]:
    """workspace.travel: per axis a range [low, high] holding 0 (length or degrees)."""
    raw = {} if raw is None else checked_mapping(source, raw, "workspace.travel", OFFSET_AXES)
    travel = {}
    for axes, unit, limit in (
        (TRANSLATION_AXES, "length", MAX_TRANSLATION),
        (ROTATION_AXES, "degrees", MAX_ROTATION_DEG),
    ):
        part = {axis: raw[axis] for axis in axes if axis in raw}
        travel |= _ranges(source, part, "workspace.travel", axes, unit, limit)
    for axis, (low, high) in travel.items():
        if not low <= 0.0 <= high:
            raise ConfigError(
                source,
                f"workspace.travel.{axis}",
                f"expected a range holding 0 (each axis travels from the neutral pose), got [{low:g}, {high:g}]",
            )
    return travel


def _pivot(source: str, raw) -> tuple[float, float, float]:
    """workspace.pivot: [px, py, pz] in the platform frame (length)."""
    if raw is None:
        return (0.0, 0.0, 0.0)
    if not isinstance(raw, list) or len(raw) != 3:
        raise ConfigError(source, "workspace.pivot", f"expected [px, py, pz] (platform frame, length), got {raw!r}")
    pivot = tuple(checked_number(source, value, f"workspace.pivot[{i}]") for i, value in enumerate(raw))
    _within(source, pivot, "workspace.pivot", MAX_TRANSLATION, "(length)")
    return pivot


def parse_constraints(raw, source: str) -> PoseLimits:
    """Validate the `constraints` mapping of a config file (None: no constraints); ConfigError on any problem."""
    if raw is None:
        return PoseLimits()
    raw = checked_mapping(source, raw, "constraints", CONSTRAINT_KEYS)
    stroke_ratio = leg_length = joint_angle = base_radius = clearance = None
    if raw.get("stroke_ratio") is not None:
        stroke_ratio = checked_number(source, raw["stroke_ratio"], "constraints.stroke_ratio", 1.0)
    if raw.get("leg_length") is not None:
        spec = checked_mapping(source, raw["leg_length"], "constraints.leg_length", ("min", "max"))
        for name in ("min", "max"):
            if spec.get(name) is None:
                raise ConfigError(source, f"constraints.leg_length.{name}", "missing; expected a length > 0")
        low = checked_number(source, spec["min"], "constraints.leg_length.min", 0.0, strict=True)
        high = checked_number(source, spec["max"], "constraints.leg_length.max", 0.0, strict=True)
        if low > high:
            raise ConfigError(source, "constraints.leg_length", f"expected min <= max, got min {low} > max {high}")
        leg_length = (low, high)
    if raw.get("joint_angle_deg") is not None:
        spec = checked_mapping(source, raw["joint_angle_deg"], "constraints.joint_angle_deg", ("base", "platform"))
        if not spec:
            raise ConfigError(source, "constraints.joint_angle_deg", "expected at least one of base, platform")
        angles = []
        for name in ("base", "platform"):
            key = f"constraints.joint_angle_deg.{name}"
            angle = None if spec.get(name) is None else checked_number(source, spec[name], key, 0.0, strict=True)
            if angle is not None and angle > 180.0:
                raise ConfigError(source, key, f"expected an angle in (0, 180] degrees, got {angle}")
            angles.append(angle)
        joint_angle = tuple(angles)
    if raw.get("base_radius") is not None:
        spec = checked_mapping(source, raw["base_radius"], "constraints.base_radius", ("max",))
        if "max" not in spec:
            raise ConfigError(source, "constraints.base_radius.max", "missing; expected a radius > 0")
        base_radius = checked_number(source, spec["max"], "constraints.base_radius.max", 0.0, strict=True)
    if raw.get("leg_clearance") is not None:
        clearance = checked_number(source, raw["leg_clearance"], "constraints.leg_clearance", 0.0)
    return PoseLimits(stroke_ratio, leg_length, joint_angle, base_radius, clearance)
