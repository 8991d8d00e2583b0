"""Indices of a design over many poses: M and J by SVD, leg lengths, joint angles, clearance.

The verification path of the workspace costs and constraints: the model's CasADi Functions
mapped over the poses, then numpy's SVD, independently of any NLP reformulation.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import casadi as ca
import numpy as np

from .arguments import checked_length, checked_three_points
from .clearance import leg_clearance
from .design import DESIGN_NAMES, design_vector, hexagon_radius
from .functions import general_model, semi_regular_model
from .indices import SINGULAR_RTOL, Indices, indices_from_matrices
from .json_numbers import strict
from .pose_geometry import pose_geometry
from .three_points import ThreePoints
from .workspace import absolute_pose, in_degrees, offset_record

#: Points per call of a mapped Function: building a map costs time linear in its size, so
#: large sets of poses go through one cached map of this size, chunk by chunk.
CHUNK = 1024


@lru_cache(maxsize=32)
def _mapped(function: ca.Function, count: int) -> ca.Function:
    return function.map(count, "serial")


def evaluate_mapped(function: ca.Function, arguments: dict[str, np.ndarray], count: int) -> dict[str, np.ndarray]:
    """Evaluate `function` at `count` points, numpy in and out.

    arguments: name -> array (count, rows, columns) (one value per point) or (rows, columns)
    (the same for all). Returns name -> (count, rows, columns) for every output. The mapped
    Function reads and writes numpy buffers directly, which avoids converting large DMs.
    """
    inputs = []
    for index in range(function.n_in()):
        rows, columns = function.size_in(index)
        value = np.asarray(arguments[function.name_in(index)], dtype=float).reshape(-1, rows, columns)
        # CasADi is column-major: per point, its (rows, columns) block is the numpy transpose.
        inputs.append(np.broadcast_to(value, (count, rows, columns)).transpose(0, 2, 1))
    outputs = [np.zeros((count,) + function.size_out(index)[::-1]) for index in range(function.n_out())]
    size = min(count, CHUNK)
    mapped = _mapped(function, size)
    for start in range(0, count, size):
        stop = min(start + size, count)
        # The last chunk is padded with its final point, whose results are dropped.
        rows = np.minimum(np.arange(start, start + size), stop - 1)
        buffer, evaluate = mapped.buffer()
        chunk_inputs = [np.ascontiguousarray(value[rows]) for value in inputs]
        chunk_outputs = [np.zeros((size,) + value.shape[1:]) for value in outputs]
        for index, value in enumerate(chunk_inputs):
            buffer.set_arg(index, memoryview(value))
        for index, value in enumerate(chunk_outputs):
            buffer.set_res(index, memoryview(value))
        evaluate()
        for value, chunk in zip(outputs, chunk_outputs):
            value[start:stop] = chunk[: stop - start]
    return {function.name_out(i): value.transpose(0, 2, 1) for i, value in enumerate(outputs)}


def singular_values(matrices: np.ndarray) -> np.ndarray:
    """Descending singular values (N, n) of a stack (N, n, n); rows with non-finite entries are 0."""
    finite = np.all(np.isfinite(matrices), axis=(1, 2))
    sigma = np.zeros(matrices.shape[:2])
    if finite.any():
        sigma[finite] = np.linalg.svd(matrices[finite], compute_uv=False)
    return sigma


def condition_numbers(sigma: np.ndarray) -> np.ndarray:
    """sigma_max / sigma_min per row; inf where singular (sigma_min <= SINGULAR_RTOL sigma_max)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        cond = sigma[:, 0] / sigma[:, -1]
    return np.where((sigma[:, -1] <= SINGULAR_RTOL * sigma[:, 0]) | ~np.isfinite(cond), math.inf, cond)


def _angles_deg(legs: np.ndarray, axes: np.ndarray) -> np.ndarray:
    """Angles (degrees) between leg vectors (N, 6, 3) and axes (N, 3) as (N, 6); a leg of zero
    length has angle 0. atan2 of |cross| and dot is accurate to rounding near 0 and 180 deg,
    where arccos of the rows' cosines (pose_geometry) errs by up to sqrt(eps) radians."""
    axes = np.broadcast_to(axes[:, None, :], legs.shape)
    return np.degrees(np.arctan2(np.linalg.norm(np.cross(legs, axes), axis=-1), np.einsum("...i,...i", legs, axes)))


@dataclass(frozen=True)
class WorkspaceIndices:
    """Per-pose indices of one design over N offsets (rows [dx, dy, dz, roll, pitch, yaw]).

    offsets (N, 6) and worst_pose (6,) have their angles in degrees, offsets_rad and
    worst_pose_rad in radians (what the model computes with). cond_M, min_sigma_M (N,); cond_J
    (N,) or None (no length L given); leg_lengths (N, 6) (length); base_angle_deg (N, 6): leg
    vs the base normal z at the base joint;
    platform_angle_deg (N, 6): leg vs the platform normal R e_z at the platform joint;
    clearance (N,): least distance between two legs (length). base_radius: the base
    circumradius (length). A singular pose has cond inf.
    """

    offsets_rad: np.ndarray
    cond_M: np.ndarray
    min_sigma_M: np.ndarray
    cond_J: np.ndarray | None
    leg_lengths: np.ndarray
    base_angle_deg: np.ndarray
    platform_angle_deg: np.ndarray
    clearance: np.ndarray
    base_radius: float
    length: float | None = None

    @property
    def offsets(self) -> np.ndarray:
        """(N, 6) the offsets [dx, dy, dz (length), roll, pitch, yaw (degrees)]."""
        return in_degrees(self.offsets_rad)

    @property
    def worst_cond_M(self) -> float:
        return float(np.max(self.cond_M))

    @property
    def mean_cond_M(self) -> float:
        return float(np.mean(self.cond_M))

    @property
    def conditioning_index(self) -> float:
        """Mean over the poses of 1 / cond(M) (0 at a singular pose), in [0, 1]."""
        return float(np.mean(1.0 / self.cond_M))

    @property
    def worst_min_sigma_M(self) -> float:
        return float(np.min(self.min_sigma_M))

    @property
    def worst_cond_J(self) -> float | None:
        return None if self.cond_J is None else float(np.max(self.cond_J))

    @property
    def mean_cond_J(self) -> float | None:
        return None if self.cond_J is None else float(np.mean(self.cond_J))

    @property
    def worst_index(self) -> int:
        """Row of the offset with the largest cond(M) (the first of them if several)."""
        return int(np.argmax(self.cond_M))

    @property
    def worst_pose(self) -> np.ndarray:
        """Offset (6,) of the largest cond(M), angles in degrees."""
        return in_degrees(self.worst_pose_rad)

    @property
    def worst_pose_rad(self) -> np.ndarray:
        """Offset (6,) of the largest cond(M), angles in radians."""
        return self.offsets_rad[self.worst_index]

    @property
    def leg_range(self) -> np.ndarray:
        """(6, 2): [min, max] length of each leg over the poses."""
        return np.stack([self.leg_lengths.min(axis=0), self.leg_lengths.max(axis=0)], axis=1)

    @property
    def stroke_ratio(self) -> np.ndarray:
        """(6,): max / min length of each leg over the poses (inf for a leg of zero length)."""
        low, high = self.leg_range.T
        with np.errstate(divide="ignore"):
            return np.where(low > 0, high / np.where(low > 0, low, 1.0), math.inf)

    @property
    def max_base_angle_deg(self) -> float:
        return float(np.max(self.base_angle_deg))

    @property
    def max_platform_angle_deg(self) -> float:
        return float(np.max(self.platform_angle_deg))

    @property
    def min_clearance(self) -> float:
        return float(np.min(self.clearance))

    def to_json(self, per_pose: bool = False) -> dict:
        """Summary as a JSON-safe dict (json_numbers.strict: infinite or undefined values null, named
        under non_finite); angles in degrees.

        per_pose adds the per-pose arrays under "per_pose".
        """
        record = {
            "poses": int(len(self.offsets_rad)),
            "worst_cond_M": self.worst_cond_M,
            "mean_cond_M": self.mean_cond_M,
            "conditioning_index": self.conditioning_index,
            "worst_min_sigma_M": self.worst_min_sigma_M,
            "worst_cond_J": self.worst_cond_J,
            "mean_cond_J": self.mean_cond_J,
            "length": self.length,
            "worst_pose": offset_record(self.worst_pose_rad),
            "leg_range": self.leg_range,
            "stroke_ratio": self.stroke_ratio,
            "max_stroke_ratio": float(np.max(self.stroke_ratio)),
            "max_base_angle_deg": self.max_base_angle_deg,
            "max_platform_angle_deg": self.max_platform_angle_deg,
            "min_clearance": self.min_clearance,
            "base_radius": self.base_radius,
        }
        if per_pose:
            record["per_pose"] = {
                "offsets": [offset_record(offset) for offset in self.offsets_rad],
                "cond_M": self.cond_M,
                "min_sigma_M": self.min_sigma_M,
                "cond_J": self.cond_J,
                "leg_lengths": self.leg_lengths,
                "clearance": self.clearance,
            }
        return strict(record)


def _over_poses(
    outputs: dict, base: np.ndarray, platform: np.ndarray, poses: np.ndarray, length, clearance: bool = True
) -> dict:
    """Per-pose arrays from the outputs (name -> (N, rows, columns)) of a model Function
    (clearance inf at every pose unless `clearance`)."""
    count = len(poses)
    sigma_M = singular_values(outputs["M"])
    cond_J = None if length is None else condition_numbers(singular_values(outputs["J"]))
    geometry = evaluate_mapped(pose_geometry(), {"base": base, "platform": platform, "pose": poses}, count)
    joints = geometry["joints"]
    return {
        "cond_M": condition_numbers(sigma_M),
        "min_sigma_M": sigma_M[:, -1],
        "cond_J": cond_J,
        "leg_lengths": outputs["leg_lengths"][:, :, 0],
        "base_angle_deg": _angles_deg(joints - base, np.broadcast_to([0.0, 0.0, 1.0], (count, 3))),
        "platform_angle_deg": _angles_deg(joints - base, geometry["normal"].reshape(count, 3)),
        "clearance": (
            leg_clearance(np.broadcast_to(base, joints.shape), joints) if clearance else np.full(count, np.inf)
        ),
    }


#: Poses per block of the evaluation over many poses: a block's model outputs (M, J, joints, ...)
#: take about 2 kB per pose, so a block holds some 20 MB whatever the number of poses; only the
#: per-pose indices (29 floats, 232 bytes per pose) are kept for all of them.
BLOCK = 8192


def _blockwise(evaluate_block, poses: np.ndarray) -> dict:
    """Per-pose arrays of `evaluate_block(poses[block])` (name -> (n, ...) arrays), block by block.

    Bounded memory: the large intermediate arrays live for one block only; the results are
    written into arrays allocated once for all N poses.
    """
    count = len(poses)
    result: dict = {}
    for start in range(0, count, BLOCK):
        arrays = evaluate_block(poses[start : start + BLOCK])
        if not result:
            result = {
                name: None if value is None else np.empty((count,) + value.shape[1:]) for name, value in arrays.items()
            }
        for name, value in arrays.items():
            if value is not None:
                result[name][start : start + len(value)] = value
    return result


def evaluate_over_poses(
    design,
    offsets_rad=None,
    three_points: ThreePoints = ThreePoints(),
    length: float | None = None,
    clearance: bool = True,
    *,
    offsets_deg=None,
) -> WorkspaceIndices:
    """WorkspaceIndices of a semi-regular design over offsets (N, 6) from its neutral pose.

    design: mapping or sequence [a1, a2, b1, b2, zp] (length, >= 0); offsets: rows
    [dx, dy, dz, roll, pitch, yaw] (length, then angles), exactly one of offsets_rad (radians)
    or offsets_deg (degrees, as `Workspace.sample_offsets()` gives them); length: L of the
    classical J (> 0; cond_J is None without it); clearance False skips the leg clearance (inf
    at every pose: the exchange method's rounds, when no clearance is imposed). Evaluated in
    blocks of BLOCK poses: memory is about 250 bytes per pose plus a fixed 20 MB (10^6 poses:
    some 300 MB). Raises ValueError on negative design variables, a bad offsets shape or
    length, TypeError on a three_points that is not a ThreePoints.
    """
    three_points, length = checked_three_points(three_points), checked_length(length)
    if (offsets_rad is None) == (offsets_deg is None):
        raise TypeError("evaluate_over_poses needs exactly one of offsets_rad (radians) or offsets_deg (degrees)")
    vector = design_vector(design)
    negative = [name for name, v in zip(DESIGN_NAMES, vector) if v < 0]
    if negative:
        raise ValueError(f"design variables must be >= 0 (Eq. 16): {', '.join(negative)} negative")
    if offsets_deg is not None:
        offsets = _rows(offsets_deg, "offsets_deg").copy()
        offsets[:, 3:] = np.radians(offsets[:, 3:])
    else:
        offsets = _rows(offsets_rad, "offsets_rad")
    model = semi_regular_model(three_points)

    def block(rows: np.ndarray) -> dict:
        poses = absolute_pose(vector[4], rows)
        arguments = {"design": vector, "pose": poses, "length": 1.0 if length is None else length}
        outputs = evaluate_mapped(model, arguments, len(poses))
        return _over_poses(outputs, outputs["base"][0], outputs["platform"][0], poses, length, clearance)

    arrays = _blockwise(block, offsets)
    return WorkspaceIndices(
        offsets_rad=offsets, base_radius=hexagon_radius(vector[0], vector[1]), length=length, **arrays
    )


def _joint_rows(joints, what: str) -> np.ndarray:
    """(6, 2) or (6, 3) joint rows as (6, 3), z = 0 where omitted."""
    joints = np.asarray(joints, dtype=float)
    if joints.ndim != 2 or joints.shape[0] != 6 or joints.shape[1] not in (2, 3):
        raise ValueError(f"{what} must be six [x, y] or [x, y, z] rows, got shape {joints.shape}")
    if not np.all(np.isfinite(joints)):
        raise ValueError(f"{what} must be finite")
    return np.hstack([joints, np.zeros((6, 1))]) if joints.shape[1] == 2 else joints


def architecture_points(platform, three_points: ThreePoints = ThreePoints()) -> np.ndarray:
    """The points T' (3, 2) in the platform frame of a general platform (6, 2 or 3).

    ThreePoints coordinates are in units of the platform radius, here the largest distance of a
    platform joint from the platform frame's z axis.
    """
    platform = _joint_rows(platform, "platform")
    radius = float(np.max(np.linalg.norm(platform[:, :2], axis=1)))
    return np.array(three_points.platform_coordinates(platform, radius), dtype=float).reshape(3, 2)


def _general_outputs(base, platform, points, poses, length) -> dict:
    """general_model outputs over poses (N, 6), with M exact for a platform plane z = h != 0.

    M depends only on where the points T are, so it is formed with the joints moved into the
    frame's xy plane and the frame origin moved to the joint plane (p' = p + h R e_z); J refers
    to the platform frame origin, so it is formed with the joints as given.
    """
    heights = platform[:, 2]
    if np.ptp(heights) > 1e-12 * max(1.0, float(np.abs(platform).max())):
        raise ValueError("platform joints must lie in one plane z = const of the platform frame (M needs T among them)")
    count = len(poses)
    arguments = {"base": base, "platform": platform, "points": points, "pose": poses, "length": length}
    outputs = evaluate_mapped(general_model(), arguments, count)
    height = float(heights[0])
    if height != 0.0:
        geometry = {"base": base, "platform": platform, "pose": poses}
        normals = evaluate_mapped(pose_geometry(), geometry, count)["normal"]
        shifted = poses.copy()
        shifted[:, :3] += height * normals[:, :, 0]
        planar = platform - np.array([0.0, 0.0, height])
        arguments.update(platform=planar, pose=shifted)
        outputs["M"] = evaluate_mapped(general_model(), arguments, count)["M"]
    return outputs


def _collinear(points: np.ndarray) -> bool:
    e1, e2 = points[0] - points[2], points[1] - points[2]
    return abs(e1[0] * e2[1] - e1[1] * e2[0]) <= 1e-12 * max(1e-300, e1 @ e1, e2 @ e2)


def evaluate_architecture_over_poses(base, platform, points, poses, length: float | None = None) -> WorkspaceIndices:
    """WorkspaceIndices of a general 6-6 architecture over absolute poses (N, 6).

    base (6, 2 or 3) in the base frame, platform (6, 2 or 3) in the platform frame (joints in
    one plane z = const), points T' (3, 2) in that plane, one unit of length; the result's
    `offsets` are the absolute poses; base_radius is the largest distance of a base joint
    from the base z axis. ValueError on bad shapes, collinear T or a non-planar platform.
    """
    base, platform = _joint_rows(base, "base"), _joint_rows(platform, "platform")
    points = np.asarray(points, dtype=float).reshape(3, 2)
    if _collinear(points):
        raise ValueError("the three points T are collinear")
    poses = _rows(poses, "poses")

    def block(rows: np.ndarray) -> dict:
        outputs = _general_outputs(base, platform, points, rows, 1.0 if length is None else length)
        return _over_poses(outputs, base, platform, rows, length)

    arrays = _blockwise(block, poses)
    base_radius = float(np.max(np.linalg.norm(base[:, :2], axis=1)))
    return WorkspaceIndices(offsets_rad=poses, base_radius=base_radius, length=length, **arrays)


def architecture_indices(base, platform, points, pose, length: float) -> tuple[Indices, np.ndarray]:
    """(Indices of M and J, leg lengths (6,)) of a general 6-6 architecture at one absolute pose (6,)."""
    base, platform = _joint_rows(base, "base"), _joint_rows(platform, "platform")
    points = np.asarray(points, dtype=float).reshape(3, 2)
    if _collinear(points):
        raise ValueError("the three points T are collinear")
    outputs = _general_outputs(base, platform, points, _rows(pose, "pose"), float(length))
    leg_lengths = outputs["leg_lengths"][0, :, 0]
    if np.any(leg_lengths == 0.0):
        return Indices(None, None, True, "a leg has zero length"), leg_lengths
    return indices_from_matrices(outputs["M"][0], outputs["J"][0]), leg_lengths


def _rows(values, what: str) -> np.ndarray:
    values = np.asarray(values, dtype=float)
    if values.ndim == 1:
        values = values[None, :]
    if values.ndim != 2 or values.shape[1] != 6 or len(values) == 0:
        raise ValueError(f"{what} must be an array (N, 6) with N >= 1, got shape {values.shape}")
    if not np.all(np.isfinite(values)):
        raise ValueError(f"{what} must be finite")
    return values
