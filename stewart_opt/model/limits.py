"""The limits a design keeps at every pose of its workspace, written once for the config and the NLPs.

`PoseLimits`: geometry (lengths in the design's unit, angles in degrees); `PhysicalLimits`: leg
forces (N) and the first natural frequency (Hz). None: absent. `to_config()` is each one's YAML
form under `constraints` (study/config), which the runs' fingerprints hash.
"""

from __future__ import annotations

from dataclasses import dataclass

from .pose_geometry import cos_limit


@dataclass(frozen=True)
class PoseLimits:
    """The geometric limits at every pose (None: absent; lengths in the design's unit, angles in degrees).

    stroke_ratio: max / min leg length bound; leg_length: (min, max), 0 < min <= max;
    joint_angle_deg: (base, platform) angle bounds in degrees, either None; base_radius_max:
    bound on the base circumradius; leg_clearance: least distance between two legs."""

    stroke_ratio: float | None = None
    leg_length: tuple[float, float] | None = None
    joint_angle_deg: tuple[float | None, float | None] | None = None
    base_radius_max: float | None = None
    leg_clearance: float | None = None

    def active(self) -> bool:
        """Whether any limit is set (a clearance of 0 included)."""
        return any(
            value is not None
            for value in (
                self.stroke_ratio,
                self.leg_length,
                self.joint_angle_deg,
                self.base_radius_max,
                self.leg_clearance,
            )
        )

    @property
    def per_pose(self) -> bool:
        """Whether any limit needs rows at the poses (base radius does not, nor a clearance of 0)."""
        return any(
            v is not None for v in (self.stroke_ratio, self.leg_length, self.base_angle, self.platform_angle)
        ) or bool(self.leg_clearance)

    @property
    def base_angle(self) -> float | None:
        return None if self.joint_angle_deg is None else self.joint_angle_deg[0]

    @property
    def platform_angle(self) -> float | None:
        return None if self.joint_angle_deg is None else self.joint_angle_deg[1]

    @property
    def base_cos(self) -> float | None:
        """cos of the base joint's angle limit (a leg keeps it iff its cosine is >= it), or None."""
        return cos_limit(self.base_angle)

    @property
    def platform_cos(self) -> float | None:
        """cos of the platform joint's angle limit, or None."""
        return cos_limit(self.platform_angle)

    def to_config(self) -> dict:
        """The YAML form; absent limits are left out."""
        config: dict = {}
        if self.stroke_ratio is not None:
            config["stroke_ratio"] = self.stroke_ratio
        if self.leg_length is not None:
            config["leg_length"] = {"min": self.leg_length[0], "max": self.leg_length[1]}
        if self.joint_angle_deg is not None:
            base, platform = self.joint_angle_deg
            config["joint_angle_deg"] = {
                name: value for name, value in (("base", base), ("platform", platform)) if value is not None
            }
        if self.base_radius_max is not None:
            config["base_radius"] = {"max": self.base_radius_max}
        if self.leg_clearance is not None:
            config["leg_clearance"] = self.leg_clearance
        return config


@dataclass(frozen=True)
class PhysicalLimits:
    """|f_i| <= leg_force_max_N (N) for every leg, pose and load case; first natural frequency
    >= natural_frequency_min_hz (Hz) at every pose."""

    leg_force_max_N: float | None = None
    natural_frequency_min_hz: float | None = None

    def active(self) -> bool:
        return self.leg_force_max_N is not None or self.natural_frequency_min_hz is not None

    @property
    def per_pose(self) -> bool:
        """Whether any limit needs rows at the poses (both do)."""
        return self.active()

    def to_config(self) -> dict:
        """The YAML form; absent limits are left out."""
        config: dict = {}
        if self.leg_force_max_N is not None:
            config["leg_force_N"] = {"max": self.leg_force_max_N}
        if self.natural_frequency_min_hz is not None:
            config["natural_frequency_hz"] = {"min": self.natural_frequency_min_hz}
        return config
