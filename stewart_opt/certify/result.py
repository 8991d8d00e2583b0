"""The result of a certification: proven bounds over a continuous box of poses, and the best values found."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model.json_numbers import strict
from ..model.workspace import offset_record

#: Why a certification ended: every bound within the gap; the box budget (or time) ended first; a
#: singular pose found or not excluded; boxes too narrow to split kept the gap open; a signal.
STATUSES = ("certified", "budget", "singular", "width", "interrupted")


@dataclass(frozen=True)
class CertifiedBounds:
    """Bounds valid at every pose of the box (proven), with the worst values found at poses.

    cond_upper: cond(M) (or cond(J) with jacobian 'J') <= cond_upper everywhere, None when a
    singular pose could not be excluded; cond_lower: the largest cond found at a pose
    (cond_lower_pose, offset (6,), radians); sigma_min_lower <= sigma_min(M) everywhere,
    sigma_min_upper: the least sigma_min found. leg_length (6, 2): [lower bound of the least,
    upper bound of the greatest] length (length); leg_length_found (6, 2) the extremes found.
    stroke_ratio_upper >= max/min length of every leg; base_angle_deg, platform_angle_deg:
    upper bounds (degrees) with the largest found; clearance_lower: a lower bound of the least
    leg clearance (None when not asked). gap: the target relative gap; achieved_gap: the
    largest relative gap (bound - found) / found left over the quantities; boxes: sub-boxes
    evaluated; status in STATUSES; message: one line saying what holds. singular_pose: the
    offset (6,) of a singular pose found (singular_found: numpy's SVD confirmed it) or not excluded
    near; covers: what was certified, "over the box", "at the 3 task poses" or "over the box and
    at the 2 task poses".
    """

    jacobian: str
    cond_upper: float | None
    cond_lower: float
    cond_lower_pose: np.ndarray
    sigma_min_lower: float
    sigma_min_upper: float
    leg_length: np.ndarray
    leg_length_found: np.ndarray
    stroke_ratio_upper: float
    base_angle_deg: tuple[float, float]
    platform_angle_deg: tuple[float, float]
    clearance_lower: float | None
    clearance_found: float | None
    gap: float
    achieved_gap: float
    cond_gap: float | None
    boxes: int
    seconds: float
    status: str
    message: str
    singular_pose: np.ndarray | None = None
    singular_found: bool = False
    covers: str = "over the box"

    def __str__(self) -> str:
        return f"{self.message} ({self.boxes} boxes, {self.seconds:.2f} s)"

    @property
    def certified(self) -> bool:
        """True when every bound reached the target gap and no singular pose remains possible."""
        return self.status == "certified"

    def to_json(self) -> dict:
        """The `certified` record: strict JSON values (a non-finite bound null, named under non_finite),
        angles in degrees, poses as offset records; None (a singular pose not excluded, no clearance
        asked) stays a plain null."""
        cond = {
            "upper": self.cond_upper,
            "lower": float(self.cond_lower),
            "lower_pose": offset_record(self.cond_lower_pose),
        }
        return strict(
            {
                "covers": self.covers,
                f"cond_{self.jacobian}": cond,
                "min_sigma_M": {"lower": float(self.sigma_min_lower), "upper": float(self.sigma_min_upper)},
                "leg_length": [[float(lo), float(hi)] for lo, hi in self.leg_length],
                "leg_length_found": [[float(lo), float(hi)] for lo, hi in self.leg_length_found],
                "stroke_ratio": {"upper": float(self.stroke_ratio_upper)},
                "joint_angle_deg": {
                    "base": float(self.base_angle_deg[0]),
                    "platform": float(self.platform_angle_deg[0]),
                    "base_found": float(self.base_angle_deg[1]),
                    "platform_found": float(self.platform_angle_deg[1]),
                },
                "leg_clearance": {"lower": self.clearance_lower, "found": self.clearance_found},
                "gap": self.gap,
                "achieved_gap": float(self.achieved_gap),
                "cond_gap": self.cond_gap,
                "boxes": self.boxes,
                "seconds": round(self.seconds, 3),
                "status": self.status,
                "message": self.message,
                "singular_pose": None if self.singular_pose is None else offset_record(self.singular_pose),
                "singular_found": self.singular_found,
            }
        )
