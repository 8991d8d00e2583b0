"""Problem builder over a workspace: one NLP per workspace cost, at explicit sets of poses.

Builds, never solves. x = [free design variables; cost slacks; constraint slacks],
p = [values of all five design variables (only the fixed ones are read); gauge value; pose offsets],
g = [cost rows; constraint rows; gauge row (= 0)]. Poses are offsets (N, 6) from the neutral
pose [0, 0, zp, 0, 0, 0]: [dx, dy, dz] in the design's unit, [roll, pitch, yaw] in radians.

Lengths are divided by the reference length as in the neutral-pose NLPs (problem.py). The
offsets are not scale free: with a workspace in the design's unit, the gauge fixes how large
the design is against it, and the translations are divided by the same reference length.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from functools import lru_cache

import casadi as ca
import numpy as np

from ...model.design import DESIGN_NAMES, hexagon_radius_squared
from ...model.functions import semi_regular_model
from ...model.geometry import hexagon_radius_expr
from ...model.symmetry import block_parts, spectral_blocks, twist_blocks
from ...model.three_points import ThreePoints
from ..costs.neutral_costs import POSITIVE_FLOOR, SymbolicBlock
from ..costs.registry import declared
from ..costs.workspace_costs import WorkspaceCost, get_workspace_cost
from ..formulations.extreme_rows import ExtremeRows
from ..formulations.pose_constraints import WorkspaceLimits, constraint_rows
from ..formulations.pose_rows import mx_constraint_rows
from ..formulations.singular_vectors import mean_over_matrices
from .problem import JACOBIANS, DesignProblem, Gauge, Variable, design_expression, reference_length, resolve_variables

#: NLP forms of a worst-case cost: "rows", the design, one epigraph variable and a row per pose on
#: the extreme singular values (extreme_rows.py); "slack", eigenvalue bounds per pose written as
#: slack factors (workspace_costs.py, psd.py), the fallback. The eigenpairs as NLP variables
#: ("eigen") were removed: no default path reached them (docs/formulation.md, "Fallbacks: measured").
FORMS = ("rows", "slack")
#: Former forms, refused with the reason.
REMOVED_FORMS = {"eigen": "the eigenpair form was removed (docs/formulation.md, 'Fallbacks: measured')"}

#: Offsets below this (length or radian) count as zero when deciding whether a pose keeps the
#: three-fold symmetry (pure z and yaw offsets do).
_SYMMETRY_ATOL = 1e-15


def check_form(form: str) -> None:
    """ValueError naming the valid forms (and why a removed one is gone) unless `form` is one of FORMS."""
    if form not in FORMS:
        removed = f": {REMOVED_FORMS[form]}" if form in REMOVED_FORMS else ""
        raise ValueError(f"unknown form '{form}'{removed}; valid: {', '.join(FORMS)}")


def symmetric_offset(offset) -> bool:
    """Whether the 120 deg turn about z maps the manipulator at this offset onto itself:
    no x, y, roll or pitch offset."""
    offset = np.asarray(offset, dtype=float)
    return bool(np.all(np.abs(offset[[0, 1, 3, 4]]) <= _SYMMETRY_ATOL))


def scaled_offsets(offsets: np.ndarray, scale: float) -> np.ndarray:
    """Offsets (N, 6) in the NLP's unit: translations divided by the reference length `scale`."""
    offsets = np.array(offsets, dtype=float).reshape(-1, 6)
    offsets[:, :3] /= scale
    return offsets


def _pose_blocks(matrix: ca.Function, design, offset, three_points, jacobian, symmetric: bool):
    """The blocks (re, im, multiplicity) of X = M^T M (or J^T J) at one offset (6,) (numbers or SX),
    as SX of `design`, with `matrix` from pose_matrix; `symmetric` uses the three-fold symmetric
    blocks (only for a pose that keeps it)."""
    at_pose = matrix(design, offset)
    if not symmetric:
        return [SymbolicBlock(at_pose.T @ at_pose, None, 1)]
    blocks = twist_blocks() if jacobian == "J" else spectral_blocks(three_points)
    return [SymbolicBlock(*block_parts(at_pose, block), block.multiplicity) for block in blocks]


@dataclass(frozen=True)
class WorkspaceProblem:
    """One NLP of a workspace cost at given poses, with bounds and names; solve with workspace.WorkspaceSolver."""

    cost: WorkspaceCost
    nlp: dict
    lbx: np.ndarray
    ubx: np.ndarray
    lbg: np.ndarray
    ubg: np.ndarray
    p: np.ndarray
    x_names: list[str]
    free: list[str]
    variables: dict[str, Variable]
    gauge: Gauge
    three_points: ThreePoints
    jacobian: str
    length: float | None
    scale: float
    #: offsets (N, 6) in the user's unit where the cost is imposed (the first `fixed_poses` built
    #: into the NLP, the others its parameters), and where the constraints are (parameters)
    offsets: np.ndarray
    constraint_offsets: np.ndarray
    fixed_poses: int
    limits: WorkspaceLimits
    #: (scaled free values, scaled design (5,)) -> per-pose blocks (re, then im for complex blocks)
    block_function: ca.Function = field(repr=False)
    block_structure: tuple[tuple[bool, ...], ...] = ()
    cost_initial: object = field(default=None, repr=False)
    constraint_initial: object = field(default=None, repr=False)
    #: "rows" or "slack" for a worst-case cost (FORMS); "direct" for a mean
    form: str = "slack"
    #: the rows form's ExtremeRows (numeric rows at a design), else None
    extreme_rows: ExtremeRows | None = field(default=None, repr=False)

    def cost_offsets(self) -> np.ndarray:
        """The cost poses' offsets (6 N,) in the NLP's unit, as the NLP sees them (fixed, then slots)."""
        slots = self.p[6 : 6 + 6 * (len(self.offsets) - self.fixed_poses)]
        return np.concatenate([scaled_offsets(self.offsets[: self.fixed_poses], self.scale).ravel(), slots])

    @property
    def n_design(self) -> int:
        return len(self.free)

    def full_design(self, x: np.ndarray) -> np.ndarray:
        """All five design values (5,) in the user's unit from an NLP point x (fixed ones exact)."""
        return DesignProblem.full_design(self, x)

    def gauged_start(self, start) -> np.ndarray:
        """A full design start (5,) with the fixed values set, scaled into the gauge and clipped."""
        return DesignProblem.gauged_start(self, start)

    def numeric_blocks(self, design: np.ndarray) -> list[list[np.ndarray]]:
        """Per pose, the blocks of X at `design` (5,) in the user's unit (real or complex arrays)."""
        scaled = np.asarray(design, dtype=float) / self.scale
        free = scaled[[DESIGN_NAMES.index(n) for n in self.free]]
        parts = iter(self.block_function.call([free, scaled, self.p[6:]]))
        return [
            [np.array(next(parts)) if real else np.array(next(parts)) + 1j * np.array(next(parts)) for real in pose]
            for pose in self.block_structure
        ]

    def initial_point(self, design: np.ndarray) -> np.ndarray:
        """NLP start x0 at a full design (5,, user unit): scaled free values, cost slacks, constraint slacks."""
        free_index = [DESIGN_NAMES.index(n) for n in self.free]
        scaled = np.asarray(design, dtype=float) / self.scale
        if self.extreme_rows is not None:
            cost_start = self.cost_initial(self.extreme_rows.values(scaled, self.cost_offsets()))
        else:
            cost_start = self.cost_initial(self.numeric_blocks(design))
        return np.concatenate(
            [
                scaled[free_index],
                cost_start,
                self.constraint_initial(scaled, scaled_offsets(self.constraint_offsets, self.scale)),
            ]
        )

    def at_poses(self, offsets, constraint_offsets) -> WorkspaceProblem:
        """The same NLP at other poses of the same counts (the fixed ones unchanged): new p."""
        offsets = np.array(offsets, dtype=float).reshape(-1, 6)
        constraint_offsets = np.array(constraint_offsets, dtype=float).reshape(-1, 6)
        if offsets.shape != self.offsets.shape or constraint_offsets.shape != self.constraint_offsets.shape:
            raise ValueError("at_poses keeps the numbers of poses; build a new problem for others")
        if not np.array_equal(offsets[: self.fixed_poses], self.offsets[: self.fixed_poses]):
            raise ValueError("at_poses cannot move the poses built into the NLP")
        p = _parameters(self.p[:6], offsets[self.fixed_poses :], constraint_offsets, self.scale)
        return replace(self, offsets=offsets, constraint_offsets=constraint_offsets, p=p)


@lru_cache(maxsize=32)
def pose_matrix(three_points, jacobian, length) -> ca.Function:
    """Function(design (5), offset (6)) -> M (9, 9) or J (6, 6), scaled design and offset.

    One Function per (three points, jacobian, length) and process, so that what is cached by the
    Function (extreme_rows.matrix_derivatives: 0.09 s to build each time) is built once for all
    the NLP sizes and sweep points that share it."""
    design, offset = ca.SX.sym("design", 5), ca.SX.sym("offset", 6)
    model = semi_regular_model(three_points)
    pose = offset + ca.vertcat(0, 0, design[4], 0, 0, 0)
    if jacobian == "J":
        length = hexagon_radius_expr(design[2], design[3]) if length is None else length
        matrix = model(design=design, pose=pose, length=length)["J"]
    else:
        matrix = model(design=design, pose=pose, length=1.0)["M"]
    return ca.Function("pose_matrix", [design, offset], [matrix])


def _direct_nlp(cost, matrix: ca.Function, x_design, design, rows, g_rows, p, scaled_offsets, order=2) -> dict:
    """The MX NLP of a cost written on the extreme singular values of `matrix` at the poses
    (N, 6), built in: x = [free design; constraint slacks], g = g_rows (SX)."""
    inner = ca.Function("design_and_rows", [x_design, rows.slack, p], [design, g_rows])
    x_mx, slack_mx = ca.MX.sym("x", x_design.numel()), ca.MX.sym("slack", rows.slack.numel())
    p_mx = ca.MX.sym("p", p.numel())
    design_mx, g_mx = inner(x_mx, slack_mx, p_mx)
    mean = mean_over_matrices(cost.direct, matrix, scaled_offsets, design_mx, order)
    objective = mean if cost.sense == "minimise" else -mean
    return {"x": ca.vertcat(x_mx, slack_mx), "f": objective, "g": g_mx, "p": p_mx}


def _rows_nlp(
    cost, matrix: ca.Function, x_design, design, rows, gauge_rows, p, fixed_offsets, slots, pose_rows, order=2
):
    """The MX NLP of a worst-case cost in the rows form: x = [free design; epigraph e; constraint
    slacks], g = [e - r_k >= 0 (minimised) or r_k - e >= 0 (maximised) per cost pose; constraint
    rows; gauge rows], f = e or -e (log e or -log e for rows without logs, e > 0); and the
    ExtremeRows giving r_k. pose_rows: (limits, constraint offsets (SX 6 x C), scale) to write
    the constraints on compiled per-pose geometry (pose_rows.py), or None to keep the SX `rows`."""
    count = len(fixed_offsets) + slots.shape[1]
    offsets = ca.vertcat(ca.DM(np.asarray(fixed_offsets, dtype=float).ravel()), ca.vec(slots))
    x_mx = ca.MX.sym("x", x_design.numel())
    epigraph, p_mx = ca.MX.sym("epigraph"), ca.MX.sym("p", p.numel())
    if pose_rows is None:
        inner = ca.Function(
            "design_and_rows", [x_design, rows.slack, p], [design, offsets, ca.vertcat(rows.g, *gauge_rows)]
        )
        slack_mx = ca.MX.sym("slack", rows.slack.numel())
        design_mx, offsets_mx, g_mx = inner(x_mx, slack_mx, p_mx)
    else:
        limits, constraint_symbols, scale = pose_rows
        inner = ca.Function(
            "design_and_offsets", [x_design, p], [design, offsets, ca.vec(constraint_symbols), ca.vertcat(*gauge_rows)]
        )
        design_mx, offsets_mx, constraint_mx, gauge_mx = inner(x_mx, p_mx)
        geometry = mx_constraint_rows(
            limits, design_mx, constraint_mx, constraint_symbols.shape[1], scale, f"{cost.name}_geometry_{count}", order
        )
        # the same rows, bounds and slacks as the SX ones (their bounds and start values serve both)
        assert np.array_equal(geometry.lbg, rows.lbg) and np.array_equal(geometry.ubg, rows.ubg)
        assert geometry.slack.numel() == rows.slack.numel()
        slack_mx, g_mx = geometry.slack, ca.vertcat(geometry.g, gauge_mx)
    extreme = ExtremeRows(matrix, count, cost.rows, f"{cost.name}_rows_{count}", order)
    _alive.append(extreme)
    values = extreme(design_mx, offsets_mx)
    minimised = cost.sense == "minimise"
    cost_rows = epigraph - values if minimised else values - epigraph
    nlp = {
        "x": ca.vertcat(x_mx, epigraph, slack_mx),
        "f": (1 if minimised else -1) * (epigraph if cost.rows[2] else ca.log(epigraph)),
        "g": ca.vertcat(cost_rows, g_mx),
        "p": p_mx,
    }
    return nlp, extreme


#: ExtremeRows of built NLPs, kept alive with the process (CasADi holds only references to Callbacks).
_alive: list = []


def _parameters(head, slot_offsets, constraint_offsets, scale) -> np.ndarray:
    """p = [design values (5); gauge; slot offsets (6 per pose); constraint offsets (6 per pose)], scaled."""
    return np.concatenate(
        [head, scaled_offsets(slot_offsets, scale).ravel(), scaled_offsets(constraint_offsets, scale).ravel()]
    )


def build_workspace_problem(
    cost_name: str,
    offsets,
    variables: dict[str, Variable] | None = None,
    three_points: ThreePoints = ThreePoints(),
    gauge: Gauge = Gauge(),
    constraints=None,
    jacobian: str = "M",
    length: float | None = None,
    constraint_offsets=None,
    fixed_poses: int | None = None,
    form: str = "rows",
    derivative_order: int = 2,
) -> WorkspaceProblem:
    """The NLP of a workspace cost over the free variables, imposed at `offsets` (N, 6).

    constraints: WorkspaceLimits, PoseLimits or any object with its attribute names (None: none),
    imposed at `constraint_offsets` (default: `offsets`). jacobian "M" or "J" (J with the
    characteristic length `length`, default the platform circumradius). The first `fixed_poses`
    offsets (default all) are built into the NLP, poses on the symmetry axis with X's symmetric
    blocks; the others and the constraint offsets are parameters (`at_poses` moves them without
    a rebuild). form (FORMS): how a worst-case cost is written, ignored for a mean.
    derivative_order: 2 for a solver that asks for Hessians (IPOPT's exact one), 1 for one that
    never does (SLSQP): the rows and the mean then skip the second derivatives. ValueError on
    bad input.
    """
    cost = get_workspace_cost(cost_name)
    kind = declared(cost_name).kind
    check_form(form)
    if jacobian not in JACOBIANS:
        raise ValueError(f"unknown jacobian '{jacobian}'; valid: {', '.join(JACOBIANS)}")
    offsets = np.array(offsets, dtype=float).reshape(-1, 6)
    if len(offsets) == 0 or not np.all(np.isfinite(offsets)):
        raise ValueError(f"offsets must be a finite array (N, 6) with N >= 1, got shape {offsets.shape}")
    constraint_offsets = offsets if constraint_offsets is None else np.array(constraint_offsets, dtype=float)
    constraint_offsets = constraint_offsets.reshape(-1, 6)
    limits = WorkspaceLimits.of(constraints)
    variables, free = resolve_variables(variables, gauge)

    scale = reference_length(variables, free, gauge)
    scaled_length = None if length is None else length / scale
    p_design = ca.SX.sym("design_values", 5)
    p_gauge = ca.SX.sym("gauge_value")
    design, x_design = design_expression(free, p_design)
    fixed_poses = len(offsets) if fixed_poses is None else int(fixed_poses)
    if not 0 <= fixed_poses <= len(offsets):
        raise ValueError(f"fixed_poses must be in 0..{len(offsets)}, got {fixed_poses}")
    slot_symbols = ca.SX.sym("pose_offsets", 6, len(offsets) - fixed_poses)
    constraint_symbols = ca.SX.sym("constraint_offsets", 6, len(constraint_offsets))
    rows = constraint_rows(limits, design, constraint_symbols, scale)
    p_offsets = ca.vertcat(ca.vec(slot_symbols), ca.vec(constraint_symbols))
    gauge_rows = []
    if gauge.kind != "none":
        long, short = (design[2], design[3]) if gauge.kind == "platform_radius" else (design[0], design[1])
        gauge_rows.append(hexagon_radius_squared(long, short) - p_gauge**2)
    p = ca.vertcat(p_design, p_gauge, p_offsets)
    scaled_fixed = scaled_offsets(offsets[:fixed_poses], scale)
    matrix = pose_matrix(three_points, jacobian, scaled_length)
    extreme = None
    if kind == "worst_case_extremes" and form == "rows":
        # leg clearance and the physical limits have no compiled per-pose form: they stay SX rows
        compiled_rows = not limits.pose.leg_clearance and limits.physics is None
        pose_rows = (limits.pose, constraint_symbols, scale) if compiled_rows else None
        nlp, extreme = _rows_nlp(
            cost, matrix, x_design, design, rows, gauge_rows, p, scaled_fixed, slot_symbols, pose_rows, derivative_order
        )
        minimised = cost.sense == "minimise"
        cost_slack = ca.SX(1, 1)
        # log cond^2 >= 0; an eigenvalue bound stays positive, as in the slack form
        cost_lower = np.array([0.0 if minimised and cost.rows[2] else -np.inf if cost.rows[2] else POSITIVE_FLOOR])
        cost_upper = np.array([np.inf])
        cost_lbg, cost_ubg = np.zeros(len(offsets)), np.full(len(offsets), np.inf)

        def cost_initial(values):
            # the epigraph at the worst row (nan where a pose is singular: no start there)
            if not np.all(np.isfinite(values)) or (not cost.rows[2] and np.min(values) <= POSITIVE_FLOOR):
                return np.array([np.nan])
            return np.array([np.max(values) if minimised else np.min(values)])

        block_outputs, structure = [], []
    elif kind != "mean_over_poses":
        if kind == "physical_blocks":
            # a cost on the physical indices (physics_costs.py): its own blocks per pose
            if limits.physics is None:
                raise ValueError(f"{cost.name} needs physics (constraints=WorkspaceLimits(physics=Physics(...)))")
            physics = limits.physics
            pose_blocks = [cost.pose_blocks(physics, design, ca.DM(o), scale) for o in scaled_fixed] + [
                cost.pose_blocks(physics, design, slot_symbols[:, k], scale) for k in range(slot_symbols.shape[1])
            ]
        else:
            pose_blocks = [
                _pose_blocks(matrix, design, ca.DM(o), three_points, jacobian, symmetric_offset(o))
                for o in scaled_fixed
            ] + [
                _pose_blocks(matrix, design, slot_symbols[:, k], three_points, jacobian, False)
                for k in range(slot_symbols.shape[1])
            ]
        formulation = cost.formulate(pose_blocks)
        cost_slack, cost_lower, cost_upper = formulation.slack, formulation.slack_lower, formulation.slack_upper
        cost_lbg, cost_ubg, cost_initial = formulation.lbg, formulation.ubg, formulation.initial_slack
        g = ca.vertcat(formulation.constraints, rows.g, *gauge_rows)
        nlp = {
            "x": ca.vertcat(x_design, cost_slack, rows.slack),
            "f": ca.cse(formulation.objective),
            "g": ca.cse(g),
            "p": p,
        }
        # the same SX graph evaluated numerically gives the slacks' start values
        block_outputs, structure = [], []
        for blocks in pose_blocks:
            structure.append(tuple(block.real for block in blocks))
            for block in blocks:
                block_outputs += [block.re] if block.im is None else [block.re, block.im]
    else:
        if slot_symbols.shape[1]:
            raise ValueError(f"{cost.name} needs all its poses built into the NLP (fixed_poses = N)")
        cost_slack, cost_lower, cost_upper = ca.SX(0, 1), np.zeros(0), np.zeros(0)
        cost_lbg, cost_ubg = np.zeros(0), np.zeros(0)

        def cost_initial(numeric):
            return np.zeros(0)

        g_rows = ca.vertcat(rows.g, *gauge_rows)
        nlp = _direct_nlp(cost, matrix, x_design, design, rows, g_rows, p, scaled_fixed, derivative_order)
        block_outputs, structure = [], []
    block_function = ca.Function("X_blocks_over_poses", [x_design, p_design, p_offsets], block_outputs)
    n_gauge = len(gauge_rows)

    lbx = np.concatenate([[variables[n].lower / scale for n in free], cost_lower, rows.slack_lower])
    ubx = np.concatenate([[variables[n].upper / scale for n in free], cost_upper, rows.slack_upper])
    fixed_values = [variables[n].lower / scale if variables[n].fixed else 0.0 for n in DESIGN_NAMES]
    n_slack = cost_slack.numel() + rows.slack.numel()
    return WorkspaceProblem(
        cost=cost,
        nlp=nlp,
        lbx=lbx,
        ubx=ubx,
        lbg=np.concatenate([cost_lbg, rows.lbg, np.zeros(n_gauge)]),
        ubg=np.concatenate([cost_ubg, rows.ubg, np.zeros(n_gauge)]),
        p=_parameters(np.array(fixed_values + [gauge.value / scale]), offsets[fixed_poses:], constraint_offsets, scale),
        x_names=free + [f"slack{i}" for i in range(n_slack)],
        free=free,
        variables=variables,
        gauge=gauge,
        three_points=three_points,
        jacobian=jacobian,
        length=length,
        scale=scale,
        offsets=offsets,
        constraint_offsets=constraint_offsets,
        fixed_poses=fixed_poses,
        limits=limits,
        block_function=block_function,
        block_structure=tuple(structure),
        cost_initial=cost_initial,
        constraint_initial=rows.initial,
        form={"mean_over_poses": "direct", "physical_blocks": "slack"}.get(kind, form),
        extreme_rows=extreme,
    )
