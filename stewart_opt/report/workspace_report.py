"""The workspace section of the reproduction report: designs judged over a workspace.

The seed optimises at the neutral pose alone, because "the neutral pose gives the smallest
condition number over the workspace". This module checks that claim on a grid of poses, and
evaluates the neutral-pose optima and the Fig. 4 designs over the same workspace. Everything
is computed here (SVD over the grid, `model.workspace_indices`); nothing holds timings.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from ..model.design import DESIGN_NAMES, design_vector, hexagon_radius
from ..model.functions import semi_regular_model
from ..model.pose import rotation_matrix
from ..model.workspace import OFFSET_AXES, Workspace, grid_offsets, offset_record, sample_offsets
from ..model.workspace_indices import WorkspaceIndices, evaluate_over_poses

#: Half-width of the translation range, in units of the design's platform circumradius.
TRANSLATION_RB = 0.2
#: Half-width of the roll, pitch and yaw ranges (degrees).
ROTATION_DEG = 10.0
#: Levels per axis of the report's grid (odd, so the neutral pose is on it).
GRID_LEVELS = 5
#: Levels per axis of the two slices drawn in the cond(M) maps.
SLICE_LEVELS = 41
#: The neutral pose counts as the minimum when no grid pose is lower by more than this (relative).
NEUTRAL_RTOL = 1e-9
#: A leg clearance at or below this (length, platform radius 1) means two legs touch.
TOUCHING = 1e-9


def report_workspace(design) -> Workspace:
    """The report's workspace for `design`: +-TRANSLATION_RB platform radii in x, y, z, +-ROTATION_DEG
    in roll, pitch, yaw, sampled on a GRID_LEVELS grid."""
    vector = design_vector(design)
    half = TRANSLATION_RB * hexagon_radius(vector[2], vector[3])
    return Workspace(
        translation={axis: (-half, half) for axis in ("x", "y", "z")},
        rotation_deg={axis: (-ROTATION_DEG, ROTATION_DEG) for axis in ("roll", "pitch", "yaw")},
        samples={"grid": GRID_LEVELS},
        verify_grid=GRID_LEVELS,
    )


@dataclass(frozen=True)
class OverWorkspace:
    """One design evaluated on the report's grid (offsets (N, 6), angles in radians)."""

    label: str
    design: np.ndarray
    indices: WorkspaceIndices

    @property
    def neutral_row(self) -> int:
        return int(np.flatnonzero(np.all(self.indices.offsets_rad == 0.0, axis=1))[0])

    @property
    def neutral_cond(self) -> float:
        return float(self.indices.cond_M[self.neutral_row])

    @property
    def min_row(self) -> int:
        return int(np.argmin(self.indices.cond_M))

    @property
    def min_cond(self) -> float:
        return float(self.indices.cond_M[self.min_row])

    @property
    def min_offset(self) -> np.ndarray:
        return self.indices.offsets_rad[self.min_row]

    @property
    def poses_below_neutral(self) -> int:
        """Grid poses whose cond(M) is below the neutral pose's by more than NEUTRAL_RTOL."""
        return int(np.sum(self.indices.cond_M < self.neutral_cond * (1.0 - NEUTRAL_RTOL)))

    @property
    def neutral_is_minimum(self) -> bool:
        return self.poses_below_neutral == 0


def over_workspace(label: str, design) -> OverWorkspace:
    """`design` (5,) evaluated on the grid of `report_workspace(design)`."""
    vector = design_vector(design)
    workspace = report_workspace(vector)
    return OverWorkspace(label, vector, evaluate_over_poses(vector, grid_offsets(workspace, GRID_LEVELS)))


@dataclass(frozen=True)
class WorkspaceFacts:
    """claim: the designs the neutral-pose claim is checked on; optima: the neutral-pose optima
    (label -> OverWorkspace); family: worst cond(M) over the workspace corners of each member
    of the cond(M) optimum family a multistart found (None when not given)."""

    claim: dict[str, OverWorkspace]
    optima: dict[str, OverWorkspace]
    family: dict | None = None


def family_over_corners(designs) -> dict:
    """Worst cond(M) over the corners (and the neutral pose) of the report's workspace, for each
    design (5,) of a family: {"zp": (min, max), "worst_cond": (min, max), "count": n}."""
    vectors = [design_vector(d) for d in designs]
    corners = [sample_offsets(replace(report_workspace(v), samples="corners")) for v in vectors]
    worst = [evaluate_over_poses(v, offsets).worst_cond_M for v, offsets in zip(vectors, corners)]
    heights = [float(v[4]) for v in vectors]
    return {"zp": (min(heights), max(heights)), "worst_cond": (min(worst), max(worst)), "count": len(vectors)}


#: How each neutral-pose cost's optimum is named in the workspace tables.
OPTIMUM_LABELS = {
    "condition_number": "cond(M) optimum",
    "determinant": "det(M) optimum",
    "mean_singular_value": "mean sigma optimum",
    "min_singular_value": "min sigma optimum",
}


def collect_workspace(claim_designs: Mapping, optimum_designs: Mapping, family=None) -> WorkspaceFacts:
    """Evaluate every design (label -> (5,)) on the report's grid; `family` (designs) optional."""
    claim = {label: over_workspace(label, d) for label, d in claim_designs.items()}
    optima = {label: over_workspace(label, d) for label, d in optimum_designs.items()}
    return WorkspaceFacts(claim, optima, None if family is None else family_over_corners(family))


# ---- verdicts ----


def neutral_claim_status(facts: WorkspaceFacts) -> bool | None:
    """True if the neutral pose is the grid minimum of cond(M) for every claim design, False if
    for none, None if for some."""
    minima = [row.neutral_is_minimum for row in facts.claim.values()]
    return True if all(minima) else (False if not any(minima) else None)


def neutral_minimum_designs(facts: WorkspaceFacts) -> list[str]:
    return [label for label, row in facts.claim.items() if row.neutral_is_minimum]


def touching_legs(facts: WorkspaceFacts) -> list[str]:
    """Labels of the designs (claim and optima) with two legs that touch somewhere on the grid."""
    rows = {**facts.claim, **facts.optima}
    return [label for label, row in rows.items() if row.indices.min_clearance <= TOUCHING]


def below_base_plane(facts: WorkspaceFacts) -> list[str]:
    """Designs with a leg more than 90 deg from the base normal somewhere: a platform joint below the base plane."""
    rows = {**facts.claim, **facts.optima}
    return [label for label, row in rows.items() if row.indices.max_base_angle_deg > 90.0]


# ---- text ----


def _g(value, digits: int = 6) -> str:
    return "inf" if value is None or not np.isfinite(value) else f"{value:.{digits}g}"


def design_text(design) -> str:
    return ", ".join(f"{n}={_g(v, 4)}" for n, v in zip(DESIGN_NAMES, design_vector(design)))


def offset_text(offset) -> str:
    """An offset (6,) as 'dx=.., dy=.., dz=.., roll=.., pitch=.., yaw=..' (length, degrees)."""
    record = offset_record(offset)
    names = {"x": "dx", "y": "dy", "z": "dz"}
    return ", ".join(f"{names.get(axis, axis)}={_g(record[axis] + 0.0, 4)}" for axis in OFFSET_AXES)


def _verdict(holds: bool | None) -> str:
    return {True: "**holds**", False: "**does not hold**", None: "**holds in part**"}[holds]


def render_claim(facts: WorkspaceFacts, figures: Mapping[str, str]) -> list[str]:
    """Markdown lines of (a): where cond(M) is smallest over the grid, and the claim's verdict."""
    poses = len(next(iter(facts.claim.values())).indices.offsets_rad)
    status = neutral_claim_status(facts)
    holding = neutral_minimum_designs(facts)
    failing = [label for label in facts.claim if label not in holding]
    lines = [
        "### The neutral pose and the smallest cond(M) over the workspace",
        "",
        f"The seed optimises at the neutral pose because, it says, that pose gives the smallest condition number over "
        f"the workspace. Checked on a grid of {GRID_LEVELS} levels per axis ({poses} poses, the neutral pose among "
        f"them): verdict {_verdict(status)}. The neutral pose is the grid minimum of cond(M) for: "
        f"{', '.join(holding) or 'none'}; it is not for: {', '.join(failing) or 'none'}.",
        "",
        "| design | cond(M) at neutral | smallest cond(M) on the grid | at offset | poses below neutral |",
        "|---|---|---|---|---|",
    ]
    for label, row in facts.claim.items():
        lines.append(
            f"| {label} | {_g(row.neutral_cond, 7)} | {_g(row.min_cond, 7)} | {offset_text(row.min_offset)} | "
            f"{row.poses_below_neutral} of {poses} |"
        )
    lowered = [label for label, row in facts.claim.items() if not row.neutral_is_minimum and row.min_offset[2] < 0]
    lines += [""]
    if lowered:
        lines.append(
            f"For {', '.join(lowered)} the smallest cond(M) lies at a lowered platform (dz < 0): cond(M) falls with "
            "the height there, as in the zp sweep of claim 4, so poses below the neutral one are better conditioned."
        )
    if holding:
        lines.append(
            "A pose offset dz moves the platform as a change of zp does, so a design that minimises cond(M) over zp "
            f"at the neutral pose is stationary in z; the neutral pose is the grid minimum for {', '.join(holding)}."
        )
    lines += ["", f"![cond(M) maps]({figures['maps']})", ""]
    return lines


def render_optima(facts: WorkspaceFacts, figures: Mapping[str, str], preamble: Sequence[str] = ()) -> list[str]:
    """Markdown lines of (b): the neutral-pose optima and Fig. 4 over the workspace; `preamble`
    lines go right after the heading."""
    rows = {**facts.claim, **facts.optima}
    lines = [
        "### The neutral-pose optima and Fig. 4 over the workspace",
        "",
        *preamble,
        "Each design on the same grid: the largest and the mean cond(M), the largest stroke ratio (max / min length",
        "of a leg over the grid), the largest angle between a leg and the base normal z and between a leg and the",
        "platform normal R e_z, and the least distance between two legs (segments; legs that share a joint touch).",
        "",
        "| design | worst cond(M) | worst pose | mean cond(M) | stroke ratio | base angle (deg) | "
        "platform angle (deg) | leg clearance |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for label, row in rows.items():
        indices = row.indices
        lines.append(
            f"| {label} | {_g(indices.worst_cond_M)} | {offset_text(indices.worst_pose_rad)} | "
            f"{_g(indices.mean_cond_M)} | "
            f"{_g(float(np.max(indices.stroke_ratio)), 4)} | {_g(indices.max_base_angle_deg, 4)} | "
            f"{_g(indices.max_platform_angle_deg, 4)} | {_g(indices.min_clearance, 3)} |"
        )
    lines += ["", "The designs: " + "; ".join(f"{label}: {design_text(row.design)}" for label, row in rows.items())]
    best = min(rows.values(), key=lambda row: row.indices.worst_cond_M)
    worst = max(rows.values(), key=lambda row: row.indices.worst_cond_M)
    lines += [
        "",
        f"Over this workspace the best-conditioned design is {best.label} (worst cond(M) "
        f"{_g(best.indices.worst_cond_M)}), the worst is {worst.label} ({_g(worst.indices.worst_cond_M)}, "
        f"{_g(worst.indices.worst_cond_M / worst.neutral_cond, 4)} times its neutral value).",
    ]
    under = below_base_plane(facts)
    if under:
        lines.append(
            "A leg more than 90 deg from the base normal means a platform joint below the base plane: "
            + ", ".join(under)
            + "."
        )
    touching = touching_legs(facts)
    if touching:
        lines.append(
            "Legs touch (clearance 0) for "
            + ", ".join(touching)
            + ": a zero short side (a2 or b2) makes two legs share a joint."
        )
    if facts.family is not None:
        family = facts.family
        lines.append(
            f"The cond(M) optimum is a family: the {family['count']} designs of the multistart that reach its best "
            f"value span zp from {_g(family['zp'][0], 4)} to {_g(family['zp'][1], 4)}, and their worst cond(M) "
            f"over the workspace corners (and the neutral pose) ranges from {_g(family['worst_cond'][0])} to "
            f"{_g(family['worst_cond'][1])}."
        )
    lines += ["", f"![worst poses]({figures['worst']})", ""]
    return lines


# ---- figures ----


def _slice_offsets(design, axes: tuple[int, int]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(levels of the first axis, of the second, offsets (levels^2, 6)) of a slice through the
    neutral pose along two offset columns of the report's workspace; the other offsets 0."""
    ranges = report_workspace(design).axis_ranges()
    first = np.linspace(*ranges[axes[0]], SLICE_LEVELS)
    second = np.linspace(*ranges[axes[1]], SLICE_LEVELS)
    grid_first, grid_second = np.meshgrid(first, second, indexing="xy")
    offsets = np.zeros((grid_first.size, 6))
    offsets[:, axes[0]] = grid_first.ravel()
    offsets[:, axes[1]] = grid_second.ravel()
    return first, second, offsets


#: The slices of the cond(M) maps: (offset columns, axis labels, factor from the offset's unit).
SLICES = (
    ((0, 1), "x-y", "dx (platform radius 1)", "dy", 1.0),
    ((0, 2), "x-z", "dx (platform radius 1)", "dz", 1.0),
    ((3, 4), "roll-pitch", "roll (deg)", "pitch (deg)", float(np.degrees(1.0))),
)


def cond_maps(designs: Mapping, path: Path) -> Path:
    """PNG of cond(M) over slices of the report's workspace through the neutral pose (x-y, x-z:
    no rotation; roll-pitch: no translation, yaw 0), one row per design (label -> (5,))."""
    from matplotlib.figure import Figure

    figure = Figure(figsize=(4.6 * len(SLICES), 3.8 * len(designs)))
    axes = figure.subplots(len(designs), len(SLICES), squeeze=False)
    for row, (label, design) in zip(axes, designs.items()):
        for ax, (columns, name, xlabel, ylabel, unit) in zip(row, SLICES):
            first, second, offsets = _slice_offsets(design, columns)
            cond = evaluate_over_poses(design, offsets).cond_M.reshape(len(second), len(first))
            mesh = ax.pcolormesh(first * unit, second * unit, cond, shading="auto", cmap="viridis")
            ax.contour(first * unit, second * unit, cond, colors="white", linewidths=0.5, levels=8)
            figure.colorbar(mesh, ax=ax, label="cond(M)")
            low = np.unravel_index(np.argmin(cond), cond.shape)
            neutral = cond[len(second) // 2, len(first) // 2]
            ax.plot(0.0, 0.0, "r+", ms=12, mew=2, label=f"neutral: {neutral:.4g}")
            ax.plot(first[low[1]] * unit, second[low[0]] * unit, "kx", ms=9, mew=2, label=f"slice min: {cond[low]:.4g}")
            ax.set(xlabel=xlabel, ylabel=ylabel, title=f"{label}: {name} slice")
            ax.legend(fontsize=7, loc="upper right")
    # fixed margins: a layout engine would cost more than drawing the maps
    figure.subplots_adjust(left=0.06, right=0.98, bottom=0.07, top=0.95, wspace=0.32, hspace=0.32)
    figure.savefig(path, dpi=90)
    return Path(path)


def joints_at(design, offset) -> tuple[np.ndarray, np.ndarray]:
    """(base joints (6, 3), platform joints (6, 3) in the base frame) of `design` at an offset (6,)."""
    vector = design_vector(design)
    out = semi_regular_model()(design=vector, pose=[0, 0, vector[4], 0, 0, 0], length=1.0)
    base, platform = np.array(out["base"]), np.array(out["platform"])
    offset = np.asarray(offset, dtype=float)
    rotation = np.array(rotation_matrix(*offset[3:]), dtype=float)
    position = offset[:3] + np.array([0.0, 0.0, vector[4]])
    return base, position + platform @ rotation.T


def worst_pose_views(rows: Mapping[str, OverWorkspace], path: Path) -> Path:
    """PNG of 3-D views: each design at its worst grid pose (platform at the neutral pose dotted)."""
    from matplotlib.figure import Figure

    figure = Figure(figsize=(5.0 * len(rows), 5.0))
    for index, row in enumerate(rows.values()):
        ax = figure.add_subplot(1, len(rows), index + 1, projection="3d")
        base, neutral = joints_at(row.design, np.zeros(6))
        _, platform = joints_at(row.design, row.indices.worst_pose_rad)
        rings = (
            (base, "-", "tab:blue", "base"),
            (neutral, ":", "0.6", "platform at the neutral pose"),
            (platform, "-", "tab:red", "platform at the worst pose"),
        )
        for points, style, colour, name in rings:
            ring = np.vstack([points, points[:1]])
            ax.plot(ring[:, 0], ring[:, 1], ring[:, 2], style, color=colour, lw=1.5, label=name)
        for leg, (a, b) in enumerate(zip(base, platform)):
            ax.plot([a[0], b[0]], [a[1], b[1]], [a[2], b[2]], color="0.2", lw=1.2, label="legs" if leg == 0 else None)
        ax.legend(fontsize=7, loc="upper left")
        ax.scatter(*platform.T, color="tab:red", s=8)
        ax.scatter(*base.T, color="tab:blue", s=8)
        span = max(np.ptp(np.vstack([base, platform]), axis=0))
        centre = np.vstack([base, platform]).mean(axis=0)
        ax.set(xlim=centre[0] + np.array([-0.5, 0.5]) * span, ylim=centre[1] + np.array([-0.5, 0.5]) * span)
        ax.set(zlim=centre[2] + np.array([-0.5, 0.5]) * span, xlabel="x", ylabel="y", zlabel="z")
        ax.set_box_aspect((1, 1, 1))
        ax.view_init(elev=18, azim=-60)
        ax.set_title(
            f"{row.label} at its worst pose, cond(M) = {row.indices.worst_cond_M:.4g}\n"
            f"{offset_text(row.indices.worst_pose_rad)}",
            fontsize=8,
        )
    figure.subplots_adjust(left=0.02, right=0.96, bottom=0.04, top=0.9, wspace=0.1)
    figure.savefig(path, dpi=100)
    return Path(path)


# ---- the workspace optimum under constraints, as the workspace grows ----

#: Limits of the constrained workspace optimum (platform radius 1): every leg's stroke ratio,
#: the joint angles (degrees) at the base and at the platform, and the base circumradius.
STROKE_RATIO = 1.6
JOINT_ANGLE_DEG = (50.0, 60.0)
BASE_RADIUS_MAX = 2.0
#: Lower bound on both short sides a2, b2 (platform radius 1): keeps the joints of a pair apart.
SHORT_SIDE_MIN = 0.2
#: Workspace sizes of the constrained optimum: factors on the report's workspace.
SIZES = (0.5, 1.0, 1.5)
#: Levels per axis of the grid the exchange method verifies on (the report re-checks on GRID_LEVELS).
EXCHANGE_VERIFY = 3
#: First start: Fig. 4 (a) with its short sides raised to SHORT_SIDE_MIN.
FIRST_START = (3.464, SHORT_SIDE_MIN, 1.732, SHORT_SIDE_MIN, 1.732)
#: A limit counts as active when the optimum is within this (relative) of it.
ACTIVE_RTOL = 1e-4
#: Certification of each constrained optimum over its continuous box: target gap and box budget
#: (a box budget, not a time budget, so that the report regenerates byte for byte).
CERTIFY_GAP = 0.05
CERTIFY_BOXES = 3000


def constrained_limits():
    """The PoseLimits of the constrained optimum."""
    from ..model.limits import PoseLimits

    return PoseLimits(stroke_ratio=STROKE_RATIO, joint_angle_deg=JOINT_ANGLE_DEG, base_radius_max=BASE_RADIUS_MAX)


def constrained_workspace(size: float) -> Workspace:
    """The report's workspace (platform radius 1) times `size`, sampled at its corners and the neutral pose."""
    unit = np.array([0.0, 0.0, math.sqrt(3.0), 0.0, 0.0])  # platform radius 1
    return replace(report_workspace(unit), samples="corners", verify_grid=EXCHANGE_VERIFY, scale=size)


@dataclass(frozen=True)
class ConstrainedOptimum:
    """One worst_condition_number solve under the limits at one workspace size.

    size: factor on the report's workspace; bounded: a2, b2 >= SHORT_SIDE_MIN (else >= 0);
    start: its label; result: the WorkspaceSolveResult; check: indices of its design on the
    GRID_LEVELS grid of the workspace; grid_violation: the largest violation of the limits there;
    certified: proven bounds over the continuous box (certify.CertifiedBounds), None without
    python-flint or a successful solve.
    """

    size: float
    bounded: bool
    start: str
    result: object
    check: WorkspaceIndices
    grid_violation: float
    certified: object = None

    @property
    def design(self) -> np.ndarray:
        return design_vector(self.result.design)


def constrained_optimum(size: float, start, start_label: str, bounded: bool = True) -> ConstrainedOptimum:
    """Minimise the worst cond(M) over `constrained_workspace(size)` under the limits from `start`
    (5,) by the exchange method, then evaluate the result on the GRID_LEVELS grid."""
    from ..nlp.formulations import total_violation
    from ..nlp.problems import Variable
    from ..nlp.workspace import WorkspaceSolver

    workspace = constrained_workspace(size)
    lower = {name: SHORT_SIDE_MIN if bounded and name in ("a2", "b2") else 0.0 for name in DESIGN_NAMES}
    variables = {name: Variable(lower[name]) for name in DESIGN_NAMES}
    solver = WorkspaceSolver("worst_condition_number", workspace, variables=variables, constraints=constrained_limits())
    result = solver.solve(design_vector(start), start_label)
    check = evaluate_over_poses(design_vector(result.design), grid_offsets(workspace, GRID_LEVELS))
    certified = certify_optimum(design_vector(result.design), workspace) if result.success else None
    violation = total_violation(constrained_limits(), check)
    return ConstrainedOptimum(size, bounded, start_label, result, check, violation, certified)


def certify_optimum(design, workspace: Workspace):
    """Proven bounds over the continuous box of `workspace` (CERTIFY_GAP, CERTIFY_BOXES), None without python-flint."""
    from ..certify import arb as arb_support
    from ..certify import certify_workspace

    if not arb_support.available():
        return None
    return certify_workspace(design, workspace, gap=CERTIFY_GAP, max_boxes=CERTIFY_BOXES)


def constrained_optima() -> list[ConstrainedOptimum]:
    """The bounded optimum at each size of SIZES, each from the previous size's optimum (the first
    from FIRST_START), then the optimum without the short-side bound at size 1 from the bounded one."""
    rows: list[ConstrainedOptimum] = []
    start, label = FIRST_START, "Fig. 4 (a), short sides 0.2"
    for size in SIZES:
        rows.append(constrained_optimum(size, start, label))
        if rows[-1].result.success:
            start, label = rows[-1].design, f"optimum at size {size:g}"
    at_one = next((row for row in rows if row.size == 1.0 and row.result.success), None)
    if at_one is not None:
        rows.append(constrained_optimum(1.0, at_one.design, "bounded optimum at size 1", bounded=False))
    return rows


def active_limits(row: ConstrainedOptimum) -> list[str]:
    """The limits (and short-side bounds) the optimum sits on, measured on the grid."""
    check, design = row.check, row.design
    active = []
    if np.max(check.stroke_ratio) >= STROKE_RATIO * (1 - ACTIVE_RTOL):
        active.append(f"stroke ratio {STROKE_RATIO:g}")
    if check.max_base_angle_deg >= JOINT_ANGLE_DEG[0] * (1 - ACTIVE_RTOL):
        active.append(f"base angle {JOINT_ANGLE_DEG[0]:g} deg")
    if check.max_platform_angle_deg >= JOINT_ANGLE_DEG[1] * (1 - ACTIVE_RTOL):
        active.append(f"platform angle {JOINT_ANGLE_DEG[1]:g} deg")
    if check.base_radius >= BASE_RADIUS_MAX * (1 - ACTIVE_RTOL):
        active.append(f"base radius {BASE_RADIUS_MAX:g}")
    bound = SHORT_SIDE_MIN if row.bounded else 0.0
    for name, value in (("a2", design[1]), ("b2", design[3])):
        if value <= bound + ACTIVE_RTOL * max(bound, 1.0):
            active.append(f"{name} = {bound:g}")
    return active


def collapsed(row: ConstrainedOptimum) -> bool:
    """Whether both short sides are 0: a 3-3 platform, its legs meeting in pairs at the joints."""
    return bool(row.design[1] <= 1e-6 and row.design[3] <= 1e-6)


def full_design_text(design) -> str:
    """A design with 10 significant digits, as `evaluate --design` takes it."""
    return ",".join(f"{n}={v:.10g}" for n, v in zip(DESIGN_NAMES, design_vector(design)))


def render_certified(rows: Sequence[ConstrainedOptimum]) -> list[str]:
    """Markdown lines: each optimum's certified worst cond(M) over its continuous box beside the sampled one."""
    certified = [row for row in rows if row.certified is not None]
    if not certified:
        return []
    lines = [
        "",
        "Certified over the whole continuous box (`stewart_opt.certify`: branch and bound over pose sub-boxes in "
        f"outward-rounded interval arithmetic, target gap {CERTIFY_GAP:.0%}, budget {CERTIFY_BOXES} boxes): the proven "
        "upper bound of cond(M) on every pose of the box, the worst value found at a pose, their gap, the boxes "
        "evaluated and whether the target gap was reached.",
        "",
        "| size | a2, b2 >= | worst cond(M), grid | certified cond(M) <= | worst found | gap | min sigma(M) >= "
        "| boxes | status |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for row in certified:
        c = row.certified
        if c.cond_upper is not None:
            upper = _g(c.cond_upper, 6)
        elif c.status == "singular":
            upper = "null (a singular pose is not excluded)"
        else:
            upper = "null (sigma_min > 0 not proven yet)"
        gap = "n/a" if c.cond_gap is None else f"{100 * c.cond_gap:.2f} %"
        status = {"certified": "gap reached", "budget": "budget reached", "singular": "not certified",
                  "width": "least box width reached", "interrupted": "interrupted"}[c.status]  # fmt: skip
        lines.append(
            f"| {row.size:g} | {SHORT_SIDE_MIN if row.bounded else 0:g} | {_g(row.check.worst_cond_M, 6)} | {upper} | "
            f"{_g(c.cond_lower, 6)} | {gap} | {_g(c.sigma_min_lower, 6)} | {c.boxes} | {status} |"
        )
    return lines


def render_constrained(rows: Sequence[ConstrainedOptimum]) -> list[str]:
    """Markdown lines of the constrained workspace optimum and its change with the workspace size."""
    unit = report_workspace(np.array([0.0, 0.0, math.sqrt(3.0), 0.0, 0.0]))
    half = unit.translation["x"][1]
    sizes = ", ".join(f"{s:g} (+-{s * half:g} R, +-{s * ROTATION_DEG:g} deg)" for s in SIZES)
    lines = [
        "### The workspace optimum under constraints, and how it moves as the workspace grows",
        "",
        "Minimising `worst_condition_number` (the largest cond(M) over the samples) by the exchange method, with",
        f"every leg's stroke ratio <= {STROKE_RATIO:g}, the legs within {JOINT_ANGLE_DEG[0]:g} deg of the base normal "
        f"and {JOINT_ANGLE_DEG[1]:g} deg of the platform normal, the base circumradius <= {BASE_RADIUS_MAX:g} and the "
        f"short sides a2, b2 >= {SHORT_SIDE_MIN:g} (platform radius 1). Samples: the 2^6 corners of the workspace and "
        f"the neutral pose; verify grid: {EXCHANGE_VERIFY} levels per axis. Workspace sizes, as factors on the one "
        f"above: {sizes}. Each size starts from the previous optimum; each result is re-checked on the "
        f"{GRID_LEVELS}-level grid of its workspace (columns from 'on the grid' on).",
        "",
        "| size | a2, b2 >= | start | solver status | success | exchange rounds | worst cond(M), samples | on the grid "
        "| stroke ratio | base angle (deg) | platform angle (deg) | base radius | leg clearance | limit violation "
        "| design |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for row in rows:
        r, c = row.result, row.check
        lines.append(
            f"| {row.size:g} | {SHORT_SIDE_MIN if row.bounded else 0:g} | {row.start} | {r.status} | "
            f"{'yes' if r.success else 'no'} | {r.exchange_rounds} | {_g(r.objective, 8)} | "
            f"{_g(c.worst_cond_M, 8)} | "
            f"{_g(float(np.max(c.stroke_ratio)), 6)} | {_g(c.max_base_angle_deg, 6)} | "
            f"{_g(c.max_platform_angle_deg, 6)} | {_g(c.base_radius, 6)} | {_g(c.min_clearance, 4)} | "
            f"{_g(row.grid_violation, 2)} | {full_design_text(row.design)} |"
        )
    lines += render_certified(rows)
    bounded = [row for row in rows if row.bounded and row.result.success]
    lines.append("")
    for row in rows:
        lines.append(
            f"- size {row.size:g}{'' if row.bounded else ', no short-side bound'}: active limits "
            + (", ".join(active_limits(row)) or "none")
            + "."
        )
    if len(bounded) >= 2:
        first, last = bounded[0], bounded[-1]
        lines += [
            "",
            f"As the workspace grows from size {first.size:g} to {last.size:g} the worst cond(M) on the grid goes "
            f"from {_g(first.check.worst_cond_M, 5)} to {_g(last.check.worst_cond_M, 5)}, zp from "
            f"{_g(first.design[4], 4)} to {_g(last.design[4], 4)}, the base radius from "
            f"{_g(first.check.base_radius, 4)} to {_g(last.check.base_radius, 4)}, a1 from {_g(first.design[0], 4)} "
            f"to {_g(last.design[0], 4)} and b1 "
            f"from {_g(first.design[2], 4)} to {_g(last.design[2], 4)}.",
        ]
    free = next((row for row in rows if not row.bounded), None)
    reference_row = next((row for row in bounded if row.size == 1.0), None)
    if free is not None and reference_row is not None:
        shape = (
            "both short sides go to 0: the joint pairs merge into a 3-3 platform whose legs meet at the joints "
            f"(leg clearance {_g(free.check.min_clearance, 3)})"
            if collapsed(free)
            else f"the short sides end at a2 = {_g(free.design[1], 4)}, b2 = {_g(free.design[3], 4)}"
        )
        lines.append(
            f"Without the short-side bound (size 1) {shape}, at a worst cond(M) of {_g(free.check.worst_cond_M, 5)} "
            f"against {_g(reference_row.check.worst_cond_M, 5)} with it"
            + (": the bound is what keeps the joints of a pair apart." if collapsed(free) else ".")
        )
    lines.append("")
    return lines
