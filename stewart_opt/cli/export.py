"""`stewart-opt export`: a design as a MuJoCo model (MJCF)."""

from __future__ import annotations

import math
from pathlib import Path

from ..interop.mjcf import UNIT_M_RANGE
from ..model.design import DESIGN_NAMES, design_vector, parse_design
from ..study.config.architecture_file import load_physics_file
from ..study.config.physics_config import parse_physics
from ..study.errors import ConfigError
from ..study.records.results_file import best_record, read_records
from .common import EXIT_OK, bounded_float


def chosen_record(directory: str, cost: str | None) -> tuple[dict, dict]:
    """(run config, the verified best successful record of `cost`) of a results directory."""
    config, records = read_records(directory)
    costs = list(config.get("costs") or dict.fromkeys(r["cost"] for r in records))
    if not costs:
        raise ConfigError(directory, "", "no valid solve records to export")
    if cost is None:
        if len(costs) != 1:
            raise ConfigError(directory, "--cost", f"the run has costs {', '.join(costs)}; choose one with --cost")
        cost = costs[0]
    elif cost not in costs:
        raise ConfigError(directory, "--cost", f"unknown cost {cost!r}; the run has {', '.join(costs)}")
    record = best_record(records, cost)
    if record is None:
        raise ConfigError(directory, "--cost", f"no successful solve of {cost} to export")
    return config, record


def workspace_leg_range(config: dict, record: dict, source: str):
    """(6, 2) leg-length range a workspace run needs: the record's, else computed over the config's
    workspace (samples and verification grid); None for a run without a workspace."""
    workspace = record.get("workspace") if isinstance(record.get("workspace"), dict) else {}
    recorded = workspace.get("leg_range")
    if recorded is not None and all(v is not None for row in recorded for v in row):
        return recorded
    if not config.get("workspace"):
        return None
    from ..interop.view import workspace_leg_range as over_workspace
    from ..study.config.workspace_config import parse_workspace

    return over_workspace(record["design"], parse_workspace(config["workspace"], source))


def cmd_export(args) -> int:
    from ..interop.mjcf import Dynamics, write_mjcf

    if (args.design is None) == (args.source is None):
        raise ConfigError("export", "", "give --design or --from DIR (one of them)")
    leg_range = None
    physics = None if args.config is None else load_physics_file(args.config)
    physics_source = args.config  # who is named when MuJoCo refuses the physics' masses
    if args.design is not None:
        try:
            design = design_vector(parse_design(args.design))
        except ValueError as error:
            raise ConfigError("--design", "", str(error)) from None
        what = "design"
    else:
        config, record = chosen_record(args.source, args.cost)
        design = design_vector(record["design"])
        # a workspace run's actuators must reach every leg length its workspace needs
        leg_range = workspace_leg_range(config, record, args.source)
        if physics is None:  # the run's own physics, when it had one
            physics = parse_physics(config.get("physics"), args.source)
            physics_source = f"{args.source} (its run's config)"
        value = record.get("verified_objective", record.get("objective"))
        what = (
            f"{record['cost']} best (start {record['start']}, objective {'n/a' if value is None else f'{value:.6g}'})"
        )
    unit_m = _unit_m(args.unit_m, physics, physics_source)
    try:
        dynamics = Dynamics(unit_m=unit_m)
        path = write_mjcf(design, Path(args.mjcf), leg_range=leg_range, dynamics=dynamics, physics=physics)
    except ValueError as error:  # the design or the model refused before anything is written
        if physics is not None and _loads_without_physics(design, leg_range, dynamics):
            raise ConfigError(
                physics_source, "physics", f"{error} (the model's masses and gains come from it)"
            ) from None
        raise ConfigError(
            "--design" if args.design else args.source, "" if args.design else "design", str(error)
        ) from None
    values = ", ".join(f"{n}={v:.6g}" for n, v in zip(DESIGN_NAMES, design))
    ranges = "" if leg_range is None else " with the workspace's leg-length ranges as ctrlrange"
    physical = (
        "" if physics is None else f"; masses and leg stiffness {physics.leg_stiffness_N_per_m:g} N/m from the physics"
    )
    print(f"mjcf: {path} ({what}: {values}){ranges}{physical}")
    return EXIT_OK


def _unit_m(given: float | None, physics, physics_source: str | None) -> float:
    """Metres per design unit of the model without a physics: --unit-m (within UNIT_M_RANGE), else 1.
    With a physics its own unit_m sets the model (mjcf), so a different --unit-m is refused, not ignored."""
    if given is None:
        return 1.0
    low, high = UNIT_M_RANGE
    if not (math.isfinite(given) and low <= given <= high):
        raise ConfigError("--unit-m", "", f"expected metres per design unit within [{low:g}, {high:g}], got {given:g}")
    if physics is not None and given != physics.unit_m:
        raise ConfigError(
            "--unit-m",
            "",
            f"{given:g} differs from unit_m {physics.unit_m:g} of the physics in {physics_source}, which sets the "
            "model's unit; leave --unit-m out",
        )
    return given


def _loads_without_physics(design, leg_range, dynamics) -> bool:
    """Whether the model is accepted with the default masses and gains (then the physics' were refused)."""
    from ..interop.mjcf import check_loads, mjcf

    try:
        check_loads(mjcf(design, leg_range, dynamics))
    except ValueError:
        return False
    return True


def add_parser(commands) -> None:
    command = commands.add_parser("export", help="a design as a MuJoCo model (MJCF)")
    command.add_argument("--design", help="a1=..,a2=..,b1=..,b2=..,zp=..")
    command.add_argument("--from", dest="source", metavar="DIR", help="results directory: its verified best design")
    command.add_argument("--cost", help="which cost's best (with --from; needed when the run has several)")
    command.add_argument("--mjcf", required=True, metavar="FILE.xml", help="MJCF file to write")
    command.add_argument(
        "--unit-m",
        type=bounded_float(0.0, UNIT_M_RANGE[1]),
        help="metres per design unit, for gravity [1; with a physics its unit_m, which a different value may not "
        "override]",
    )
    command.add_argument(
        "--config",
        metavar="CONFIG",
        help="YAML with a physics key: payload, leg stiffness and unit for the model (with --from: the run's own)",
    )
    command.set_defaults(handler=cmd_export)
