"""Inputs of `evaluate` beyond a design: a general 6-6 architecture file, a pose, a workspace file.

Architecture YAML:
  base          six [x, y] (or [x, y, z]) base joints in the base frame (length)
  platform      six [x, y] (or [x, y, z]) platform joints in the platform frame, in one plane
                z = const (length); leg i joins base[i] to platform[i]
  three_points  optional, as in a run config: {joints: [i, j, k]} [1, 3, 5] or
                {coordinates: [[x, y] x 3]} in units of the platform radius (the largest
                distance of a platform joint from the platform frame's z axis)
Errors are ConfigError(file or option, key, what is expected).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ...model.design import MAX_LENGTH, parse_number
from ...model.physics import Physics
from ...model.pose import POSE_NAMES
from ...model.three_points import ThreePoints
from ...model.workspace import Workspace
from ..errors import ConfigError
from .run_config import one_run, parse_config
from .workspace_config import MAX_ROTATION_DEG
from .yaml_file import read_yaml

ARCHITECTURE_KEYS = ("base", "platform", "three_points")


@dataclass(frozen=True)
class Architecture:
    """A general 6-6 architecture: base (6, 3) in the base frame, platform (6, 3) in the platform frame."""

    base: np.ndarray
    platform: np.ndarray
    three_points: ThreePoints
    source: str = ""


def _joints(source: str, raw, key: str) -> np.ndarray:
    expected = "expected six [x, y] or [x, y, z] joints (length)"
    if not isinstance(raw, list) or len(raw) != 6:
        raise ConfigError(source, key, f"{expected}, got {raw!r}")
    rows = []
    for index, row in enumerate(raw):
        if not isinstance(row, list) or len(row) not in (2, 3):
            raise ConfigError(source, f"{key}[{index}]", f"{expected}, got {row!r}")
        for value in row:
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise ConfigError(source, f"{key}[{index}]", f"expected finite numbers, got {row!r}")
            if abs(value) > MAX_LENGTH:  # beyond, products of coordinates overflow in the model
                raise ConfigError(source, f"{key}[{index}]", f"expected coordinates within +-{MAX_LENGTH:g}, got {row}")
        rows.append([float(v) for v in row] + [0.0] * (3 - len(row)))
    return np.array(rows)


def _three_points(source: str, raw) -> ThreePoints:
    if raw is None:
        return ThreePoints()
    # The run config owns the three_points schema; a minimal document reuses its parser and messages.
    return parse_config({"three_points": raw, "random_starts": {"count": 1}}, source).three_points


def load_architecture(path: str | Path) -> Architecture:
    """Read and validate an architecture file; ConfigError (file, key, expectation) on any problem."""
    source = str(path)
    raw = read_yaml(path)
    if not isinstance(raw, dict):
        raise ConfigError(source, "top level", "expected a mapping with base, platform and optional three_points")
    for name in raw:
        if name not in ARCHITECTURE_KEYS:
            raise ConfigError(source, str(name), f"unknown key; expected one of {', '.join(ARCHITECTURE_KEYS)}")
    for name in ("base", "platform"):
        if name not in raw:
            raise ConfigError(source, name, "missing; expected six [x, y] joints (length)")
    base = _joints(source, raw["base"], "base")
    platform = _joints(source, raw["platform"], "platform")
    if np.ptp(platform[:, 2]) > 1e-12 * max(1.0, float(np.abs(platform).max())):
        raise ConfigError(source, "platform", "expected joints in one plane z = const of the platform frame")
    if np.max(np.linalg.norm(platform[:, :2], axis=1)) == 0.0:
        raise ConfigError(source, "platform", "expected joints not all on the platform axis (zero-size platform)")
    three_points = _three_points(source, raw.get("three_points"))
    if three_points.joints is not None:
        chosen = platform[[j - 1 for j in three_points.joints], :2]
        e1, e2 = chosen[0] - chosen[2], chosen[1] - chosen[2]
        if abs(e1[0] * e2[1] - e1[1] * e2[0]) <= 1e-12 * max(1e-300, e1 @ e1, e2 @ e2):
            raise ConfigError(source, "three_points.joints", f"joints {list(three_points.joints)} are collinear")
    return Architecture(base, platform, three_points, source)


def parse_pose(text: str, option: str = "--pose") -> np.ndarray:
    """'x=..,y=..,z=..,roll=..,pitch=..,yaw=..' (length, degrees; omitted: 0) -> pose (6,) in radians.

    Each coordinate once; lengths within +-MAX_LENGTH, angles within +-360 degrees. `option` names
    the argument in errors (--pose for an absolute pose, --offset for one about the neutral pose:
    the same form)."""
    values = dict.fromkeys(POSE_NAMES, 0.0)
    given: set[str] = set()
    for item in filter(None, (part.strip() for part in text.split(","))):
        name, sep, value = item.partition("=")
        name = name.strip()
        if not sep:
            raise ConfigError(option, "", f"item '{item}' is not of the form name=value")
        if name not in POSE_NAMES:
            raise ConfigError(option, "", f"unknown pose coordinate '{name}'; expected {', '.join(POSE_NAMES)}")
        if name in given:
            raise ConfigError(option, "", f"'{name}' is given twice")
        given.add(name)
        limit = MAX_LENGTH if name in ("x", "y", "z") else MAX_ROTATION_DEG
        try:
            values[name] = parse_number(value, f"'{name}'", limit)
        except ValueError as error:
            raise ConfigError(option, "", str(error)) from None
    pose = np.array([values[name] for name in POSE_NAMES])
    pose[3:] = np.radians(pose[3:])
    return pose


def parse_length(text: str | None) -> float | None:
    """--length L: a decimal number in (0, MAX_LENGTH] (length), or None."""
    if text is None:
        return None
    try:
        value = parse_number(text, "L", MAX_LENGTH)
    except ValueError as error:
        raise ConfigError("--length", "", f"expected a number > 0: {error}") from None
    if value <= 0:
        raise ConfigError("--length", "", f"expected a number > 0, got {text}")
    return value


@dataclass(frozen=True)
class WorkspaceFile:
    """What `evaluate --workspace` takes from a file: the workspace, the three points and L
    (and, for `--certify`, the jacobian and the constraints)."""

    workspace: Workspace
    three_points: ThreePoints
    length: float | None
    jacobian: str = "M"
    constraints: object = None
    physics: Physics | None = None


def load_workspace_file(path: str | Path) -> WorkspaceFile:
    """A run config (or a file with only workspace [, three_points, constraints, jacobian, length]).

    Validated by the run config's own schema; ConfigError if it has no workspace key.
    """
    config = run_config_with(path, "workspace", "{translation, rotation_deg, samples, verify}")
    return WorkspaceFile(
        config.workspace, config.three_points, config.length, config.jacobian, config.constraints, config.physics
    )


def run_config_with(path: str | Path, key: str, expected: str, command: str = "evaluate"):
    """The run config of a file that must hold `key`, validated by the run config's own schema
    (a file of some keys only gets a start to satisfy it); ConfigError naming the file and key,
    and for an actuators catalogue (`command` takes one run)."""
    source = str(path)
    raw = read_yaml(path)
    if not isinstance(raw, dict):
        raise ConfigError(source, "top level", f"expected a mapping with a {key} key")
    if raw.get(key) is None:
        raise ConfigError(source, key, f"missing; expected {expected}")
    document = dict(raw)
    if "initial_guesses" not in document and "random_starts" not in document:
        document["random_starts"] = {"count": 1}  # a file of some keys only: a start only to satisfy the schema
    return one_run(parse_config(document, str(path), default_name=Path(path).stem), command)


def load_physics_file(path: str | Path) -> Physics:
    """The physics block of a run config (or of a file with only physics [and other run-config keys]).

    Validated by the run config's own schema; ConfigError if it has no physics key.
    """
    return run_config_with(path, "physics", "{unit_m, payload, leg_stiffness_N_per_m, ...}").physics
