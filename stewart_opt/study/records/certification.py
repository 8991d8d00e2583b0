"""Certification of a run's workspace optima: proven bounds over the box, and whether every constraint is proven."""

from __future__ import annotations

import math
from dataclasses import replace

from ...certify import CertifiedBounds, certify_workspace
from ...certify.interruption import SignalStop
from ...model.design import DESIGN_NAMES, hexagon_radius
from ...model.json_numbers import NON_FINITE, strict
from ...model.limits import PoseLimits
from ..execution.backends import stop_requested


def constraint_excess(bounds: CertifiedBounds, constraints: PoseLimits, design) -> dict[str, float]:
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
    """Per physical limit (PhysicalLimits), how far its proven bound lies beyond it, relative (<= 0: proven)."""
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


def physics_record(bounds, covers: str | None = None) -> dict:
    """The keys certify/physics_bound.PhysicsBounds adds to a `certified` record: leg_force_N
    {upper, found, found_offset}, natural_frequency_hz {lower, found, found_offset} and
    physics_certification {gap, achieved_gap, boxes, seconds, status, message[, covers]}; a
    non-finite number as it is, for the whole record's json_numbers.strict to null and name."""
    record = bounds.record()
    if covers is not None:
        record["covers"] = covers
    return {
        "leg_force_N": record.pop("leg_force_N"),
        "natural_frequency_hz": record.pop("natural_frequency_hz"),
        "physics_certification": record,
    }


#: Physics statuses from the best to the worst: a union of boxes ends with the worst of its parts.
_PHYSICS_ORDER = ("certified", "budget", "width", "interrupted", "singular")


def merge_physics(parts: list):
    """One PhysicsBounds (certify/physics_bound.py) over a union of boxes from those of its parts:
    the largest force bound (None if any is not finite) and found force, the least frequency bound
    and found frequency, boxes and seconds summed, the worst status."""
    first = parts[0]
    if len(parts) == 1:
        return first
    force = max(parts, key=lambda part: part.leg_force_found_N)
    frequency = min(parts, key=lambda part: part.frequency_found_hz)
    uppers = [part.leg_force_upper_N for part in parts]
    return replace(
        first,
        leg_force_upper_N=None if any(upper is None for upper in uppers) else max(uppers),
        leg_force_found_N=force.leg_force_found_N,
        leg_force_pose=force.leg_force_pose,
        frequency_lower_hz=min(part.frequency_lower_hz for part in parts),
        frequency_found_hz=frequency.frequency_found_hz,
        frequency_pose=frequency.frequency_pose,
        achieved_gap=max(part.achieved_gap for part in parts),
        boxes=sum(part.boxes for part in parts),
        seconds=sum(part.seconds for part in parts),
        status=max((part.status for part in parts), key=_PHYSICS_ORDER.index),
    )


def certify_physics_over(vector, physics, workspace, three_points, gap: float, max_boxes: int):
    """Proven bounds of the physical indices over what `workspace` asks for (its box and its task
    poses, as certify_workspace); raises KeyboardInterrupt when a signal stops it (interruption.py)."""
    from ...certify.branch_and_bound import workspace_roots
    from ...certify.physics_bound import certify_physics_box

    roots, _ = workspace_roots(workspace)
    return merge_physics(
        [certify_physics_box(vector, physics, low, high, three_points, gap, max_boxes) for low, high in roots]
    )


def physics_not_run(interrupted: bool) -> dict:
    """The `physics_certification` record of physical indices left uncertified: a signal ended them,
    or M is singular in the workspace (their forces are unbounded there)."""
    if interrupted:
        return {"status": "interrupted", "message": "interrupted before it ended"}
    return {"status": "singular", "message": "not run: M is singular at a pose of the workspace"}


def certify_record(config, design: dict) -> dict:
    """The keys a successful workspace record gets under `certify`: certified (the bounds' record,
    with the physical indices' bounds when the config has `physics`), certified_feasible (every
    constraint proven on what the workspace asks for, its box and its task poses; None without
    constraints; False when a singular pose cannot be excluded) and certified_constraint_excess.

    The first SIGINT or SIGTERM ends the certification at once with status "interrupted" (its
    bounds hold, looser) and is passed on to the run, which then stops after this solve."""
    vector = [float(design[name]) for name in DESIGN_NAMES]
    stop = SignalStop()
    with stop.installed():
        bounds = certify_workspace(
            vector,
            config.workspace,
            config.three_points,
            config.length,
            config.jacobian,
            config.certify["gap"],
            config.certify["max_boxes"],
            clearance=bool(config.constraints.leg_clearance),
            stop=lambda: stop() or stop_requested(),  # a signal in this certification, or before it in the run
        )
    excess = constraint_excess(bounds, config.constraints, vector)
    certified = bounds.to_json()
    physics = getattr(config, "physics", None)
    limits = getattr(config, "physics_limits", None)
    physics_proven = True
    if physics is not None:
        physical = None
        interrupted = bool(stop() or stop_requested())
        # at a singular pose of M the leg forces are unbounded: the physics is not certified there either
        if not interrupted and bounds.status != "singular":
            try:
                with stop.installed(raising=True):
                    physical = certify_physics_over(
                        vector, physics, config.workspace, config.three_points, config.certify["gap"],
                        config.certify["max_boxes"],
                    )  # fmt: skip
            except KeyboardInterrupt:
                if stop.signum is None:
                    raise
        if physical is None:
            certified["physics_certification"] = physics_not_run(bool(stop()) or interrupted)
            physics_proven = limits is None or not limits.active()
        else:
            certified |= physics_record(physical, bounds.covers)
            excess |= physics_excess(physical, limits)
    finite = all(math.isfinite(v) for v in excess.values())
    if not config.constraints.active() and not (limits is not None and limits.active()):
        feasible = None
    else:
        proven = finite and all(v <= 0.0 for v in excess.values())
        feasible = bool(bounds.cond_upper is not None and physics_proven and proven)
    # strict: certified's own non_finite names and the excess's inf or nan, under the record's one list
    return strict({"certified": certified, "certified_feasible": feasible, "certified_constraint_excess": excess})


def _under(path: str, keys) -> bool:
    """Whether a non_finite path ('certified.cond_M.upper') lies under one of the top-level keys."""
    return any(path == key or path.startswith((f"{key}.", f"{key}[")) for key in keys)


def named_under(record: dict, keys) -> dict[str, str]:
    """The entries of a strict record's non_finite whose path lies under one of `keys`."""
    return {path: kind for path, kind in record.get(NON_FINITE, {}).items() if _under(path, keys)}


def merged(record: dict, part: dict) -> dict:
    """Strict `record` with the keys of strict `part` (certify_record's) set: the non_finite names
    under the keys it replaces dropped, its own added, so the record keeps one true list."""
    keys = [key for key in part if key != NON_FINITE]
    names = record.get(NON_FINITE, {})
    names = {path: kind for path, kind in names.items() if not _under(path, keys)} | part.get(NON_FINITE, {})
    out = {key: value for key, value in record.items() if key != NON_FINITE} | {key: part[key] for key in keys}
    return out | ({NON_FINITE: names} if names else {})
