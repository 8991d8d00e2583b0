"""Certification of a run's workspace optima: proven bounds over the box, and whether every constraint is proven."""

from __future__ import annotations

import math

from ..certify import CertifiedBounds, certify_workspace
from ..model.design import DESIGN_NAMES, hexagon_radius
from .workspace_config import Constraints


def constraint_excess(bounds: CertifiedBounds, constraints: Constraints, design) -> dict[str, float]:
    """Per constraint, how far its proven bound lies beyond the limit, relative to the limit (<= 0: proven).

    design: (5,) [a1, a2, b1, b2, zp]. base_radius depends on the design only and is exact.
    """
    excess: dict[str, float] = {}
    if constraints.stroke_ratio is not None:
        excess["stroke_ratio"] = bounds.stroke_ratio_upper / constraints.stroke_ratio - 1.0
    if constraints.leg_length is not None:
        low, high = constraints.leg_length
        excess["leg_length_min"] = (low - float(bounds.leg_length[:, 0].min())) / low
        excess["leg_length_max"] = float(bounds.leg_length[:, 1].max()) / high - 1.0
    if constraints.joint_angle_deg is not None:
        base, platform = constraints.joint_angle_deg
        if base is not None:
            excess["joint_angle_base"] = bounds.base_angle_deg[0] / base - 1.0
        if platform is not None:
            excess["joint_angle_platform"] = bounds.platform_angle_deg[0] / platform - 1.0
    if constraints.base_radius_max is not None:
        excess["base_radius"] = hexagon_radius(design[0], design[1]) / constraints.base_radius_max - 1.0
    if constraints.leg_clearance:
        lower = bounds.clearance_lower if bounds.clearance_lower is not None else 0.0
        excess["leg_clearance"] = (constraints.leg_clearance - lower) / constraints.leg_clearance
    return excess


def physics_excess(bounds, limits) -> dict[str, float]:
    """Per physical limit (PhysicsLimits), how far its proven bound lies beyond it, relative (<= 0: proven)."""
    excess: dict[str, float] = {}
    if limits is None:
        return excess
    if limits.leg_force_max_N is not None:
        upper = math.inf if bounds.leg_force_upper_N is None else bounds.leg_force_upper_N
        excess["leg_force_N"] = upper / limits.leg_force_max_N - 1.0
    if limits.natural_frequency_min_hz is not None:
        low = limits.natural_frequency_min_hz
        excess["natural_frequency_hz"] = (low - bounds.frequency_lower_hz) / low
    return excess


def physics_record(bounds) -> dict:
    """The keys certify/physics_bound.PhysicsBounds adds to a `certified` record: leg_force_N
    {upper, found, found_offset}, natural_frequency_hz {lower, found, found_offset} and
    physics_certification {gap, achieved_gap, boxes, seconds, status, message}."""
    record = bounds.to_json()
    return {
        "leg_force_N": record.pop("leg_force_N"),
        "natural_frequency_hz": record.pop("natural_frequency_hz"),
        "physics_certification": record,
    }


def certify_record(config, design: dict) -> dict:
    """The keys a successful workspace record gets under `certify`: certified (the bounds' record,
    with the physical indices' bounds when the config has `physics`), certified_feasible (every
    constraint proven on the whole box, None without constraints; False when a singular pose
    cannot be excluded) and certified_constraint_excess."""
    vector = [float(design[name]) for name in DESIGN_NAMES]
    bounds = certify_workspace(
        vector,
        config.workspace,
        config.three_points,
        config.length,
        config.jacobian,
        config.certify["gap"],
        config.certify["max_boxes"],
        clearance=bool(config.constraints.leg_clearance),
    )
    excess = constraint_excess(bounds, config.constraints, vector)
    certified = bounds.to_json()
    physics = getattr(config, "physics", None)
    limits = getattr(config, "physics_limits", None)
    if physics is not None:
        from ..certify.physics_bound import certify_physics

        physical = certify_physics(
            vector, physics, config.workspace, config.three_points, config.certify["gap"], config.certify["max_boxes"]
        )
        certified |= physics_record(physical)
        excess |= physics_excess(physical, limits)
    finite = all(math.isfinite(v) for v in excess.values())
    if not config.constraints.active() and not (limits is not None and limits.active()):
        feasible = None
    else:
        feasible = bool(bounds.cond_upper is not None and finite and all(v <= 0.0 for v in excess.values()))
    return {
        "certified": certified,
        "certified_feasible": feasible,
        "certified_constraint_excess": {k: (v if math.isfinite(v) else None) for k, v in excess.items()},
    }
