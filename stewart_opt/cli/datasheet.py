"""`stewart-opt datasheet`: a design's own data sheet (SI) over its config's workspace.

--design D --config CONFIG, or --from RESULTS [--cost C] (the verified best design of a run and
its config); --json prints the sheet's JSON; --out sheet.md | sheet.html writes it; --certify adds
proven bounds of every figure over the workspace's box, task poses and travel segments.
"""

from __future__ import annotations

import dataclasses
import math
import sys
from pathlib import Path

import numpy as np

from ..model.datasheet import AXES, TravelLimits, datasheet, leg_window
from ..model.design import DESIGN_NAMES, design_vector, parse_design
from ..model.json_numbers import strict_json
from ..model.workspace_indices import evaluate_over_poses
from ..study.config.architecture_file import run_config_with
from ..study.config.run_config import TOP_KEYS, one_run, parse_config
from ..study.errors import ConfigError
from .common import EXIT_CERTIFY_BUDGET, EXIT_NOT_CERTIFIED, EXIT_OK, say
from .evaluate import CERTIFY_OPTIONS
from .export import chosen_record
from .option_checks import check_output_file, given_options, parsed, refused

#: What --out may end with.
SHEET_SUFFIXES = (".md", ".html")


def run_config_of(directory: str, config: dict):
    """The RunConfig of a results directory's resolved config (its physical limits back under
    `constraints`, as a config file writes them)."""
    raw = {key: value for key, value in config.items() if key in TOP_KEYS}
    raw["constraints"] = dict(config.get("constraints") or {}) | dict(config.get("physics_constraints") or {})
    return one_run(parse_config(raw, directory), "datasheet")


def _inputs(args):
    """(design (5,), RunConfig, record or None, what the design is) from --design/--config or --from."""
    if (args.design is None) == (args.source is None):
        raise ConfigError("datasheet", "", "give --design with --config, or --from DIR (one of them)")
    if args.design is not None:
        if args.config is None:
            raise ConfigError("--design", "", "needs --config CONFIG (its workspace and physics)")
        if args.cost is not None:
            raise refused("cost", "datasheet --design", "--from")
        try:
            design = design_vector(parse_design(args.design))
        except ValueError as error:
            raise ConfigError("--design", "", str(error)) from None
        config = run_config_with(args.config, "physics", "{unit_m, payload, leg_stiffness_N_per_m, ...}", "datasheet")
        return design, config, None, args.config
    if args.config is not None:
        raise refused("config", "datasheet --from", "--design")
    raw, record = chosen_record(args.source, args.cost)
    config = run_config_of(args.source, raw)
    if config.physics is None:
        raise ConfigError(args.source, "physics", "the run has no physics; a data sheet needs its payload and legs")
    return design_vector(record["design"]), config, record, args.source


def travel_limits(design, config, offsets) -> TravelLimits:
    """What bounds the travel of `design` (5,): `config`'s limits, the stroke ratio's window from
    the legs' range over offsets (N, 6)."""
    constraints = config.constraints
    leg_range = None
    if constraints.stroke_ratio is not None:
        lengths = evaluate_over_poses(design, offsets, clearance=False).leg_lengths
        leg_range = np.column_stack([lengths.min(axis=0), lengths.max(axis=0)])
    return TravelLimits(
        leg_window(constraints.leg_length, constraints.stroke_ratio, leg_range),
        constraints.joint_angle_deg,
        constraints.leg_clearance,
    )


def sheet_of(design, config, source: str) -> dict:
    """The data sheet of `design` (5,) over `config`'s workspace (samples and verify grid); source:
    the config's file or results folder, for the error of a config without a workspace."""
    if config.workspace is None:
        raise ConfigError(source, "workspace", "missing; a data sheet is over a workspace's poses")
    offsets = np.vstack([config.workspace.sample_offsets_rad(), config.workspace.verify_offsets_rad()])
    limits = travel_limits(design, config, offsets)
    sheet = datasheet(design, offsets, config.physics, config.actuator, limits)
    return {"design": dict(zip(DESIGN_NAMES, design.tolist()))} | sheet


def certified_bounds(design, config, sheet: dict, gap: float, max_boxes: int) -> dict:
    """Proven bounds beside the sampled worst (stewart_opt.certify over the workspace's box, task
    poses and travel segments): the load capacity (weight alone, so the load cases are left out)
    and the first natural frequency from below (physics_bound), then stiffness, resolution, speed
    and travel (datasheet_bound), each {worst, lower | upper | proven}; status: the worst of the two.
    A number not finite stays as it is (the sheet's table prints it, its JSON nulls and names it)."""
    from ..certify.branch_and_bound import workspace_roots
    from ..certify.datasheet_bound import certify_datasheet
    from ..study.records.certification import certify_physics_over

    weight_only = dataclasses.replace(config.physics, wrenches=())
    bounds = certify_physics_over(design, weight_only, config.workspace, config.three_points, gap, max_boxes)
    roots, _ = workspace_roots(config.workspace)
    figures = certify_datasheet(design, config.physics, roots, config.three_points, gap, max_boxes)
    statuses = ("certified", "budget", "singular")
    record = {
        "status": max(bounds.status, figures.status, key=statuses.index),
        "message": bounds.message,
        "gap": gap,
        "achieved_gap": bounds.achieved_gap,
        "boxes": bounds.boxes,
        "first_frequency_hz": {"lower": bounds.frequency_lower_hz, "found": bounds.frequency_found_hz},
        "figures": {
            "status": figures.status,
            "message": figures.message,
            "achieved_gap": figures.achieved_gap,
            "boxes": figures.boxes,
        },
    }
    force = None if config.actuator is None else config.actuator.force_N
    if "load_capacity_kg" in sheet and force is not None:
        upper = bounds.leg_force_upper_N
        lower = None if upper is None or upper <= 0 else force * config.physics.mass_kg / upper
        record["load_capacity_kg"] = {"lower": lower}
    record |= _figure_bounds(sheet, figures, config.physics.leg_stiffness_N_per_m, config.actuator)
    record |= _travel_bounds(design, config, sheet, gap)
    return record


def _figure_bounds(sheet: dict, figures, stiffness: float, actuator) -> dict:
    """{key: {axis: {worst, lower | upper}}} of stiffness, resolution and speed on the sheet."""
    proven = {"stiffness_N_per_m": ("lower", AXES[:3], figures.stiffness_lower_N_per_m(stiffness))}
    if "resolution_m" in sheet:
        values = figures.resolution_upper(actuator.resolution_m)
        proven |= {"resolution_m": ("upper", AXES[:3], values[:3]), "resolution_rad": ("upper", AXES[3:], values[3:])}
    if "velocity_m_s" in sheet:
        values = figures.velocity_lower(actuator.speed_m_s)
        proven |= {"velocity_m_s": ("lower", AXES[:3], values[:3]), "velocity_rad_s": ("lower", AXES[3:], values[3:])}
    return {
        key: {axis: {"worst": sheet[key].get(axis), side: value} for axis, value in zip(axes, values)}
        for key, (side, axes, values) in proven.items()
    }


def _travel_bounds(design, config, sheet: dict, gap: float) -> dict:
    """travel_m / travel_deg {axis: {sampled: [lo, hi], proven: [lo', hi'] or None}} (SI, degrees)."""
    from ..certify.datasheet_bound import proven_travel

    offsets = np.vstack([config.workspace.sample_offsets_rad(), config.workspace.verify_offsets_rad()])
    limits = travel_limits(design, config, offsets)
    unit = config.physics.unit_m
    record = {"travel_m": {}, "travel_deg": {}}
    for axis, name in enumerate(AXES):
        key, scale = ("travel_m", unit) if axis < 3 else ("travel_deg", 180.0 / math.pi)
        worst = sheet[key][name]
        proven = None
        if worst is not None:
            inner = proven_travel(design, axis, (worst[0] / scale, worst[1] / scale), limits, config.three_points, gap)
            proven = None if inner is None else [inner[0] * scale, inner[1] * scale]
        record[key][name] = {"sampled": worst, "proven": proven}
    return record


#: A limit's unit on the sheet by its kind (nlp/workspace/sensitivity.py); lengths in mm.
LIMIT_UNITS = {"length": "mm", "deg": "deg", "N": "N", "Hz": "Hz", "1": "1"}


def binding_record(design, config, cost: str) -> dict:
    """The optimum's binding limits with d best / d limit in the limit's own unit (per mm, per
    deg, per N, per Hz), and the KKT residual they leave; {} for a cost without per-pose rows."""
    from ..nlp.workspace.sensitivity import COSTS, binding_limits

    if cost not in COSTS:
        return {}
    offsets = np.vstack([config.workspace.sample_offsets_rad(), config.workspace.verify_offsets_rad()])
    limits = config.physics_limits
    physical = {"leg_force_N": limits.leg_force_max_N, "natural_frequency_hz": limits.natural_frequency_min_hz}
    bindings, residual = binding_limits(
        cost, design, offsets, config.variables, config.gauge, config.constraints, physical, config.physics
    )
    mm = config.physics.unit_m * 1e3  # mm per design unit
    rows = []
    for item in bindings:
        per = mm if item.kind == "length" else 1.0
        rows.append(
            {
                "limit": item.limit,
                "value": item.value * per,
                "unit": LIMIT_UNITS[item.kind],
                "d_best_d_limit": item.d_best_d_limit / per,
                "multiplier": item.multiplier,
                "active_rows": item.rows,
            }
        )
    return {"binding_limits": rows, "sensitivity_kkt_residual": residual}


def cmd_datasheet(args) -> int:
    given = given_options(args, {dest: default for dest, (default, _) in CERTIFY_OPTIONS.items()})
    for dest in sorted(given):
        if not args.certify:
            raise refused(dest, "datasheet without --certify", "--certify")
        setattr(args, dest, parsed(dest, getattr(args, dest), CERTIFY_OPTIONS[dest][1]))
    out = None
    if args.out is not None:
        if Path(args.out).suffix not in SHEET_SUFFIXES:
            raise ConfigError("--out", "", f"expected a sheet.md or sheet.html file, got {args.out!r}")
        out = check_output_file(args.out, "--out")
    design, config, record, source = _inputs(args)
    sheet = sheet_of(design, config, source)
    status = EXIT_OK
    if args.certify:
        sheet["certified"] = certified_bounds(design, config, sheet, args.gap, args.max_boxes)
        state = sheet["certified"]["status"]
        status = EXIT_NOT_CERTIFIED if state == "singular" else EXIT_OK if state == "certified" else EXIT_CERTIFY_BUDGET
    if record is not None:
        sheet["cost"] = record["cost"]
        sheet["start"] = record["start"]
        sheet |= binding_record(design, config, record["cost"])
    if out is not None:
        from ..report.datasheet_sheet import write_sheet

        title = f"Data sheet: {config.name}" + (f", best {record['cost']}" if record is not None else "")
        if record is not None:
            given = f"--from {args.source}" + (f" --cost {args.cost}" if args.cost else "")
        else:
            given = f"--design {args.design} --config {args.config}"
        origin = f"stewart-opt datasheet {given}" + (" --certify" if args.certify else "")
        written = write_sheet(sheet, out, title, origin)
        line = f"datasheet: {', '.join(str(p) for p in written)} ({source})"
        # on stdout, as `export` says what it wrote; on stderr beside --json, which stdout carries alone
        if args.json:
            print(line, file=sys.stderr)
        else:
            say(line)
    if args.json:
        say(strict_json(sheet, indent=1))  # a bound not finite (a singular pose): null, named under non_finite
    elif out is None:
        from ..report.datasheet_sheet import figure_rows

        say(f"data sheet of {source}: " + ", ".join(f"{n}={v:.6g}" for n, v in zip(DESIGN_NAMES, design)))
        for figure, axis, value, unit in figure_rows(sheet):
            say(f"  {figure:<44} {axis:<6} {value:>22} {unit}")
        for key, why in sheet["absent"].items():
            say(f"  (no {key}: {why})")
    return status


def add_parser(commands) -> None:
    command = commands.add_parser("datasheet", help="a design's data sheet (SI) over its config's workspace")
    command.add_argument("--design", help="a1=..,a2=..,b1=..,b2=..,zp=.. (with --config)")
    command.add_argument("--config", metavar="CONFIG", help="run config with workspace and physics (with --design)")
    command.add_argument("--from", dest="source", metavar="DIR", help="results directory: its verified best design")
    command.add_argument("--cost", help="which cost's best (with --from; needed when the run has several)")
    command.add_argument("--json", action="store_true", help="print the sheet as JSON (SI)")
    command.add_argument("--out", metavar="SHEET", help="write the sheet: SHEET.md (and its views' PNG) or SHEET.html")
    command.add_argument(
        "--certify", action="store_true", help="proven bounds of every figure over the workspace's box"
    )
    command.add_argument("--gap", help="with --certify: target relative gap, in (0, 1e6] [0.01]")
    command.add_argument("--max-boxes", help="with --certify: budget of sub-boxes [50000]")
    command.set_defaults(handler=cmd_datasheet)
