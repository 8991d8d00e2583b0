"""Indices of many designs at once: the model's Function mapped over (design, pose) pairs and
one batched SVD, block by block; the same numbers as `evaluate_design` one design at a time.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from .arguments import checked_length, checked_poses, checked_three_points, one_of
from .design import DESIGN_NAMES, design_vector, hexagon_radius_squared
from .functions import semi_regular_model
from .indices import SCALAR_INDEX_NAMES, SINGULAR_RTOL
from .pose import POSE_NAMES
from .three_points import ThreePoints
from .workspace import absolute_pose
from .workspace_indices import BLOCK, condition_numbers, evaluate_mapped, singular_values

#: The reasons of `indices.degeneracy` and `evaluate_design`, by the test that finds them.
_ZERO_PLATFORM = "zero-size platform (b1 = b2 = 0): the three points T coincide"
_ZERO_BASE = "zero-size base (a1 = a2 = 0): all legs meet at one point"
_COPLANAR = "zp = 0: platform and base are coplanar, no leg has a vertical component"


def design_rows(designs) -> np.ndarray:
    """Designs (N, 5) [a1, a2, b1, b2, zp] (lengths >= 0) from an array (N, 5) or (5,), a
    sequence of designs (mappings or sequences) or a DataFrame with columns a1..zp (others are
    ignored, so a results table serves). ValueError naming the bad row otherwise."""
    columns = getattr(designs, "columns", None)
    if columns is not None:
        missing = [name for name in DESIGN_NAMES if name not in columns]
        if missing:
            raise ValueError(
                f"designs table lacks the columns {', '.join(missing)}; it needs {', '.join(DESIGN_NAMES)}"
            )
        designs = designs[list(DESIGN_NAMES)].to_numpy(dtype=float)
    if isinstance(designs, Mapping) or isinstance(designs, str | bytes):
        raise TypeError(
            "designs must be an array (N, 5), a list of designs or a DataFrame; for one design use [design]"
        )
    try:
        numeric = np.asarray(designs, dtype=float)
    except (TypeError, ValueError):
        numeric = None  # mappings, or rows of other lengths: checked one by one below
    if numeric is not None and numeric.ndim in (1, 2) and numeric.shape[-1] == len(DESIGN_NAMES):
        return _checked_matrix(numeric.reshape(-1, len(DESIGN_NAMES)))
    if numeric is not None and numeric.ndim != 1:
        raise ValueError(f"designs must be an array (N, 5) [a1, a2, b1, b2, zp], got shape {numeric.shape}")
    rows = []
    for index, design in enumerate(designs):
        try:
            rows.append(design_vector(design))
        except ValueError as error:
            raise ValueError(f"designs row {index}: {error}") from None
    if not rows:
        raise ValueError("designs is empty: it needs at least one design [a1, a2, b1, b2, zp]")
    return _checked_matrix(np.stack(rows))


def _checked_matrix(matrix: np.ndarray) -> np.ndarray:
    """The design matrix (N, 5) itself when every value is finite and >= 0."""
    if len(matrix) == 0:
        raise ValueError("designs is empty: it needs at least one design [a1, a2, b1, b2, zp]")
    bad = np.argwhere(~np.isfinite(matrix))
    if bad.size:
        raise ValueError(
            f"designs row {bad[0][0]}: design values must be finite numbers, got {matrix[bad[0][0]].tolist()}"
        )
    negative = np.argwhere(matrix < 0)
    if negative.size:
        row, column = negative[0]
        raise ValueError(f"designs row {row}: design variables must be >= 0 (Eq. 16): {DESIGN_NAMES[column]} negative")
    return matrix


@dataclass(frozen=True)
class BatchIndices:
    """Indices of N designs at P poses (or at one pose each): arrays of shape S = (N,) or (N, P).

    sigma_M S + (9,), sigma_J S + (6,) (descending, NaN where M cannot be formed); cond_M,
    cond_J, det_M, mean_sigma_M, min_sigma_M, singular, reason: S. cond is inf where singular,
    as in `Indices`. designs (N, 5); poses (P, 6) (length, radians) or None (each design's
    neutral pose); one pose given as (6,) gives S = (N,).
    """

    designs: np.ndarray
    poses: np.ndarray | None
    sigma_M: np.ndarray
    sigma_J: np.ndarray
    cond_M: np.ndarray
    cond_J: np.ndarray
    singular: np.ndarray
    reason: np.ndarray

    @property
    def det_M(self) -> np.ndarray:
        """|det M| = product of the singular values of M, shape S."""
        return np.prod(self.sigma_M, axis=-1)

    @property
    def mean_sigma_M(self) -> np.ndarray:
        return np.mean(self.sigma_M, axis=-1)

    @property
    def min_sigma_M(self) -> np.ndarray:
        return self.sigma_M[..., -1]

    def __len__(self) -> int:
        return len(self.designs)

    def __repr__(self) -> str:
        poses = "neutral pose" if self.poses is None else f"{len(self.poses)} poses"
        return f"BatchIndices({len(self.designs)} designs x {poses}, {int(np.sum(self.singular))} singular)"

    def to_frame(self):
        """pandas DataFrame, one row per (design, pose): a1..zp, x..yaw (radians, when poses were
        given), cond_M, cond_J, det_M, mean_sigma_M, min_sigma_M, singular, reason, sigma_M_1..9,
        sigma_J_1..6 (the column names of `load_results`). Needs pandas (the `tables` extra)."""
        try:
            import pandas as pd
        except ImportError:
            raise ImportError('to_frame needs pandas: pip install -e ".[tables]"') from None
        count = self.cond_M.size
        per_design = count // len(self.designs)
        columns = {name: np.repeat(self.designs[:, i], per_design) for i, name in enumerate(DESIGN_NAMES)}
        if self.poses is not None and self.cond_M.ndim == 2:
            columns |= {name: np.tile(self.poses[:, i], len(self.designs)) for i, name in enumerate(POSE_NAMES)}
        for name in (*SCALAR_INDEX_NAMES, "reason"):
            columns[name] = np.asarray(getattr(self, name)).reshape(count)
        columns |= {f"sigma_M_{i + 1}": self.sigma_M.reshape(count, 9)[:, i] for i in range(9)}
        columns |= {f"sigma_J_{i + 1}": self.sigma_J.reshape(count, 6)[:, i] for i in range(6)}
        return pd.DataFrame(columns)


def _reasons(designs: np.ndarray, leg_lengths: np.ndarray) -> np.ndarray:
    """evaluate_design's reason of a known-degenerate pair, or None, per row of (K, 5) and (K, 6)."""
    reason = np.full(len(designs), None, dtype=object)
    # in evaluate_design's order of precedence, lowest first: each later one overwrites
    reason[designs[:, 4] == 0.0] = _COPLANAR
    reason[hexagon_radius_squared(designs[:, 0], designs[:, 1]) == 0.0] = _ZERO_BASE
    short = leg_lengths <= 1e-12 * designs.max(axis=1, keepdims=True)
    for row in np.flatnonzero(short.any(axis=1)):
        reason[row] = f"leg {int(np.argmax(short[row])) + 1} has zero length (its base and platform joints meet)"
    reason[hexagon_radius_squared(designs[:, 2], designs[:, 3]) == 0.0] = _ZERO_PLATFORM
    return reason


def _singular_values(matrices: np.ndarray) -> np.ndarray:
    """Descending singular values (K, n) of (K, n, n); NaN rows where a matrix is not finite."""
    finite = np.all(np.isfinite(matrices), axis=(1, 2))
    sigma = np.full(matrices.shape[:2], np.nan)
    if finite.any():
        sigma[finite] = np.linalg.svd(matrices[finite], compute_uv=False)
    return sigma


def _condition(sigma: np.ndarray, singular: np.ndarray) -> np.ndarray:
    with np.errstate(divide="ignore", invalid="ignore"):
        cond = sigma[:, 0] / sigma[:, -1]
    return np.where(singular | np.isnan(cond) | (sigma[:, -1] <= SINGULAR_RTOL * sigma[:, 0]), np.inf, cond)


def _block(model, designs: np.ndarray, poses: np.ndarray, lengths: np.ndarray) -> dict:
    """Indices of K (design, pose, length) rows, as evaluate_design forms them one at a time."""
    out = evaluate_mapped(model, {"design": designs, "pose": poses, "length": lengths}, len(designs))
    reason = _reasons(designs, out["leg_lengths"][:, :, 0])
    M, J = out["M"], out["J"]
    sigma_M, sigma_J = _singular_values(M), _singular_values(J)
    # no M where the points T coincide or a leg has zero length; no J where M is not finite
    formed = np.array([r is None or not (r.startswith("leg") or r == _ZERO_PLATFORM) for r in reason])
    formed &= ~np.isnan(sigma_M[:, 0])
    sigma_M[~formed] = np.nan
    sigma_J[~formed] = np.nan
    singular = ~formed | (sigma_M[:, -1] <= SINGULAR_RTOL * sigma_M[:, 0])
    for row in np.flatnonzero(singular & (reason == None)):  # noqa: E711 (elementwise)
        reason[row] = (
            "M has non-finite entries (degenerate geometry)"
            if not formed[row]
            else f"M is singular (sigma_min / sigma_max = {sigma_M[row, -1] / sigma_M[row, 0]:.1e})"
        )
    singular |= reason != None  # noqa: E711 (elementwise): known-degenerate geometry is singular
    return {
        "sigma_M": sigma_M,
        "sigma_J": sigma_J,
        "cond_M": _condition(sigma_M, singular),
        "cond_J": _condition(sigma_J, np.isnan(sigma_J[:, 0])),
        "singular": singular,
        "reason": reason,
    }


def evaluate_designs(
    designs, poses_rad=None, three_points: ThreePoints = ThreePoints(), length: float | None = None, *, poses_deg=None
) -> BatchIndices:
    """Indices of N designs (see `design_rows`: array (N, 5), list or DataFrame) at once.

    poses_deg: None (each design at its neutral pose (0, 0, zp, 0, 0, 0)), one pose (6,) for every
    design, or P poses (P, 6), every design at every pose; absolute poses [x, y, z, roll,
    pitch, yaw] (length, degrees); poses_rad: the same with the angles in radians. length: L of J (> 0), default
    each design's platform circumradius. Evaluated in blocks of BLOCK pairs, so memory stays
    bounded (some 2 kB per pair in a block, 150 bytes per pair kept). The values equal
    `evaluate_design`'s for each pair.
    """
    three_points, length = checked_three_points(three_points), checked_length(length)
    poses = one_of(poses_rad, poses_deg, "poses")
    matrix = design_rows(designs)
    many = poses is not None and np.ndim(poses) == 2
    pose_rows = None if poses is None else checked_poses(poses, "poses")
    count = len(matrix) * (1 if pose_rows is None else len(pose_rows))
    shape = (len(matrix), len(pose_rows)) if many else (len(matrix),)
    model = semi_regular_model(three_points)
    result = {
        "sigma_M": np.empty((count, 9)),
        "sigma_J": np.empty((count, 6)),
        "cond_M": np.empty(count),
        "cond_J": np.empty(count),
        "singular": np.empty(count, dtype=bool),
        "reason": np.empty(count, dtype=object),
    }
    per_design = 1 if pose_rows is None else len(pose_rows)
    for start in range(0, count, BLOCK):
        pairs = np.arange(start, min(start + BLOCK, count))
        rows = matrix[pairs // per_design]
        if pose_rows is None:
            block_poses = absolute_pose(0.0, np.zeros((len(rows), 6)))
            block_poses[:, 2] = rows[:, 4]
        else:
            block_poses = pose_rows[pairs % per_design]
        lengths = (
            np.sqrt(hexagon_radius_squared(rows[:, 2], rows[:, 3])) if length is None else np.full(len(rows), length)
        )
        for name, value in _block(model, rows, block_poses, lengths[:, None, None]).items():
            result[name][pairs] = value
    return BatchIndices(
        designs=matrix,
        poses=pose_rows,
        **{name: value.reshape(shape + value.shape[1:]) for name, value in result.items()},
    )


@dataclass(frozen=True)
class BatchWorkspace:
    """cond and sigma_min of M (and J) and the leg lengths of N designs over P offsets.

    cond_M, min_sigma_M (N, P); cond_J (N, P) or None (no length L given); leg_lengths (N, P, 6)
    (length). cond is inf at a singular pose. The values equal `evaluate_over_poses`' for each
    design; joint angles and leg clearance are left to it.
    """

    designs: np.ndarray
    offsets_rad: np.ndarray
    cond_M: np.ndarray
    min_sigma_M: np.ndarray
    cond_J: np.ndarray | None
    leg_lengths: np.ndarray

    @property
    def worst_cond_M(self) -> np.ndarray:
        """(N,) the largest cond(M) of each design over the offsets."""
        return self.cond_M.max(axis=1)

    @property
    def worst_min_sigma_M(self) -> np.ndarray:
        """(N,) the smallest sigma_min(M) of each design over the offsets."""
        return self.min_sigma_M.min(axis=1)

    @property
    def conditioning_index(self) -> np.ndarray:
        """(N,) the mean of 1 / cond(M) over the offsets (0 at a singular pose)."""
        return np.mean(1.0 / self.cond_M, axis=1)

    def __repr__(self) -> str:
        return f"BatchWorkspace({len(self.designs)} designs x {self.cond_M.shape[1]} offsets)"


def evaluate_designs_over_poses(
    designs, offsets_rad, three_points: ThreePoints = ThreePoints(), length: float | None = None
) -> BatchWorkspace:
    """Every design (N, 5) (see `design_rows`) over offsets (P, 6) from its neutral pose
    [dx, dy, dz, roll, pitch, yaw] (length, radians; `Workspace.sample_offsets_rad()` gives them).

    length: L of J (cond_J is None without it). Evaluated in blocks of BLOCK (design, offset)
    pairs: memory is some 2 kB per pair of a block plus 80 bytes per pair kept.
    """
    three_points, length = checked_three_points(three_points), checked_length(length)
    matrix = design_rows(designs)
    offsets = checked_poses(offsets_rad, "offsets_rad")
    count, per_design = len(matrix) * len(offsets), len(offsets)
    model = semi_regular_model(three_points)
    cond_M, min_sigma_M = np.empty(count), np.empty(count)
    cond_J = None if length is None else np.empty(count)
    leg_lengths = np.empty((count, 6))
    for start in range(0, count, BLOCK):
        pairs = np.arange(start, min(start + BLOCK, count))
        rows = matrix[pairs // per_design]
        poses = offsets[pairs % per_design] + rows[:, 4, None] * np.array([0.0, 0.0, 1.0, 0.0, 0.0, 0.0])
        arguments = {"design": rows, "pose": poses, "length": np.full((len(rows), 1, 1), length or 1.0)}
        out = evaluate_mapped(model, arguments, len(rows))
        sigma = singular_values(out["M"])
        cond_M[pairs], min_sigma_M[pairs] = condition_numbers(sigma), sigma[:, -1]
        if cond_J is not None:
            cond_J[pairs] = condition_numbers(singular_values(out["J"]))
        leg_lengths[pairs] = out["leg_lengths"][:, :, 0]
    shape = (len(matrix), per_design)
    return BatchWorkspace(
        designs=matrix,
        offsets_rad=offsets,
        cond_M=cond_M.reshape(shape),
        min_sigma_M=min_sigma_M.reshape(shape),
        cond_J=None if cond_J is None else cond_J.reshape(shape),
        leg_lengths=leg_lengths.reshape(shape + (6,)),
    )
