"""One leg's linear actuator as a data sheet gives it, in SI units.

Its lengths (joint centre to joint centre, metres) bound every leg over the workspace; its force
is the default limit on |leg force|, its stiffness the legs' axial stiffness (study/config/physics_config.py).
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Actuator:
    """One leg's actuator, SI: lengths joint centre to joint centre."""

    length_m: tuple[float, float]  # (retracted, extended), m, 0 < retracted < extended
    force_N: float | None = None  # the largest |axial force| it holds, N
    speed_m_s: float | None = None  # the largest stroke speed, m/s
    resolution_m: float | None = None  # the smallest length step, m
    stiffness_N_per_m: float | None = None  # axial stiffness, N/m
    name: str = "actuator"

    def __post_init__(self):
        retracted, extended = self.length_m
        if not 0 < retracted < extended:
            raise ValueError(f"expected 0 < retracted < extended, got {self.length_m}")

    @property
    def stroke_m(self) -> float:
        """Extended minus retracted length, m."""
        return self.length_m[1] - self.length_m[0]

    def leg_length_limits(self, unit_m: float) -> tuple[float, float]:
        """(min, max) leg length in design units of unit_m metres each."""
        return self.length_m[0] / unit_m, self.length_m[1] / unit_m

    def to_config(self) -> dict:
        """The YAML form of `physics.actuator` (JSON-safe; absent values left out)."""
        config: dict = {"length_m": list(self.length_m)}
        for key in ("force_N", "speed_m_s", "resolution_m", "stiffness_N_per_m"):
            if getattr(self, key) is not None:
                config[key] = getattr(self, key)
        return config | {"name": self.name}
