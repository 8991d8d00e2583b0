"""What `evaluate` prints of poses and of the physical indices (leg forces, stiffness, frequencies)."""

from __future__ import annotations

import math

import numpy as np

from ..model.pose import POSE_NAMES
from ..model.workspace import absolute_pose, offset_record


def _pose_text(pose) -> str:
    record = offset_record(pose)
    return ", ".join(f"{name}={record[name]:g}" for name in POSE_NAMES)


def pose_lines(pose, zp: float | None) -> list[str]:
    """The absolute pose (6,) and, for a design of neutral height zp, its offset from [0, 0, zp, 0, 0, 0]."""
    lines = [f"pose:   {_pose_text(pose)}  (absolute; length, degrees)"]
    if zp is not None:
        offset = np.asarray(pose, dtype=float) - absolute_pose(zp, np.zeros(6))
        lines.append(f"offset: {_pose_text(offset)}  (from the neutral pose [0, 0, zp])")
    return lines


def offset_lines(offset, zp: float, indent: str) -> list[str]:
    """An offset (6,) and the absolute pose it is, for a pose reported over a workspace."""
    return [
        f"{indent}offset {_pose_text(offset)}",
        f"{indent}pose   {_pose_text(absolute_pose(zp, offset))}  (absolute; length, degrees)",
    ]


#: What a singular pose means for the physical indices (model/physics.py), said where one is met.
SINGULAR_LINE = (
    "singular pose: J_SI is singular, so the legs cannot hold every load: leg forces unbounded (inf), "
    "compliance infinite (stiffness 0) along the axes the free motion reaches, first natural frequency 0 Hz "
    "(a mode without stiffness)"
)


def physics_lines(result) -> list[str]:
    """Table lines of a PosePhysics: leg forces per load case, K, the natural frequencies."""
    lines = [SINGULAR_LINE] if result.singular else []
    lines.append("leg forces (N, > 0 compression)")
    for case, forces in enumerate(result.leg_forces_N):
        label = "weight" if case == 0 else f"weight + wrench {case}"
        lines.append(f"  {label:<18}" + " ".join(f"{f:11.5g}" for f in forces))
    lines.append("stiffness K (SI: N/m, N, N m/rad)")
    for row in result.stiffness_SI:
        lines.append("  " + " ".join(f"{v:11.4g}" for v in row))
    lines.append("natural frequencies (Hz)  " + " ".join(f"{f:.5g}" for f in result.natural_frequencies_hz))
    stiffness = result.translational_stiffness_N_per_m
    lines.append("stiffness x, y, z (N/m)   " + " ".join(f"{v:.5g}" for v in stiffness))
    return lines


def workspace_physics_lines(over, zp: float) -> list[str]:
    """Table lines of a WorkspacePhysics over the samples and the verify grid."""
    worst = over.worst_leg_force()
    case = "the weight alone" if worst["load_case"] == 0 else f"weight + wrench {worst['load_case']}"
    lowest = over.lowest_first_frequency()
    singular = len(over.singular_offsets())
    lines = [f"singular poses      {singular} of {len(over.offsets)}: {SINGULAR_LINE[15:]}"] if singular else []
    if math.isinf(worst["value_N"]):
        lines.append("max |leg force|     inf (a singular pose)")
    else:
        lines.append(f"max |leg force|     {worst['value_N']:.6g} N   (leg {worst['leg']}, {case})")
    lines += offset_lines(_offset(worst["offset"]), zp, "  at ")
    note = "   (a singular pose: a mode without stiffness)" if lowest["singular"] else ""
    lines.append(f"lowest first freq.  {lowest['value_hz']:.6g} Hz{note}")
    lines += offset_lines(_offset(lowest["offset"]), zp, "  at ")
    for axis, item in over.least_stiffness().items():
        lines.append(f"least stiffness {axis}   {item['value_N_per_m']:.6g} N/m")
    return lines


def _offset(record: dict) -> np.ndarray:
    """An offset record (length, degrees) back to the offset (6,) in radians."""
    values = np.array([record[name] for name in POSE_NAMES], dtype=float)
    values[3:] = np.radians(values[3:])
    return values


def workspace_physics_record(over, zp: float) -> dict:
    """JSON of a WorkspacePhysics, with the absolute pose next to every offset (a singular pose's
    inf stays, for strict_json to null and name under non_finite)."""
    record = over.summary()
    for item in [record["worst_leg_force"], record["lowest_first_frequency"], *record["least_stiffness"].values()]:
        item["pose"] = offset_record(absolute_pose(zp, _offset(item["offset"])))
    return record
