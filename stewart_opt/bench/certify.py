"""Benchmark of the certification: gap reached, boxes and time for workspace optima, against the sampled worst.

The designs are the constrained optima of a workspace config (one solve per cost from its first
start); each is certified over the config's own box and over a six-axis box of +-0.2 platform
radii and +-10 deg, at target gaps 5 %, 1 % and 0.1 %, each run within a time budget. The
reference beside each bound is the worst cond(M) over the config's samples and verify grid
(what an uncertified result reports). Then the targets (TARGETS): one certification each, with
its time limit, and whether it was met. Times are of one run on a shared machine: compare them
within the report (as ratios), not across machines.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..certify import certify_workspace
from ..certify.branch_and_bound import workspace_roots
from ..certify.physics_bound import certify_physics_box
from ..model.design import DESIGN_NAMES
from ..model.json_numbers import strict
from ..model.three_points import ThreePoints
from ..model.workspace import Workspace, sample_offsets, verify_offsets
from ..model.workspace_indices import evaluate_over_poses
from ..study.config.run_config import load_config
from ..study.execution.multistart import solve_task
from .stamp import measured_now

SIX_AXES = Workspace(
    translation={axis: (-0.2, 0.2) for axis in ("x", "y", "z")},
    rotation_deg={axis: (-10.0, 10.0) for axis in ("roll", "pitch", "yaw")},
    verify_grid=3,
)
GAPS = (0.05, 0.01, 0.001)
#: Smaller boxes (one to two axes) where every gap is reached: how boxes and time grow as it shrinks.
SMALL_BOXES = {
    "yaw": Workspace(rotation_deg={"yaw": (-10.0, 10.0)}),
    "z_roll": Workspace(translation={"z": (-0.2, 0.2)}, rotation_deg={"roll": (-10.0, 10.0)}),
    "roll_pitch": Workspace(rotation_deg={"roll": (-10.0, 10.0), "pitch": (-10.0, 10.0)}),
}


#: The +-0.1 R / +-5 deg six-axis box of the cond(J) target.
HALF_SIX_AXES = Workspace(
    translation={axis: (-0.1, 0.1) for axis in ("x", "y", "z")},
    rotation_deg={axis: (-5.0, 5.0) for axis in ("roll", "pitch", "yaw")},
)
#: Fig. 4 (b) of the paper, singular at yaw 90 deg: a box with the singular pose inside, none at its corners.
FIG4_B = [2.0, 0.7321, 1.7321, 0.0, 1.0]
SINGULAR_INSIDE = Workspace(rotation_deg={"yaw": (80.0, 95.0)})
#: The data sheet whose best worst_condition_number design is certified with its physics.
DATASHEET = "configs/datasheet_h840.yaml"
#: label: (what, time limit in seconds, the status that meets it).
TARGETS = {
    "six_axes_cond_M": ("cond(M) over +-0.2 R / +-10 deg to 1 %", 3.0, "certified"),
    "half_six_axes_cond_J": ("cond(J) over +-0.1 R / +-5 deg to 1 %", 30.0, "certified"),
    "singular_inside": ("Fig. 4 (b) over yaw 80..95 deg: the singular pose found (exit 7)", 10.0, "singular"),
    "datasheet": ("datasheet_h840's best worst_condition_number design: every index to 1 %", 60.0, "certified"),
}


def _target_run(label: str, boxes: int, seconds: float, status: str, message: str, extra: dict) -> dict:
    what, limit, wanted = TARGETS[label]
    return strict(
        {
            "target": what,
            "limit_s": limit,
            "status": status,
            "boxes": boxes,
            "seconds": round(seconds, 2),
            "message": message,
            "met": status == wanted and seconds <= limit,
            **extra,
        }
    )


def _certify_target(label, design, workspace, three_points, max_seconds, **options) -> dict:
    result = certify_workspace(
        design, workspace, three_points, gap=0.01, max_boxes=10**7, max_seconds=max_seconds, **options
    )
    extra = {"cond_upper": result.cond_upper, "cond_found": result.cond_lower, "achieved_gap": result.achieved_gap}
    if result.status == "singular":
        extra["singular_pose"] = [float(v) for v in result.singular_pose]
        extra["singular_found"] = bool(result.singular_found)
    return _target_run(label, result.boxes, result.seconds, result.status, result.message, extra)


def _datasheet_target(config_path: str, max_seconds: float) -> dict:
    """The data sheet's best worst_condition_number design (from its first start) over its box:
    cond(M), legs, joint angles, stroke ratio and leg clearance, then the leg forces and the first
    frequency, each within max_seconds; met when all reach 1 % within the limit together."""
    config = load_config(config_path)
    record = solve_task(config, "worst_condition_number", config.starts[0])
    if not record.get("success"):
        return {"target": TARGETS["datasheet"][0], "status": "solve failed", "met": False,
                "failure": record.get("failure")}  # fmt: skip
    design = [record["design"][name] for name in DESIGN_NAMES]
    clearance = bool(config.constraints is not None and config.constraints.leg_clearance)
    result = certify_workspace(
        design, config.workspace, config.three_points, gap=0.01, max_boxes=10**7, clearance=clearance,
        max_seconds=max_seconds,
    )  # fmt: skip
    low, high = workspace_roots(config.workspace)[0][0]
    physics = certify_physics_box(design, config.physics, low, high, config.three_points, 0.01, 10**7, max_seconds)
    statuses = {result.status, physics.status}
    status = "certified" if statuses == {"certified"} else "/".join(sorted(statuses))
    extra = {
        "design": record["design"],
        "cond_upper": result.cond_upper,
        "cond_found": result.cond_lower,
        "achieved_gap": result.achieved_gap,
        "platform_angle_deg": list(result.platform_angle_deg),
        "stroke_ratio_upper": result.stroke_ratio_upper,
        "clearance": [result.clearance_lower, result.clearance_found],
        "leg_force_N": [physics.leg_force_upper_N, physics.leg_force_found_N],
        "frequency_hz": [physics.frequency_lower_hz, physics.frequency_found_hz],
        "physics_gap": physics.achieved_gap,
        "physics_boxes": physics.boxes,
        "physics_seconds": round(physics.seconds, 2),
    }
    message = f"{result.message}; physics: {physics.message}"
    return _target_run("datasheet", result.boxes, result.seconds + physics.seconds, status, message, extra)


def target_runs(design, three_points, max_seconds: float = 60.0, datasheet: str = DATASHEET) -> dict:
    """Per target (TARGETS) its run: status, boxes, seconds, whether it was met; design: the demo's
    worst_condition_number optimum (the six-axis and cond(J) targets)."""
    return {
        "six_axes_cond_M": _certify_target("six_axes_cond_M", design, SIX_AXES, three_points, max_seconds),
        "half_six_axes_cond_J": _certify_target(
            "half_six_axes_cond_J", design, HALF_SIX_AXES, three_points, max_seconds, jacobian="J"
        ),
        "singular_inside": _certify_target("singular_inside", FIG4_B, SINGULAR_INSIDE, ThreePoints(), max_seconds),
        "datasheet": _datasheet_target(datasheet, max_seconds),
    }


def _sampled_worst(design, workspace: Workspace, three_points) -> float:
    offsets = np.unique(np.vstack([sample_offsets(workspace), verify_offsets(workspace)]), axis=0)
    return evaluate_over_poses(design, offsets, three_points).worst_cond_M


def gap_scaling(design, three_points, max_seconds: float = 60.0, gaps=GAPS) -> dict:
    """Per small box and target gap: status, bound, found, boxes, seconds, and seconds relative to the 5 % run."""
    report = {}
    for label, workspace in SMALL_BOXES.items():
        runs = []
        for gap in gaps:
            result = certify_workspace(
                design, workspace, three_points, gap=gap, max_boxes=10**7, max_seconds=max_seconds
            )
            runs.append(
                {
                    "target_gap": gap,
                    "status": result.status,
                    "cond_upper": result.cond_upper,
                    "cond_found": result.cond_lower,
                    "cond_gap": result.cond_gap,
                    "boxes": result.boxes,
                    "seconds": round(result.seconds, 3),
                }
            )
        for run in runs:
            run["time_ratio_to_first_gap"] = round(run["seconds"] / max(runs[0]["seconds"], 1e-9), 2)
        report[label] = {"workspace": workspace.to_config(), "runs": runs}
    return report


def certify_benchmark(config_path: str, max_seconds: float = 60.0, gaps=GAPS, progress: bool = False) -> dict:
    """The report: per design and box, per gap, the bound, the best value found, gap, boxes, seconds."""
    config = load_config(config_path)
    start = config.starts[0]
    entries = []
    for cost in config.costs:
        record = solve_task(config, cost, start)
        if not record.get("success"):
            entries.append({"cost": cost, "start": start.name, "success": False, "failure": record.get("failure")})
            continue
        design = [record["design"][name] for name in DESIGN_NAMES]
        radius = config.gauge.value if config.gauge.kind == "platform_radius" else 1.0
        boxes = {
            "config": config.workspace,
            "six_axes": replace(SIX_AXES, scale=radius) if radius != 1.0 else SIX_AXES,
        }
        entry = {"cost": cost, "start": start.name, "success": True, "design": record["design"], "boxes": {}}
        for label, workspace in boxes.items():
            runs = []
            for gap in gaps:
                result = certify_workspace(
                    design, workspace, config.three_points, gap=gap, max_boxes=10**7,
                    progress=progress, max_seconds=max_seconds,
                )  # fmt: skip
                runs.append(
                    {
                        "target_gap": gap,
                        "status": result.status,
                        "cond_upper": result.cond_upper,
                        "cond_found": result.cond_lower,
                        "cond_gap": result.cond_gap,
                        "achieved_gap": result.achieved_gap,
                        "boxes": result.boxes,
                        "seconds": round(result.seconds, 2),
                        "message": result.message,
                    }
                )
            entry["boxes"][label] = {
                "workspace": workspace.to_config(),
                "sampled_worst_cond_M": _sampled_worst(design, workspace, config.three_points),
                "runs": runs,
            }
        entries.append(entry)
    first = next((e for e in entries if e["success"]), None)
    scaling = targets = None
    if first is not None:
        design = [first["design"][name] for name in DESIGN_NAMES]
        scaling = {"cost": first["cost"], "boxes": gap_scaling(design, config.three_points, max_seconds)}
        targets = target_runs(design, config.three_points, max_seconds)
    return {
        "config": str(config_path),
        "date": measured_now(),
        "max_seconds_per_run": max_seconds,
        "designs": entries,
        "gap_scaling": scaling,
        "targets": targets,
    }


def format_certify(report: dict) -> str:
    """A table: one line per design, box and target gap."""
    lines = [
        f"certification of the optima of {report['config']} (time budget {report['max_seconds_per_run']:g} s per run)",
        f"{'cost':<26} {'box':<9} {'sampled':>9} {'target':>7} {'bound':>9} {'found':>9} {'gap':>8} "
        f"{'boxes':>7} {'s':>7}  status",
    ]
    for entry in report["designs"]:
        if not entry["success"]:
            lines.append(f"{entry['cost']:<26} solve failed: {entry['failure']}")
            continue
        for label, box in entry["boxes"].items():
            for run in box["runs"]:
                bound = "null" if run["cond_upper"] is None else f"{run['cond_upper']:.5g}"
                gap = "n/a" if run["cond_gap"] is None else f"{100 * run['cond_gap']:.3g}%"
                lines.append(
                    f"{entry['cost']:<26} {label:<9} {box['sampled_worst_cond_M']:>9.5g} "
                    f"{100 * run['target_gap']:>6.3g}% {bound:>9} {run['cond_found']:>9.5g} {gap:>8} "
                    f"{run['boxes']:>7} {run['seconds']:>7.1f}  {run['status']}"
                )
    scaling = report.get("gap_scaling")
    if scaling:
        lines.append(f"smaller boxes, optimum of {scaling['cost']}: how the work grows as the gap shrinks")
        for label, box in scaling["boxes"].items():
            for run in box["runs"]:
                bound = "null" if run["cond_upper"] is None else f"{run['cond_upper']:.6g}"
                lines.append(
                    f"  {label:<11} target {100 * run['target_gap']:>5.3g}%  bound {bound:>9}  found "
                    f"{run['cond_found']:.6g}  {run['boxes']:>7} boxes  {run['seconds']:>7.2f} s "
                    f"({run['time_ratio_to_first_gap']:g}x)  {run['status']}"
                )
    for label, run in (report.get("targets") or {}).items():
        lines.append(
            f"target {label}: {run['target']} in <= {run.get('limit_s', 0):g} s: {run['status']}, "
            f"{run.get('boxes', 0)} boxes, {run.get('seconds', 0):g} s ({'met' if run['met'] else 'not met'})"
        )
    lines.append("sampled: worst cond(M) over the samples and verify grid; bound: proven upper bound over the box;")
    lines.append("found: the worst value at a pose found by the search; gap = bound / found - 1")
    return "\n".join(lines)
