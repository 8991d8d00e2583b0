"""A prescribed workspace: ranges of platform offsets about the neutral pose, and its samples.

Offsets are pose differences from the neutral pose [0, 0, zp, 0, 0, 0]: rows
[dx, dy, dz (design's unit of length), roll, pitch, yaw (radians)], with
R = Rz(yaw) Ry(pitch) Rx(roll) about the platform centre, as in `pose.POSE_NAMES`.
A data sheet's travel is per axis: `travel` holds segments, each axis alone from the neutral
pose. A `pivot` p (platform frame) makes the rotations of the box and of the travel turn about
p instead: the centre moves by p - R p (the platform frame is the base's at the neutral pose),
so the offsets given out are always those of the platform centre.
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
#: Points of a travel segment among the samples: its two ends and three evenly between (with 0).
TRAVEL_SAMPLES = 5
#: Points of a travel segment on the verify grid: 100 steps, so 96 of them the samples never hold.
TRAVEL_VERIFY = 101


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


def _travel(raw: Mapping) -> dict[str, tuple[float, float]]:
    if not isinstance(raw, Mapping):
        raise ValueError(f"travel must be a mapping of {', '.join(OFFSET_AXES)} to [low, high]")
    travel = _ranges(raw, OFFSET_AXES, "travel")
    for axis, (low, high) in travel.items():
        if not low <= 0.0 <= high:
            raise ValueError(f"travel.{axis} must hold 0 (a segment from the neutral pose), got [{low}, {high}]")
    # the column order, whatever order the mapping had
    return {axis: travel[axis] for axis in OFFSET_AXES if axis in travel}


def _pivot(raw) -> tuple[float, float, float]:
    pivot = tuple(float(v) for v in raw)
    if len(pivot) != 3 or not all(math.isfinite(v) for v in pivot):
        raise ValueError(f"pivot must be three finite numbers [px, py, pz], got {raw!r}")
    return pivot


@dataclass(frozen=True)
class Workspace:
    """Ranges of offsets from the neutral pose and how to sample them.

    translation: {x, y, z: (low, high)} in the design's unit of length; rotation_deg:
    {roll, pitch, yaw: (low, high)} in degrees. An omitted axis is fixed at 0; a range
    (v, v) fixes it at v. samples: "corners" (the box vertices, and the neutral offset if inside),
    {"grid": N} (N levels per axis) or {"poses": ((x, y, z, roll, pitch, yaw), ...)} (task
    offsets, degrees). verify_grid: levels per axis of the verification grid. scale
    multiplies every range and every task-pose offset and angle. travel: {x, ..., yaw: (low,
    high)}, each holding 0 (length, degrees): segments of one axis each from the neutral pose,
    TRAVEL_SAMPLES points of each among the samples and TRAVEL_VERIFY on the verify grid,
    scaled too. pivot (3,): the point of the platform (platform frame, length) the box's and the
    travel's rotations turn about [the centre]; task poses stay poses of the centre.
    """

    translation: dict[str, tuple[float, float]] = field(default_factory=dict)
    rotation_deg: dict[str, tuple[float, float]] = field(default_factory=dict)
    samples: str | dict = "corners"
    verify_grid: int = 5
    scale: float = 1.0
    travel: dict[str, tuple[float, float]] = field(default_factory=dict)
    pivot: tuple[float, float, float] = (0.0, 0.0, 0.0)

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
        object.__setattr__(self, "travel", _travel(self.travel))
        object.__setattr__(self, "pivot", _pivot(self.pivot))

    def __hash__(self):
        samples = self.samples if isinstance(self.samples, str) else tuple(self.samples.items())
        return hash(
            (
                tuple(self.translation.items()),
                tuple(self.rotation_deg.items()),
                samples,
                self.verify_grid,
                self.scale,
                tuple(self.travel.items()),
                self.pivot,
            )
        )

    def has_box(self) -> bool:
        """Whether the samples include the box of the ranges: it has ranges, or neither task
        poses nor travel say what the workspace is (then the box is the neutral pose)."""
        return bool(self.translation or self.rotation_deg) or (not self.travel and not self._task_poses())

    def _task_poses(self) -> bool:
        return self.samples != "corners" and "poses" in self.samples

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
        return verify_offsets(self, degrees=True)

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
        config = {
            "translation": {axis: list(bounds) for axis, bounds in self.translation.items()},
            "rotation_deg": {axis: list(bounds) for axis, bounds in self.rotation_deg.items()},
            "samples": samples,
            "verify": {"grid": self.verify_grid},
            "scale": self.scale,
        }
        # only when set, so that the records of workspaces without them do not change
        if self.travel:
            config["travel"] = {axis: list(bounds) for axis, bounds in self.travel.items()}
        if any(self.pivot):
            config["pivot"] = list(self.pivot)
        return config


def in_degrees(offsets: np.ndarray) -> np.ndarray:
    """Offsets (..., 6) with the angle columns converted from radians to degrees (a new array)."""
    converted = np.array(offsets, dtype=float)
    converted[..., 3:] = np.degrees(converted[..., 3:])
    return converted


def _levels(ranges: np.ndarray, count: int) -> list[np.ndarray]:
    # A degenerate axis contributes one value, so it does not multiply the number of poses.
    return [np.array([low]) if low == high else np.linspace(low, high, count) for low, high in ranges]


def rotate(points: np.ndarray, angles: np.ndarray) -> np.ndarray:
    """R points for R = Rz(yaw) Ry(pitch) Rx(roll): points (3,) or (N, 3), angles (N, 3) radians -> (N, 3)."""
    points = np.broadcast_to(np.asarray(points, dtype=float), angles.shape)
    (cr, cp, cy), (sr, sp, sy) = np.cos(angles).T, np.sin(angles).T
    x, y, z = points.T
    y, z = cr * y - sr * z, sr * y + cr * z  # Rx(roll)
    x, z = cp * x + sp * z, -sp * x + cp * z  # Ry(pitch)
    x, y = cy * x - sy * y, sy * x + cy * y  # Rz(yaw)
    return np.stack([x, y, z], axis=-1)


def about_pivot(offsets: np.ndarray, pivot, degrees: bool = False) -> np.ndarray:
    """Offsets (N, 6) whose rotations turn about `pivot` (3,) (platform frame, length), as offsets
    of the platform centre: translation t + p - R p (a new array; unchanged for the centre)."""
    offsets = np.array(offsets, dtype=float).reshape(-1, 6)
    if not any(pivot):
        return offsets
    angles = np.radians(offsets[:, 3:]) if degrees else offsets[:, 3:]
    offsets[:, :3] += np.asarray(pivot, dtype=float) - rotate(pivot, angles)
    return offsets


def _box_grid(workspace: Workspace, levels: int, degrees: bool) -> np.ndarray:
    axes = _levels(workspace.axis_ranges(degrees), levels)
    # the rows of itertools.product(*axes) (last axis fastest), built as one array: a list of
    # 10^6 tuples would take 200 MB
    return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 6)


def grid_offsets(workspace: Workspace, levels: int, degrees: bool = False) -> np.ndarray:
    """Offsets (levels^k, 6) of the full grid, k the number of non-degenerate axes (angles in
    radians, in degrees with `degrees`; about the pivot)."""
    if isinstance(levels, bool) or not isinstance(levels, int) or levels < 2:
        raise ValueError(f"grid levels must be an integer >= 2, got {levels!r}")
    return about_pivot(_box_grid(workspace, levels, degrees), workspace.pivot, degrees)


def travel_segments(workspace: Workspace, degrees: bool = False) -> list[tuple[np.ndarray, np.ndarray]]:
    """The travel as [(low (6,), high (6,)), ...] offsets, one non-zero axis each, scaled (angles
    in radians, in degrees with `degrees`; the pivot not applied: a segment is a box of one axis)."""
    segments = []
    for axis, bounds in workspace.travel.items():
        column = OFFSET_AXES.index(axis)
        low, high = np.zeros(6), np.zeros(6)
        low[column], high[column] = np.asarray(bounds) if degrees or column < 3 else np.radians(bounds)
        segments.append((workspace.scale * low, workspace.scale * high))
    return segments


def travel_offsets(workspace: Workspace, points: int, degrees: bool = False) -> np.ndarray:
    """Offsets (n, 6) of `points` evenly spaced along each travel segment, ends included, and
    the neutral offset once (before the pivot; rows unique, in axis order)."""
    rows = [np.zeros((1, 6))] if workspace.travel else []
    for low, high in travel_segments(workspace, degrees):
        rows.append(np.linspace(low, high, points))
    return _new_rows(np.zeros((0, 6)), np.vstack(rows)) if rows else np.zeros((0, 6))


def _new_rows(held: np.ndarray, extra: np.ndarray) -> np.ndarray:
    """The rows of extra (k, 6) that neither held (n, 6) nor an earlier row of extra holds, in order."""
    extra = np.ascontiguousarray(extra, dtype=float) + 0.0  # -0.0 as 0.0: rows compared as bytes
    held = np.ascontiguousarray(held, dtype=float).reshape(-1, 6) + 0.0
    row = np.dtype((np.void, 6 * extra.itemsize))
    keys = extra.view(row).ravel()
    _, first = np.unique(keys, return_index=True)
    fresh = np.zeros(len(extra), dtype=bool)
    fresh[first] = True
    fresh &= ~np.isin(keys, held.view(row).ravel())
    return extra[fresh]


def _with_travel(workspace: Workspace, held: np.ndarray, points: int, degrees: bool) -> np.ndarray:
    """held (n, 6) and the points of the travel (`points` per segment, about the pivot) it lacks."""
    if not workspace.travel:
        return held
    travel = about_pivot(travel_offsets(workspace, points, degrees), workspace.pivot, degrees)
    return np.vstack([held, _new_rows(held, travel)])


def grid_pose_count(workspace: Workspace, levels: int) -> int:
    """Rows of `grid_offsets(workspace, levels)` (levels^k), counted without building the grid."""
    ranges = workspace.axis_ranges()
    return levels ** int(np.sum(ranges[:, 0] != ranges[:, 1]))


def sample_count(workspace: Workspace) -> int:
    """Rows of `sample_offsets(workspace)`, counted without building them (a grid beyond any
    admitted size: with the travel's points, an upper bound)."""
    if workspace.samples == "corners":
        return len(sample_offsets(workspace))  # at most 65 and the travel's
    if "grid" in workspace.samples:
        count = grid_pose_count(workspace, workspace.samples["grid"]) if workspace.has_box() else 0
    else:
        count = len(workspace.samples["poses"])
    if not workspace.travel:
        return count
    travel = len(travel_offsets(workspace, TRAVEL_SAMPLES))
    return count + travel if count > MAX_COUNTED else len(sample_offsets(workspace))


#: Most box samples sample_count builds to count the travel's points among them exactly.
MAX_COUNTED = 100_000


def verify_offsets(workspace: Workspace, degrees: bool = False) -> np.ndarray:
    """Offsets (n, 6) of the verification grid: `grid_offsets(workspace, workspace.verify_grid)`
    (no box: none), then the TRAVEL_VERIFY points of each travel segment not on it (angles in
    radians, in degrees with `degrees`)."""
    if not workspace.travel:
        return grid_offsets(workspace, workspace.verify_grid, degrees)
    grid = grid_offsets(workspace, workspace.verify_grid, degrees) if workspace.has_box() else np.zeros((0, 6))
    return _with_travel(workspace, grid, TRAVEL_VERIFY, degrees)


def sample_offsets(workspace: Workspace, degrees: bool = False) -> np.ndarray:
    """Offsets (N, 6) the costs and constraints are imposed on.

    corners: the neutral offset 0 first when it lies in the box (not otherwise: the samples are
    the workspace's own poses), then the 2^k vertices of the box of the k non-degenerate axes
    (a vertex equal to 0 is not repeated); grid: `grid_offsets` with N
    levels; poses: the task offsets, scaled, angles converted to radians (kept in degrees with
    `degrees`). Then the TRAVEL_SAMPLES points of each travel segment not among them; the box's
    and the travel's rotations about the pivot (the task poses are the centre's own).
    """
    if not (workspace.has_box() or workspace._task_poses()):
        return _with_travel(workspace, np.zeros((0, 6)), TRAVEL_SAMPLES, degrees)
    return _with_travel(workspace, _samples_of(workspace, degrees), TRAVEL_SAMPLES, degrees)


def _samples_of(workspace: Workspace, degrees: bool) -> np.ndarray:
    """The samples of the box or the task poses alone (`sample_offsets` without the travel)."""
    if workspace.samples == "corners":
        ranges = workspace.axis_ranges(degrees)
        vertices = np.array(list(itertools.product(*[sorted({low, high}) for low, high in ranges])), dtype=float)
        vertices = vertices.reshape(-1, 6)
        if np.all((ranges[:, 0] <= 0.0) & (0.0 <= ranges[:, 1])):
            vertices = np.vstack([np.zeros((1, 6)), vertices[np.any(vertices != 0.0, axis=1)]])
        return about_pivot(vertices, workspace.pivot, degrees)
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
