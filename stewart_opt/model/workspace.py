"""A prescribed workspace: ranges of platform offsets about the neutral pose, and its samples.

Offsets are pose differences from the neutral pose [0, 0, zp, 0, 0, 0]: rows
[dx, dy, dz (design's unit of length), roll, pitch, yaw (radians)], with
R = Rz(yaw) Ry(pitch) Rx(roll) about the platform centre, as in `pose.POSE_NAMES`.
Pure geometry: nothing here knows about NLPs.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from .arguments import did_you_mean

TRANSLATION_AXES: tuple[str, ...] = ("x", "y", "z")
ROTATION_AXES: tuple[str, ...] = ("roll", "pitch", "yaw")
#: Column order of an offset row (and of a pose).
OFFSET_AXES: tuple[str, ...] = TRANSLATION_AXES + ROTATION_AXES
SAMPLE_KINDS: tuple[str, ...] = ("corners", "grid", "poses")


def _ranges(raw: Mapping, axes: tuple[str, ...], what: str) -> dict[str, tuple[float, float]]:
    if not isinstance(raw, Mapping):
        raise ValueError(f"{what} must be a mapping of {', '.join(axes)} to [low, high]")
    ranges = {}
    for axis, bounds in raw.items():
        if axis not in axes:
            raise ValueError(f"{what} has unknown axis {axis!r}{did_you_mean(axis, axes)}; expected {', '.join(axes)}")
        low, high = (float(v) for v in bounds)
        if not (math.isfinite(low) and math.isfinite(high)):
            raise ValueError(f"{what}.{axis} must be finite, got [{low}, {high}]")
        if low > high:
            raise ValueError(f"{what}.{axis} must have low <= high, got [{low}, {high}]")
        ranges[axis] = (low, high)
    return ranges


def _samples(samples):
    if samples == "corners":
        return samples
    if not isinstance(samples, Mapping) or len(samples) != 1 or next(iter(samples)) not in ("grid", "poses"):
        raise ValueError(f"samples must be 'corners', {{'grid': N}} or {{'poses': [...]}}, got {samples!r}")
    if "grid" in samples:
        levels = samples["grid"]
        if isinstance(levels, bool) or not isinstance(levels, int) or levels < 2:
            raise ValueError(f"samples.grid must be an integer >= 2, got {levels!r}")
        return {"grid": int(levels)}
    poses = tuple(tuple(float(v) for v in pose) for pose in samples["poses"])
    if not poses or any(len(pose) != 6 for pose in poses):
        raise ValueError("samples.poses must be a non-empty list of [x, y, z, roll, pitch, yaw] offsets")
    if not all(math.isfinite(v) for pose in poses for v in pose):
        raise ValueError("samples.poses must hold finite numbers")
    return {"poses": poses}


@dataclass(frozen=True)
class Workspace:
    """Ranges of offsets from the neutral pose and how to sample them.

    translation: {x, y, z: (low, high)} in the design's unit of length; rotation_deg:
    {roll, pitch, yaw: (low, high)} in degrees. An omitted axis is fixed at 0; a range
    (v, v) fixes it at v. samples: "corners" (the box vertices, and the neutral offset if inside),
    {"grid": N} (N levels per axis) or {"poses": ((x, y, z, roll, pitch, yaw), ...)} (task
    offsets, degrees). verify_grid: levels per axis of the verification grid. scale
    multiplies every range and every task-pose offset and angle.
    """

    translation: dict[str, tuple[float, float]] = field(default_factory=dict)
    rotation_deg: dict[str, tuple[float, float]] = field(default_factory=dict)
    samples: str | dict = "corners"
    verify_grid: int = 5
    scale: float = 1.0

    def __post_init__(self):
        object.__setattr__(self, "translation", _ranges(self.translation, TRANSLATION_AXES, "translation"))
        object.__setattr__(self, "rotation_deg", _ranges(self.rotation_deg, ROTATION_AXES, "rotation_deg"))
        object.__setattr__(self, "samples", _samples(self.samples))
        if isinstance(self.verify_grid, bool) or not isinstance(self.verify_grid, int) or self.verify_grid < 2:
            raise ValueError(f"verify_grid must be an integer >= 2, got {self.verify_grid!r}")
        scale = float(self.scale)
        if not math.isfinite(scale) or scale < 0:
            raise ValueError(f"scale must be a finite number >= 0, got {self.scale!r}")
        object.__setattr__(self, "scale", scale)

    def __hash__(self):
        samples = self.samples if isinstance(self.samples, str) else tuple(self.samples.items())
        return hash(
            (tuple(self.translation.items()), tuple(self.rotation_deg.items()), samples, self.verify_grid, self.scale)
        )

    def axis_ranges(self, degrees: bool = False) -> np.ndarray:
        """(6, 2) scaled [low, high] per offset column; angles in radians (in degrees with
        `degrees`), omitted axes [0, 0]."""
        ranges = np.zeros((6, 2))
        for column, axis in enumerate(OFFSET_AXES):
            if axis in self.translation:
                ranges[column] = self.translation[axis]
            elif axis in self.rotation_deg:
                bounds = np.asarray(self.rotation_deg[axis], dtype=float)
                ranges[column] = bounds if degrees else np.radians(bounds)
        return self.scale * ranges

    def sample_offsets(self) -> np.ndarray:
        """(N, 6) the offsets the costs and constraints are imposed on (`sample_offsets`), angles
        in degrees (built from the degree ranges, so 30 stays 30)."""
        return sample_offsets(self, degrees=True)

    def verify_offsets(self) -> np.ndarray:
        """(n, 6) the offsets of the verify grid (`verify_offsets`), angles in degrees."""
        return grid_offsets(self, self.verify_grid, degrees=True)

    def grid_offsets(self, levels: int) -> np.ndarray:
        """(levels^k, 6) the full grid of `levels` per non-degenerate axis (`grid_offsets`),
        angles in degrees."""
        return grid_offsets(self, levels, degrees=True)

    def sample_offsets_rad(self) -> np.ndarray:
        """(N, 6) `sample_offsets()` with the angles in radians (the model's unit)."""
        return sample_offsets(self)

    def verify_offsets_rad(self) -> np.ndarray:
        """(n, 6) `verify_offsets()` with the angles in radians."""
        return verify_offsets(self)

    def to_config(self) -> dict:
        """The YAML form of this workspace (JSON-safe)."""
        if self.samples == "corners":
            samples = "corners"
        elif "grid" in self.samples:
            samples = {"grid": self.samples["grid"]}
        else:
            samples = {"poses": [list(pose) for pose in self.samples["poses"]]}
        return {
            "translation": {axis: list(bounds) for axis, bounds in self.translation.items()},
            "rotation_deg": {axis: list(bounds) for axis, bounds in self.rotation_deg.items()},
            "samples": samples,
            "verify": {"grid": self.verify_grid},
            "scale": self.scale,
        }


def in_degrees(offsets: np.ndarray) -> np.ndarray:
    """Offsets (..., 6) with the angle columns converted from radians to degrees (a new array)."""
    converted = np.array(offsets, dtype=float)
    converted[..., 3:] = np.degrees(converted[..., 3:])
    return converted


def _levels(ranges: np.ndarray, count: int) -> list[np.ndarray]:
    # A degenerate axis contributes one value, so it does not multiply the number of poses.
    return [np.array([low]) if low == high else np.linspace(low, high, count) for low, high in ranges]


def grid_offsets(workspace: Workspace, levels: int, degrees: bool = False) -> np.ndarray:
    """Offsets (levels^k, 6) of the full grid, k the number of non-degenerate axes (angles in
    radians, in degrees with `degrees`)."""
    if isinstance(levels, bool) or not isinstance(levels, int) or levels < 2:
        raise ValueError(f"grid levels must be an integer >= 2, got {levels!r}")
    axes = _levels(workspace.axis_ranges(degrees), levels)
    # the rows of itertools.product(*axes) (last axis fastest), built as one array: a list of
    # 10^6 tuples would take 200 MB
    return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 6)


def grid_pose_count(workspace: Workspace, levels: int) -> int:
    """Rows of `grid_offsets(workspace, levels)` (levels^k), counted without building the grid."""
    ranges = workspace.axis_ranges()
    return levels ** int(np.sum(ranges[:, 0] != ranges[:, 1]))


def sample_count(workspace: Workspace) -> int:
    """Rows of `sample_offsets(workspace)`, counted without building them."""
    if workspace.samples == "corners":
        return len(sample_offsets(workspace))  # at most 65
    if "grid" in workspace.samples:
        return grid_pose_count(workspace, workspace.samples["grid"])
    return len(workspace.samples["poses"])


def verify_offsets(workspace: Workspace) -> np.ndarray:
    """Offsets (n, 6) of the verification grid: `grid_offsets(workspace, workspace.verify_grid)`."""
    return grid_offsets(workspace, workspace.verify_grid)


def sample_offsets(workspace: Workspace, degrees: bool = False) -> np.ndarray:
    """Offsets (N, 6) the costs and constraints are imposed on.

    corners: the neutral offset 0 first when it lies in the box (not otherwise: the samples are
    the workspace's own poses), then the 2^k vertices of the box of the k non-degenerate axes
    (a vertex equal to 0 is not repeated); grid: `grid_offsets` with N
    levels; poses: the task offsets, scaled, angles converted to radians (kept in degrees with
    `degrees`).
    """
    if workspace.samples == "corners":
        ranges = workspace.axis_ranges(degrees)
        vertices = np.array(list(itertools.product(*[sorted({low, high}) for low, high in ranges])), dtype=float)
        vertices = vertices.reshape(-1, 6)
        if not np.all((ranges[:, 0] <= 0.0) & (0.0 <= ranges[:, 1])):
            return vertices
        vertices = vertices[np.any(vertices != 0.0, axis=1)]
        return np.vstack([np.zeros((1, 6)), vertices])
    if "grid" in workspace.samples:
        return grid_offsets(workspace, workspace.samples["grid"], degrees)
    poses = np.array(workspace.samples["poses"], dtype=float).reshape(-1, 6)
    if not degrees:
        poses[:, 3:] = np.radians(poses[:, 3:])
    return workspace.scale * poses


def absolute_pose(zp: float, offset) -> np.ndarray:
    """Pose [x, y, z, roll, pitch, yaw] = offset + [0, 0, zp, 0, 0, 0]; offset (6,) or (N, 6)."""
    offset = np.asarray(offset, dtype=float)
    if offset.shape[-1] != 6:
        raise ValueError(f"an offset has 6 entries [x, y, z, roll, pitch, yaw], got shape {offset.shape}")
    return offset + np.array([0.0, 0.0, zp, 0.0, 0.0, 0.0])


def offset_record(offset) -> dict[str, float]:
    """An offset (6,) as {x, y, z (length), roll, pitch, yaw (degrees)} of plain floats."""
    offset = np.asarray(offset, dtype=float)
    values = np.concatenate([offset[:3], np.degrees(offset[3:])])
    return {axis: float(value) for axis, value in zip(OFFSET_AXES, values)}
