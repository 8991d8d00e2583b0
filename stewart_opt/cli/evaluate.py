"""`stewart-opt evaluate`: the indices of a design or a 6-6 architecture at a pose, or over a workspace."""

from __future__ import annotations

import sys

import numpy as np

from ..model.design import DESIGN_NAMES, hexagon_radius, parse_design
from ..model.indices import evaluate_design
from ..model.json_numbers import strict_json
from ..model.physics import evaluate_design_physics, evaluate_physics
from ..model.pose import POSE_NAMES
from ..model.workspace import absolute_pose, offset_record, sample_offsets, verify_offsets
from ..model.workspace_indices import (
    architecture_indices,
    architecture_points,
    evaluate_architecture_over_poses,
    evaluate_over_poses,
)
from ..model.workspace_physics import physics_over_poses
from ..study.config.architecture_file import (
    load_architecture,
    load_physics_file,
    load_workspace_file,
    parse_length,
    parse_pose,
)
from ..study.errors import ConfigError
from .common import EXIT_CERTIFY_BUDGET, EXIT_INTERRUPTED, EXIT_NOT_CERTIFIED, EXIT_OK, bounded_float, bounded_int
from .option_checks import given_options, parsed, refused
from .physics_output import offset_lines, physics_lines, pose_lines, workspace_physics_lines, workspace_physics_record


def _number(value) -> str:
    return "inf (singular)" if value == float("inf") else ("n/a" if value is None else f"{value:.10g}")


def _pose_line(pose) -> str:
    record = offset_record(pose)
    return "pose: " + ", ".join(f"{name}={record[name]:g}" for name in POSE_NAMES) + "  (length, degrees)"


def _indices_lines(indices, length_note: str) -> list[str]:
    lines = [f"singular: {indices.reason}"] if indices.reason else []
    lines += [
        f"cond(M)        {_number(indices.cond_M)}",
        f"cond(J)        {_number(indices.cond_J)}   ({length_note})",
        f"|det M|        {_number(indices.det_M)}",
        f"mean sigma(M)  {_number(indices.mean_sigma_M)}",
        f"min sigma(M)   {_number(indices.min_sigma_M)}",
    ]
    if indices.sigma_M is not None:
        lines.append("sigma(M)       " + " ".join(f"{s:.6g}" for s in indices.sigma_M))
    if indices.sigma_J is not None:
        lines.append("sigma(J)       " + " ".join(f"{s:.6g}" for s in indices.sigma_J))
    return lines


def _design_line(design: dict) -> str:
    return "design: " + ", ".join(f"{n}={design[n]:g}" for n in DESIGN_NAMES)


def _physics(args):
    """The Physics of --config, or None."""
    return None if args.config is None else load_physics_file(args.config)


def _design_pose(args, zp: float):
    """The absolute pose (6,) from --pose, or from --offset about the neutral pose; None: neither."""
    if args.offset is not None:
        if args.pose is not None:
            raise ConfigError("--offset", "", "give either --pose (absolute) or --offset (about the neutral pose)")
        return parse_pose(args.offset, "--offset") + np.array([0.0, 0.0, zp, 0.0, 0.0, 0.0])
    return None if args.pose is None else parse_pose(args.pose)


def _evaluate_design(args) -> int:
    try:
        design = parse_design(args.design)
    except ValueError as error:
        raise ConfigError("--design", "", str(error)) from None
    length = parse_length(args.length)
    pose = _design_pose(args, design["zp"])
    physics = _physics(args)
    try:
        indices = evaluate_design(design, pose_rad=pose, length=length)
    except ValueError as error:
        raise ConfigError("--design", "", str(error)) from None
    vector = np.array([design[n] for n in DESIGN_NAMES])
    shown_pose = np.array([0, 0, vector[4], 0, 0, 0]) if pose is None else pose
    legs = evaluate_over_poses(vector, [shown_pose - [0, 0, vector[4], 0, 0, 0]]).leg_lengths[0]
    length_note = "L = platform circumradius" if length is None else f"L = {length:g}"
    at_pose = None if physics is None else evaluate_design_physics(vector, shown_pose, physics)
    if args.json:
        record = {"design": design, "pose": offset_record(shown_pose), "length": length} | indices.to_json()
        record["offset"] = offset_record(shown_pose - [0, 0, vector[4], 0, 0, 0])
        record["leg_lengths"] = [float(v) for v in legs]
        if at_pose is not None:
            record |= at_pose.to_json()
        print(strict_json(record))
    else:
        lines = [_design_line(design)]
        if pose is not None:
            lines += pose_lines(pose, vector[4])
        lines += _indices_lines(indices, length_note)
        lines.append("leg lengths    " + " ".join(f"{v:.6g}" for v in legs))
        if at_pose is not None:
            lines += physics_lines(at_pose)
        print("\n".join(lines))
    return EXIT_OK


def _evaluate_architecture(args) -> int:
    architecture = load_architecture(args.architecture)
    if args.offset is not None:
        raise ConfigError("--offset", "", "works with --design only (an architecture file has no neutral pose)")
    if args.pose is None:
        raise ConfigError("--pose", "", "missing; --architecture needs the absolute pose x=..,y=..,z=..,roll=..,...")
    pose = parse_pose(args.pose)
    physics = _physics(args)
    length = parse_length(args.length)
    radius = float(np.max(np.linalg.norm(architecture.platform[:, :2], axis=1)))
    length_note = "L = platform radius" if length is None else f"L = {length:g}"
    length = radius if length is None else length
    points = architecture_points(architecture.platform, architecture.three_points)
    try:
        indices, legs = architecture_indices(architecture.base, architecture.platform, points, pose, length)
        over = evaluate_architecture_over_poses(architecture.base, architecture.platform, points, [pose], length)
    except ValueError as error:
        raise ConfigError(architecture.source, "three_points", str(error)) from None
    extra = {
        "leg_lengths": [float(v) for v in legs],
        "base_angle_deg": [float(v) for v in over.base_angle_deg[0]],
        "platform_angle_deg": [float(v) for v in over.platform_angle_deg[0]],
        "leg_clearance": float(over.clearance[0]),
    }
    at_pose = None if physics is None else evaluate_physics(architecture.base, architecture.platform, pose, physics)
    if args.json:
        record = {
            "architecture": architecture.source,
            "three_points": architecture.three_points.to_config(),
            "pose": offset_record(pose),
            "length": length,
        }
        physical = {} if at_pose is None else at_pose.to_json()
        print(strict_json(record | indices.to_json() | extra | physical))
        return EXIT_OK
    lines = [f"architecture: {architecture.source}", _pose_line(pose)] + _indices_lines(indices, length_note)
    lines += [
        "leg lengths    " + " ".join(f"{v:.6g}" for v in legs),
        "joint angles   base " + " ".join(f"{v:.3g}" for v in extra["base_angle_deg"]) + " deg",
        "               platform " + " ".join(f"{v:.3g}" for v in extra["platform_angle_deg"]) + " deg",
        f"leg clearance  {extra['leg_clearance']:.6g}",
    ]
    if at_pose is not None:
        lines += physics_lines(at_pose)
    print("\n".join(lines))
    return EXIT_OK


def _workspace_table(design: dict, samples, together, length) -> str:
    """samples: WorkspaceIndices over the samples; together: over the samples and the verify grid."""
    lines = [
        _design_line(design),
        f"poses: {len(samples.cond_M)} samples + verify grid = {len(together.cond_M)}; values over all of them",
        f"worst cond(M)       {_number(together.worst_cond_M)}   (over the samples: {_number(samples.worst_cond_M)})",
        *offset_lines(together.worst_pose_rad, design["zp"], "  at "),
        f"mean cond(M)        {_number(together.mean_cond_M)}",
        f"conditioning index  {_number(together.conditioning_index)}   (mean of 1/cond(M))",
        f"worst min sigma(M)  {_number(together.worst_min_sigma_M)}",
    ]
    if length is not None:
        lines.append(f"worst cond(J)       {_number(together.worst_cond_J)}   (L = {length:g})")
    lines.append("legs                min length  max length  max/min")
    for leg, ((low, high), ratio) in enumerate(zip(together.leg_range, together.stroke_ratio), start=1):
        lines.append(f"  leg {leg}             {low:<11.6g} {high:<11.6g} {ratio:.6g}")
    base, platform = together.max_base_angle_deg, together.max_platform_angle_deg
    lines += [
        f"max joint angle     base {base:.4g} deg, platform {platform:.4g} deg",
        f"min leg clearance   {together.min_clearance:.6g}",
        f"base radius         {together.base_radius:.6g}",
    ]
    return "\n".join(lines)


def _evaluate_workspace(args) -> int:
    if args.pose is not None or args.offset is not None:
        option = "--pose" if args.pose is not None else "--offset"
        raise ConfigError(option, "", "not used with --workspace (the poses come from the workspace)")
    try:
        design = parse_design(args.design)
    except ValueError as error:
        raise ConfigError("--design", "", str(error)) from None
    spec = load_workspace_file(args.workspace)
    physics = _physics(args) or spec.physics
    length = parse_length(args.length) if args.length is not None else spec.length
    vector = [design[n] for n in DESIGN_NAMES]
    if hexagon_radius(vector[2], vector[3]) == 0.0:
        raise ConfigError("--design", "", "zero-size platform (b1 = b2 = 0): the three points T coincide")
    samples = sample_offsets(spec.workspace)
    everything = np.unique(np.vstack([samples, verify_offsets(spec.workspace)]), axis=0)
    try:
        over_samples = evaluate_over_poses(vector, samples, spec.three_points, length)
        together = evaluate_over_poses(vector, everything, spec.three_points, length)
    except ValueError as error:
        raise ConfigError("--design", "", str(error)) from None
    physical = None if physics is None else physics_over_poses(vector, everything, physics)
    certified = physical_certified = stop = None
    if args.certify:
        certified, physical_certified, stop = _certify(args, vector, spec, length, physics)
    if args.json:
        record = {
            "design": design,
            "workspace": spec.workspace.to_config(),
            "three_points": spec.three_points.to_config(),
            "samples": over_samples.to_json(),
            "all": together.to_json(),
        }
        record["all"]["worst_pose_absolute"] = offset_record(absolute_pose(vector[4], together.worst_pose_rad))
        record["samples"]["worst_pose_absolute"] = offset_record(absolute_pose(vector[4], over_samples.worst_pose_rad))
        if physical is not None:
            record["physics"] = workspace_physics_record(physical, vector[4])
        if certified is not None:
            record["certified"] = certified.to_json()
        if physical_certified is not None:
            from ..study.records.certification import physics_record

            record["certified"] |= physics_record(physical_certified, certified.covers)
        elif certified is not None and physics is not None:
            from ..study.records.certification import physics_not_run

            record["certified"]["physics_certification"] = physics_not_run(stop())
        print(strict_json(record))
    else:
        lines = [_workspace_table(design, over_samples, together, length)]
        if physical is not None:
            lines += workspace_physics_lines(physical, vector[4])
        if certified is not None:
            lines.append(_certified_table(certified))
        if physical_certified is not None:
            lines.append(_certified_physics_lines(physical_certified, certified.covers))
        elif physics is not None and certified is not None:
            from ..study.records.certification import physics_not_run

            lines.append(f"certified physics {certified.covers}: {physics_not_run(stop())['message']}")
        print("\n".join(lines))
    if certified is None:
        return EXIT_OK
    status = _certified_status(certified, physical_certified, stop)
    if status == EXIT_INTERRUPTED:
        print(
            f"error: interrupted by {stop.name}: the bounds printed hold {certified.covers}, "
            "looser than asked (the certification stopped early)",
            file=sys.stderr,
        )
    return status


def _certified_status(result, physical, stop) -> int:
    """Exit status of a certification (cond and, when asked, the physical indices): 130 a signal
    ended it; 7 no cond bound or a singular pose (M's or the physics'); 8 a budget or the least box
    width ended short of the gap (the bounds printed hold, looser); 0 every bound reached it."""
    if stop():
        return EXIT_INTERRUPTED
    statuses = [result.status] + ([] if physical is None else [physical.status])
    if result.cond_upper is None or "singular" in statuses:
        return EXIT_NOT_CERTIFIED
    return EXIT_OK if all(status == "certified" for status in statuses) else EXIT_CERTIFY_BUDGET


def _certify(args, vector, spec, length, physics):
    """(CertifiedBounds, PhysicsBounds or None, SignalStop): proven bounds over what the workspace
    asks for, its box and its task poses (stewart_opt.certify), and of the physical indices when
    there is a physics; the first SIGINT or SIGTERM ends them at once, keeping what was proven."""
    from ..certify import certify_workspace
    from ..certify.interruption import SignalStop
    from ..study.records.certification import certify_physics_over

    if not args.gap > 0:
        raise ConfigError("--gap", "", f"expected a relative gap > 0, got {args.gap:g}")
    clearance = bool(spec.constraints is not None and spec.constraints.leg_clearance)
    stop = SignalStop()
    with stop.installed():
        certified = certify_workspace(
            vector, spec.workspace, spec.three_points, length, spec.jacobian, args.gap, args.max_boxes, clearance,
            True, stop=stop,
        )  # fmt: skip
    physical = None
    # at a singular pose of M the leg forces are unbounded: the physics is not certified there either
    if physics is not None and not stop() and certified.status != "singular":
        try:
            with stop.installed(raising=True):
                physical = certify_physics_over(vector, physics, spec.workspace, spec.three_points, args.gap,
                                                args.max_boxes)  # fmt: skip
        except KeyboardInterrupt:
            if stop.signum is None:
                raise
    return certified, physical, stop


def _certified_table(result) -> str:
    """The certified bounds as text, below the sampled table."""
    name = f"cond({result.jacobian})"
    upper = "null (not certified)" if result.cond_upper is None else f"{result.cond_upper:.6g}"
    lines = [
        f"certification ({result.boxes} boxes, {result.seconds:.2f} s): {result.message}",
        f"  {name} upper bound  {upper}   (worst found {_number(result.cond_lower)})",
        f"  min sigma(M) lower bound  {result.sigma_min_lower:.6g}   (least found {result.sigma_min_upper:.6g})",
        f"  stroke ratio upper bound  {result.stroke_ratio_upper:.6g}",
        f"  joint angle upper bounds  base {result.base_angle_deg[0]:.4g} deg, "
        f"platform {result.platform_angle_deg[0]:.4g} deg",
    ]
    for leg, (low, high) in enumerate(result.leg_length, start=1):
        lines.append(f"  leg {leg} length in          [{low:.6g}, {high:.6g}]")
    if result.clearance_lower is not None:
        lines.append(f"  leg clearance lower bound {result.clearance_lower:.6g}")
    return "\n".join(lines)


def _certified_physics_lines(bounds, covers: str) -> str:
    """The proven bounds of the physical indices as text (certify/physics_bound.py); covers: over what."""
    force = "null (not proven finite)" if bounds.leg_force_upper_N is None else f"{bounds.leg_force_upper_N:.6g}"
    return "\n".join(
        [
            f"certified physics {covers} ({bounds.boxes} boxes, {bounds.seconds:.2f} s, {bounds.status})",
            f"  max |leg force| upper bound   {force} N   (largest found {bounds.leg_force_found_N:.6g} N)",
            f"  first natural frequency lower bound  {bounds.frequency_lower_hz:.6g} Hz   "
            f"(least found {bounds.frequency_found_hz:.6g} Hz)",
        ]
    )


def cmd_evaluate(args) -> int:
    if args.certify and args.workspace is None:
        raise ConfigError("--certify", "", "needs --design with --workspace CONFIG (it bounds over a workspace box)")
    if args.architecture is not None:
        if args.workspace is not None:
            raise ConfigError("--workspace", "", "works with --design only")
        return _evaluate_architecture(args)
    if args.workspace is not None:
        return _evaluate_workspace(args)
    return _evaluate_design(args)


def add_parser(commands) -> None:
    evaluate = commands.add_parser(
        "evaluate", help="indices of a design or a 6-6 architecture at a pose, or of a design over a workspace"
    )
    which = evaluate.add_mutually_exclusive_group(required=True)
    which.add_argument("--design", help="e.g. a1=3.464,a2=0,b1=1.732,b2=0,zp=1.732")
    which.add_argument(
        "--architecture", metavar="FILE", help="YAML with base: [[x, y] x6], platform: [[x, y] x6] [, three_points]"
    )
    evaluate.add_argument(
        "--pose",
        help="absolute pose x=..,y=..,z=..,roll=..,pitch=..,yaw=.. (length, degrees; omitted: 0) "
        "[the neutral pose for --design]",
    )
    evaluate.add_argument(
        "--offset",
        help="pose about the neutral pose [0, 0, zp, 0, 0, 0], as the workspace and every reported worst_pose "
        "use: x=..,y=..,z=..,roll=..,pitch=..,yaw=.. (length, degrees; omitted: 0); --design only",
    )
    evaluate.add_argument("--length", help="characteristic length L of J [platform radius]")
    evaluate.add_argument(
        "--config",
        metavar="CONFIG",
        help="YAML with a physics key: leg forces, stiffness and natural frequencies at the pose "
        "(with --workspace: over it; default there the workspace file's own physics)",
    )
    evaluate.add_argument(
        "--workspace", metavar="CONFIG", help="YAML with a workspace key: indices of --design over it"
    )
    evaluate.add_argument("--json", action="store_true", help="print a JSON object")
    evaluate.add_argument(
        "--certify", action="store_true", help="with --workspace: proven bounds over the whole continuous box"
    )
    # read as text: _checked_certify_options parses them once it knows --certify is there
    evaluate.add_argument("--gap", help="with --certify: target relative gap, in (0, 1e6] [0.01]")
    evaluate.add_argument(
        "--max-boxes", help=f"with --certify: budget of sub-boxes, an integer from 1 to {MAX_CERTIFY_BOXES} [50000]"
    )
    evaluate.set_defaults(handler=_checked_certify_options)


#: --gap's largest value, as the config's certify.gap; --max-boxes' largest: the certification's
#: memory grows by about 0.5 kB per box (157 MB at 2000 boxes, 166 MB at 20000 on a six-axis box),
#: so 2e6 boxes stay near 1.2 GB, under 2 GB (1e12 were accepted).
MAX_CERTIFY_GAP = 1e6
MAX_CERTIFY_BOXES = 2_000_000
#: The certification's options, read with --certify only: (default, parser of the text given).
CERTIFY_OPTIONS = {
    "gap": (0.01, bounded_float(0.0, MAX_CERTIFY_GAP)),
    "max_boxes": (50000, bounded_int(1, MAX_CERTIFY_BOXES)),
}


def _checked_certify_options(args) -> int:
    """cmd_evaluate once --gap and --max-boxes are known to come with --certify (else refused, not
    ignored) and within their bounds; those left out have their defaults."""
    given = given_options(args, {dest: default for dest, (default, _) in CERTIFY_OPTIONS.items()})
    for dest in sorted(given):
        if not args.certify:
            raise refused(dest, "evaluate without --certify", "--certify")
        setattr(args, dest, parsed(dest, getattr(args, dest), CERTIFY_OPTIONS[dest][1]))
    return cmd_evaluate(args)
