"""Numeric performance indices of one design: singular values of M and J by SVD.

This is the toolbox's verification path: every optimum is re-evaluated here, with numpy's
SVD, independently of the smooth reformulations the NLPs use.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .arguments import checked_length, checked_pose, checked_three_points, one_of
from .design import DESIGN_NAMES, design_vector, hexagon_radius
from .functions import general_model, semi_regular_model
from .json_numbers import strict
from .three_points import ThreePoints

#: sigma_min / sigma_max at or below this counts as singular (a few ulps of a 9x9 SVD).
SINGULAR_RTOL = 1e-12
#: The scalar indices of an Indices, in the order tables and records list them.
SCALAR_INDEX_NAMES = ("cond_M", "cond_J", "det_M", "mean_sigma_M", "min_sigma_M", "singular")


@dataclass(frozen=True)
class Indices:
    """Singular values (descending) and indices of M (9x9) and J (6x6) at one pose."""

    sigma_M: np.ndarray | None
    sigma_J: np.ndarray | None
    singular: bool
    reason: str | None = None
    cond_M: float = field(init=False)
    cond_J: float = field(init=False)

    def __post_init__(self):
        object.__setattr__(self, "cond_M", _condition(self.sigma_M, self.singular))
        object.__setattr__(self, "cond_J", _condition(self.sigma_J, self.sigma_J is None))

    @property
    def det_M(self) -> float | None:
        """|det M| = product of the singular values."""
        return None if self.sigma_M is None else float(np.prod(self.sigma_M))

    @property
    def mean_sigma_M(self) -> float | None:
        return None if self.sigma_M is None else float(np.mean(self.sigma_M))

    @property
    def min_sigma_M(self) -> float | None:
        return None if self.sigma_M is None else float(self.sigma_M[-1])

    def to_json(self) -> dict:
        """JSON-safe dict (json_numbers.strict); an infinite condition number is null, named under
        non_finite, with `reason`."""
        return strict(
            {
                "cond_M": self.cond_M,
                "cond_J": self.cond_J,
                "sigma_M": self.sigma_M,
                "sigma_J": self.sigma_J,
                "det_M": self.det_M,
                "mean_sigma_M": self.mean_sigma_M,
                "min_sigma_M": self.min_sigma_M,
                "singular": self.singular,
                "reason": self.reason,
            }
        )


def _condition(sigma: np.ndarray | None, singular: bool) -> float:
    if sigma is None or singular or sigma[-1] <= SINGULAR_RTOL * sigma[0]:
        return math.inf
    return float(sigma[0] / sigma[-1])


def indices_from_matrices(M: np.ndarray, J: np.ndarray | None, reason: str | None = None) -> Indices:
    """Indices from numeric M (9, 9) and J (6, 6); non-finite entries count as singular."""
    if not np.all(np.isfinite(M)):
        return Indices(None, None, True, reason or "M has non-finite entries (degenerate geometry)")
    sigma_M = np.linalg.svd(M, compute_uv=False)
    sigma_J = np.linalg.svd(J, compute_uv=False) if J is not None and np.all(np.isfinite(J)) else None
    singular = bool(sigma_M[-1] <= SINGULAR_RTOL * sigma_M[0])
    if singular and reason is None:
        reason = f"M is singular (sigma_min / sigma_max = {sigma_M[-1] / sigma_M[0]:.1e})"
    return Indices(sigma_M, sigma_J, singular, reason if singular else None)


def degeneracy(design: np.ndarray) -> str | None:
    """Why a semi-regular design (5,) is degenerate before any matrix is formed, or None."""
    a1, a2, b1, b2, zp = design
    if hexagon_radius(b1, b2) == 0.0:
        return "zero-size platform (b1 = b2 = 0): the three points T coincide"
    if hexagon_radius(a1, a2) == 0.0:
        return "zero-size base (a1 = a2 = 0): all legs meet at one point"
    if zp == 0.0:
        return "zp = 0: platform and base are coplanar, no leg has a vertical component"
    return None


def evaluate_design(
    design,
    three_points: ThreePoints = ThreePoints(),
    pose=None,
    length: float | None = None,
    *,
    pose_deg=None,
    pose_rad=None,
) -> Indices:
    """Indices of a semi-regular design (mapping or sequence in DESIGN_NAMES order, lengths).

    pose_deg (6,) [x, y, z, roll, pitch, yaw] (length, degrees), or pose_rad with the angles in
    radians (`pose`, its former name, is pose_rad and warns), defaults to the neutral pose
    (0, 0, zp, 0, 0, 0); length L of J (> 0) defaults to the platform circumradius. Negative
    lengths, a bad pose shape or length raise ValueError, a three_points that is not a
    ThreePoints TypeError; degenerate designs are reported as singular with a reason, never as
    NaN. For many designs or poses: `evaluate_designs`.
    """
    three_points = checked_three_points(three_points)
    length = checked_length(length)
    pose = one_of(pose_rad, pose_deg, "pose", legacy=pose)
    pose = None if pose is None else checked_pose(pose)
    vector = design_vector(design)
    negative = [name for name, v in zip(DESIGN_NAMES, vector) if v < 0]
    if negative:
        raise ValueError(f"design variables must be >= 0 (Eq. 16): {', '.join(negative)} negative")
    reason = degeneracy(vector)
    if hexagon_radius(vector[2], vector[3]) == 0.0:
        return Indices(None, None, True, reason)  # T coincide: M cannot be formed at all
    pose = [0.0, 0.0, vector[4], 0.0, 0.0, 0.0] if pose is None else pose
    if length is None:
        length = hexagon_radius(vector[2], vector[3])
    out = semi_regular_model(three_points)(design=vector, pose=pose, length=length)
    leg_lengths = np.array(out["leg_lengths"]).ravel()
    short_legs = np.flatnonzero(leg_lengths <= 1e-12 * max(vector))
    if short_legs.size:
        return Indices(None, None, True, f"leg {short_legs[0] + 1} has zero length (its base and platform joints meet)")
    result = indices_from_matrices(np.array(out["M"]), np.array(out["J"]))
    if reason is not None:
        # Known-singular geometry: report it as such even where rounding leaves sigma_min > 0.
        return Indices(result.sigma_M, result.sigma_J, True, reason)
    return result


def evaluate_general(base, platform, points, pose, length: float) -> Indices:
    """Indices of a general 6-6 architecture: base (6, 3), platform (6, 3), points T' (3, 2)."""
    points = np.asarray(points, dtype=float)
    e1, e2 = points[0] - points[2], points[1] - points[2]
    if abs(e1[0] * e2[1] - e1[1] * e2[0]) <= 1e-12 * max(1e-300, e1 @ e1, e2 @ e2):
        return Indices(None, None, True, "the three points T are collinear")
    out = general_model()(base=base, platform=platform, points=points, pose=pose, length=length)
    if np.any(np.array(out["leg_lengths"]) == 0.0):
        return Indices(None, None, True, "a leg has zero length")
    return indices_from_matrices(np.array(out["M"]), np.array(out["J"]))
