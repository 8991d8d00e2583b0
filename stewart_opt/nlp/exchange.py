"""Workspace solves by the exchange method: solve on a set of poses, verify on a grid, add the
poses where the design is worse, solve again from the last design.

A sampled workspace is not the workspace: after every solve the design is evaluated by SVD
over the samples and the verify grid (model.workspace_indices.evaluate_over_poses); poses
where the cost is worse than the NLP's value, or a constraint is violated, by more than
EXCHANGE_RTOL (relative) enter the NLP for the next round. The NLP keeps only the poses that
matter: a worst-case cost starts from the samples worst at the start design, and each round
adds a few poses, so the NLPs stay small and, having the same sizes across starts, are built
once per process. `WorkspaceSolver.solve` never raises on non-convergence.
"""

from __future__ import annotations

import math
import threading
import time
from dataclasses import dataclass, field, replace

import casadi as ca
import numpy as np

from ..model.arguments import checked_length, checked_three_points
from ..model.design import DESIGN_NAMES, design_dict, hexagon_radius
from ..model.functions import semi_regular_model
from ..model.indices import SINGULAR_RTOL, evaluate_design
from ..model.json_numbers import strict
from ..model.three_points import ThreePoints
from ..model.workspace import offset_record, sample_offsets, verify_offsets
from ..model.workspace_indices import BLOCK, WorkspaceIndices, evaluate_over_poses
from ..model.workspace_physics import physics_over_poses
from .active.active_rows import ALL_ACTIVE_COSTS, ActiveRowsSolver, Limits
from .active.elastic import INFEASIBLE, LIMITS, ElasticPhase
from .active.physics_arrays import PhysicsArrays
from .costs.workspace_costs import get_workspace_cost
from .formulations.physics_constraints import PhysicalLimits, physical_violations
from .formulations.pose_constraints import PoseLimits, violations
from .formulations.pose_sets import contains, members, unique_rows
from .problems.problem import Gauge, Variable, checked_gauge
from .problems.workspace_problem import (
    WorkspaceProblem,
    build_workspace_problem,
    check_form,
    pose_matrix,
    scaled_offsets,
)
from .solvers.ipopt_options import DEFAULT_IPOPT, QUIET_IPOPT
from .solvers.multistart_memory import SolveResults, solve_many
from .solvers.slsqp import SlsqpSolver
from .solvers.solve import (
    CONVERGED_STATUSES,
    EVALUATIONS,
    MISMATCH_RTOL,
    SolveResult,
    check_start,
    failure_reason,
)

#: A pose is worse than the NLP's poses when its cost or violation exceeds them by this (relative).
EXCHANGE_RTOL = 1e-6
#: Largest verified constraint violation of a successful result.
VIOLATION_TOL = 1e-6
#: Re-solves after the first solve, at most.
MAX_ROUNDS = 6
#: Poses of a worst-case cost in the first round: the samples worst at the start design (and
#: after each round its INITIAL_POSES + POSES_PER_ROUND * rounds worst poses).
INITIAL_POSES = 8
#: Poses of the pose constraints in the first round: the samples nearest to violating them (or
#: violating them most) at the start design; the set only grows.
INITIAL_CONSTRAINT_POSES = 12
#: Poses added to the cost set and to the constraint set in each round.
POSES_PER_ROUND = 4
#: How IPOPT solves a worst-case cost, in order, until a result is verified: the rows form with
#: its exact Hessian (the fewest iterations), then the slack-factor form (workspace_problem.FORMS;
#: where the rows form's exact Hessian wanders into near-singular designs, the slack form reaches
#: the optimum). A mean cost has the one direct form. The rows form with a limited-memory Hessian,
#: once between them, never gave a verified result the slack form did not give too
#: (docs/formulation.md, "Fallbacks: measured").
ATTEMPTS = (("rows", "exact"), ("slack", "exact"))
#: The solvers of a workspace NLP: "slsqp" tries SLSQP first, on the active rows (active_rows.py)
#: where the problem has them, else on the chosen form through CasADi (slsqp.py), then IPOPT's
#: ATTEMPTS; "ipopt" only the latter. Costs on the physical indices have the active rows and,
#: as fallback, IPOPT on the slack form (hundreds of factor variables, where SLSQP's dense steps
#: do not pay).
SOLVERS = ("ipopt", "slsqp")
DEFAULT_SOLVER = "slsqp"
#: Iterations per round of every attempt but the last, at most: a start that needs more goes to
#: the next attempt sooner (on the front benchmark's stroke bound 1.1 the rows form with the
#: exact Hessian ran 2 x 1000 iterations, 27 s, before failing)
EARLY_MAX_ITER = 300
#: IPOPT statuses that end the attempts: the constraints have no feasible point near the start,
#: which the other forms do not change (all three forms ended so at that bound)
FINAL_STATUSES = ("Infeasible_Problem_Detected", INFEASIBLE)
#: With leg-force or frequency limits, each start is first solved without them (every other
#: limit kept, a cheap NLP), then with them from that optimum when it violates them by at most
#: RELAXED_VIOLATION (relative) on the samples, else from the start; from the start too if the
#: warm solve fails. Far from the optimum the limits' rows (bilinear force rows, slack Cholesky
#: factors) make IPOPT regularise heavily (docs/datasheet-design.md has the measured times).
RELAXED_FIRST = True
#: A relaxed optimum further from the limits than this is a worse start than the start itself
#: (worst_leg_force without the frequency limit ends 15 % below it: 2.0-7.5 s from there, 0.8-2.6 s
#: from the starts, on configs/datasheet_demo.yaml); cond(M) and the lowest frequency end within 3.3 %.
RELAXED_VIOLATION = 0.05


def attempts_for(
    cost_name: str, form: str = "rows", solver: str = DEFAULT_SOLVER, active: bool = True, clearance: bool = False
) -> tuple[tuple[str, str], ...]:
    """The (form, solver or Hessian) attempts of a workspace cost, in the order they are tried;
    active: whether the problem has the active-rows form (active_rows.py: the costs of
    ALL_ACTIVE_COSTS), SLSQP's first attempt where it does; clearance: a leg clearance, which
    the active rows verify but do not impose (SLSQP on the form, where it is a row, comes next)."""
    cost = get_workspace_cost(cost_name)
    if not cost.worst_case:
        attempts = (("direct", "exact"),)
    elif cost.rows is None:
        attempts = (("slack", "exact"),)  # IPOPT on a cost on the physical indices: the slack form only
    else:
        # the chosen form first, then the fallbacks of ATTEMPTS
        attempts = ((form, "exact"),) + tuple(a for a in ATTEMPTS if a != (form, "exact"))
    # the active rows replace the default forms ("rows", "direct"; a physical cost's "slack"), not
    # a form the caller chose by name ("slack" of a kinematic cost)
    chosen = attempts[0][0] in ("rows", "direct") or cost.rows is None
    if solver == "slsqp" and active and cost_name in ALL_ACTIVE_COSTS and chosen:
        first = (("active", "slsqp"),)
        if clearance and attempts[0][0] in ("rows", "direct"):
            first += ((attempts[0][0], "slsqp"),)
        attempts = first + attempts
    elif solver == "slsqp" and attempts[0][0] in ("rows", "direct"):
        # SLSQP on the first form; IPOPT's attempts stay as the fallbacks
        attempts = ((attempts[0][0], "slsqp"),) + attempts
    return attempts


def workspace_failure(
    status: str, message: str, fun, nlp_value, mismatch: bool, violation: float, verified_by: str = "the SVD value",
    singular: str | None = None,
) -> str | None:  # fmt: skip
    """Why an exchange-method solve is not a verified success, or None when it is one: the
    neutral solve's reasons (solve.failure_reason; a singular pose makes cond(M) infinite), a
    design singular at a verified pose (singular: where, or None), which a cost finite there
    (the conditioning index, sigma_min, a frequency) would otherwise count as an optimum, then a
    constraint violated on the samples or the verify grid."""
    if status == "Invalid_Start":
        return f"the NLP cannot start here: {message or 'no reason given'}"
    if singular is not None and status in CONVERGED_STATUSES:
        return f"singular design: {singular}"
    reason = failure_reason(status, fun, nlp_value, mismatch, verified_by=verified_by)
    if reason is None and not violation <= VIOLATION_TOL:
        return f"a constraint is violated by {violation:.3g} (relative) on the samples or the verify grid"
    return reason


def _singular_at(indices) -> str | None:
    """Where M is singular among the verified poses (WorkspaceIndices: cond inf), or None."""
    rows = np.flatnonzero(~np.isfinite(indices.cond_M))
    if not len(rows):
        return None
    pose = ", ".join(f"{name} {value:.6g}" for name, value in offset_record(indices.offsets_rad[rows[0]]).items())
    return f"M is singular at {len(rows)} of the {len(indices.cond_M)} verified poses, first at ({pose})"


@dataclass(frozen=True)
class WorkspaceSolveResult(SolveResult):
    """One exchange-method solve of a workspace cost from one start.

    fun / objective: the cost over the samples and the poses added by the exchange, by SVD;
    verified_objective: over the samples and the verify grid; constraint_violation: largest
    relative violation over samples and verify grid (0 when feasible); wall_time_s: every
    solve round and the pool checks that added poses; verify_time_s: the verification of every
    attempt, with the exchange's last pool check (the one that found no worse pose).
    """

    verified_objective: float | None = None
    worst_pose: dict[str, float] = field(default_factory=dict)
    exchange_rounds: int = 0
    constraint_violation: float | None = None
    verify_time_s: float = 0.0
    workspace: dict = field(default_factory=dict)
    exchange_poses: list[dict[str, float]] = field(default_factory=list)
    round_statuses: list[str] = field(default_factory=list)

    def __str__(self) -> str:
        return (
            f"{super().__str__()}; verified {self.verified_objective}, violation {self.constraint_violation}, "
            f"{self.exchange_rounds} exchange rounds"
        )

    def to_json(self) -> dict:
        """The results.json record: every key of SolveResult.to_json(), then the workspace keys."""
        return strict(
            super().to_json()
            | {
                "verified_objective": self.verified_objective,
                "worst_pose": self.worst_pose,
                "exchange_rounds": self.exchange_rounds,
                "constraint_violation": self.constraint_violation,
                "verify_time_s": self.verify_time_s,
                "workspace": self.workspace,
                "exchange_poses": self.exchange_poses,
                "round_statuses": self.round_statuses,
            }
        )


def pose_values(design, offsets, three_points: ThreePoints, jacobian: str, length: float | None):
    """(cond (N,), sigma_min (N,)) of M (or J) by SVD at offsets (N, 6); cond inf where singular.

    J uses the characteristic length `length`, default the platform circumradius.
    """
    design = np.asarray(design, dtype=float)
    if jacobian == "M":
        indices = evaluate_over_poses(design, offsets, three_points)
        return indices.cond_M, indices.min_sigma_M
    if length is None:
        length = hexagon_radius(design[2], design[3])
    poses = np.asarray(offsets, dtype=float) + np.array([0, 0, design[4], 0, 0, 0])
    sigma = np.zeros((len(poses), 6))
    # block by block, as evaluate_over_poses: memory bounded whatever the number of poses
    for start in range(0, len(poses), BLOCK):
        block = poses[start : start + BLOCK]
        out = semi_regular_model(three_points).map(len(block))(design=design, pose=block.T, length=length)
        matrices = np.array(out["J"]).reshape(6, len(block), 6).transpose(1, 0, 2)
        finite = np.all(np.isfinite(matrices), axis=(1, 2))
        sigma[start : start + len(block)][finite] = np.linalg.svd(matrices[finite], compute_uv=False)
    with np.errstate(divide="ignore", invalid="ignore"):
        cond = np.where(sigma[:, -1] > SINGULAR_RTOL * sigma[:, 0], sigma[:, 0] / sigma[:, -1], math.inf)
    return cond, sigma[:, -1]


#: A limit on a physical cost's own index, by cost: the limit is a level set of the cost
#: (worst_leg_force <= F at every pose is max |f_i| <= F), so the NLP leaves its rows out (the
#: optimum without them meets it, or no design near the start does) and only the verification
#: checks it; the cost's exchange adds any pose that breaks it (its force is above the NLP's value).
OWN_LIMITS = {"worst_leg_force": "leg_force_max_N", "lowest_natural_frequency": "natural_frequency_min_hz"}


def _without_own_limit(limits: PoseLimits, cost_name: str) -> PoseLimits:
    """The limits the NLP imposes as rows: `limits` less the cost's own limit (OWN_LIMITS)."""
    physical, own = limits.physical, OWN_LIMITS.get(cost_name)
    if physical is None or own is None or getattr(physical, own) is None:
        return limits
    return replace(limits, physical=replace(physical, **{own: None}))


class WorkspaceSolver:
    """A workspace cost solved by the exchange method (SLSQP first, then IPOPT's attempts, or
    IPOPT alone: `solver`, one of SOLVERS), for one cost; reuse it for every start.

    samples (N, 6) and verify (n, 6) are offsets; by default those of `workspace`
    (model.workspace.sample_offsets / verify_offsets). constraints: PoseLimits or any object
    with its attribute names. form: the NLP form a worst-case cost tries first (FORMS; the
    others of ATTEMPTS follow).
    One WorkspaceSolver may be shared by threads: its solves then run one at a time (a lock, as
    `Solver`); give each thread its own for solves in parallel.
    """

    def __init__(
        self,
        cost_name: str,
        workspace=None,
        variables: dict[str, Variable] | None = None,
        three_points: ThreePoints = ThreePoints(),
        gauge: Gauge = Gauge(),
        constraints=None,
        jacobian: str = "M",
        length: float | None = None,
        ipopt_options: dict | None = None,
        samples=None,
        verify=None,
        max_rounds: int = MAX_ROUNDS,
        form: str = "rows",
        solver: str = DEFAULT_SOLVER,
    ):
        three_points, gauge = checked_three_points(three_points), checked_gauge(gauge)
        length = checked_length(length)
        self.cost = get_workspace_cost(cost_name)
        self._solver_name = solver
        check_form(form)
        if solver not in SOLVERS:
            raise ValueError(f"unknown workspace solver '{solver}'; valid: {', '.join(SOLVERS)}")
        if samples is None and workspace is None:
            raise ValueError("a workspace solve needs a workspace or explicit sample offsets")
        self.samples = np.asarray(sample_offsets(workspace) if samples is None else samples, dtype=float).reshape(-1, 6)
        if verify is None:
            verify = verify_offsets(workspace) if workspace is not None else np.zeros((0, 6))
        self.verify = np.asarray(verify, dtype=float).reshape(-1, 6)
        self.limits = constraints if isinstance(constraints, PoseLimits) else PoseLimits.of(constraints)
        self._nlp_limits = _without_own_limit(self.limits, self.cost.name)
        self.variables, self.three_points, self.gauge = variables, three_points, gauge
        self.jacobian, self.length, self.max_rounds = jacobian, length, max_rounds
        self.ipopt_options = DEFAULT_IPOPT | dict(ipopt_options or {})
        self._user_options = dict(ipopt_options or {})
        self._solvers: dict[tuple, tuple[WorkspaceProblem, ca.Function]] = {}
        self._lock = threading.RLock()
        # a leg clearance is not among the active rows: with physics (whose other forms take
        # seconds) the verification checks it, a design that breaks it going on to the forms
        # where it is a row; without, those forms come first, as they did
        clearance = bool(self.limits.leg_clearance)
        active = (jacobian == "M" or self.cost.pose_values is not None) and (
            not clearance or self.limits.physical is not None
        )
        self.attempts = attempts_for(cost_name, form, solver, active, clearance)
        # built now, so that bad input fails here and not in the middle of a run (the active
        # rows have no CasADi NLP: the next attempt's gives the variables, gauge and scale)
        first = self.attempts[1] if self.attempts[0][0] == "active" else self.attempts[0]
        # its solver only when an attempt needs it: behind the active rows, IPOPT's instance of a
        # data sheet took 1.1 s of the demo run's 3.5 s to build, and is rarely used
        self._first = self._problem(*self._initial_sizes(), first, solver=self.attempts[0][0] != "active")[0]
        self._active = self._active_rows() if self.attempts[0][0] == "active" else None
        self._kinematic = None  # _conditioned's solver, built at its first use
        self._elastic = self._elastic_phase() if self._active is not None else None
        self._relaxed = None
        physical = self._nlp_limits.physical
        if RELAXED_FIRST and physical is not None and physical.per_pose and self._active is None:
            unlimited = replace(physical, leg_force_max_N=None, natural_frequency_min_hz=None)
            self._relaxed = WorkspaceSolver(
                cost_name,
                None,
                variables,
                three_points,
                gauge,
                replace(self.limits, physical=unlimited),
                jacobian,
                length,
                ipopt_options,
                samples=self.samples,
                verify=self.verify,
                max_rounds=max_rounds,
                solver=solver,
            )

    @classmethod
    def from_config(cls, config, cost_name: str, form: str = "rows") -> WorkspaceSolver:
        """From a run configuration (fields workspace, constraints, jacobian, length, variables, ...);
        form: the first attempt's form of a worst-case cost (workspace_problem.FORMS)."""
        return cls(
            cost_name,
            workspace=config.workspace,
            variables=config.variables,
            three_points=config.three_points,
            gauge=config.gauge,
            constraints=PoseLimits.of(getattr(config, "constraints", None), PhysicalLimits.of_config(config)),
            jacobian=getattr(config, "jacobian", "M"),
            length=getattr(config, "length", None),
            ipopt_options=config.ipopt,
            form=form,
            solver=getattr(config, "workspace_solver", DEFAULT_SOLVER),
        )

    def _elastic_phase(self) -> ElasticPhase | None:
        """Each physical limit's cost under the other limits on the active rows (elastic.py), or
        None without physical limits."""
        physical = self.limits.physical
        if physical is None or not physical.per_pose:
            return None
        solvers = {}
        for limit, (cost_name, *_) in LIMITS.items():
            if getattr(physical, limit) is not None:
                others = replace(self.limits, physical=replace(physical, **{limit: None}))
                solvers[limit] = (self._active_rows(get_workspace_cost(cost_name), others), others)
        problem = self._first
        pool = unique_rows(self.samples, self.verify)

        def violation(design, limits):
            design_violation, pose_violation = violations(limits, self._indices(design, pool), design=design)
            return max(0.0, design_violation, float(np.max(pose_violation, initial=-np.inf)))

        full = lambda x: self._clip(problem.full_design(x))  # noqa: E731
        kinematic = replace(self.limits, physical=None)
        conditioner = self._active_rows(get_workspace_cost("worst_condition_number"), kinematic)
        return ElasticPhase(solvers, physical, pool, full, violation, VIOLATION_TOL, conditioner, self._conditioned)

    def _conditioned(self, design: np.ndarray) -> np.ndarray | None:
        """The elastic phase's last resort: worst cond(M) under the kinematic limits (no leg
        clearance) by IPOPT from a full scaled design (5,); its optimum scaled, or None. Built
        at its first use (IPOPT's NLP takes a second to build)."""
        if self._kinematic is None:
            limits = replace(self.limits, physical=None, leg_clearance=None)
            self._kinematic = WorkspaceSolver(
                "worst_condition_number", None, self.variables, self.three_points, self.gauge, limits,
                ipopt_options=self._user_options, samples=self.samples, verify=self.verify,
                max_rounds=self.max_rounds, solver="ipopt",
            )  # fmt: skip
        result = self._kinematic.solve(design * self._first.scale, "conditioned")
        return result.design_vector / self._first.scale if result.success else None

    def _active_rows(self, cost=None, limits: PoseLimits | None = None) -> ActiveRowsSolver:
        """The active-rows SLSQP solver of this problem (or of `cost` under `limits`), in the
        NLP's unit (the first problem's scale)."""
        cost, limits = cost or self.cost, limits or self._nlp_limits
        problem = self._first
        scale, free = problem.scale, [DESIGN_NAMES.index(n) for n in problem.free]
        gauge = None
        if problem.gauge.kind != "none":
            gauge = ((2, 3) if problem.gauge.kind == "platform_radius" else (0, 1)) + (problem.gauge.value / scale,)
        physical = self.limits.physical
        return ActiveRowsSolver(
            cost,
            pose_matrix(self.three_points, "M", None),
            Limits.of(limits, scale),
            scaled_offsets(self.samples, scale),
            scaled_offsets(unique_rows(self.samples, self.verify), scale),
            free,
            problem.lbx[: len(free)],
            problem.ubx[: len(free)],
            gauge,
            EXCHANGE_RTOL,
            physics=None if physical is None else PhysicsArrays(physical.physics, scale),
        )

    def _solve_active(self, start_design, start_name: str) -> WorkspaceSolveResult:
        """The active-rows attempt from a start; when it fails and the run has physical limits,
        the elastic phase (elastic.py): a limit that cannot be met near the start ends the start
        (status elastic.INFEASIBLE, the failure naming each such limit and its reach), else the
        attempt is made again from the elastic phase's design, which meets every limit."""
        start = np.asarray(start_design, dtype=float)
        problem = self._first
        design = problem.gauged_start(start)
        result, run = self._active_attempt(start, start_name, design)
        if result.success or self._elastic is None or not np.all(np.isfinite(design)):
            return result
        began = time.perf_counter()
        # a physical cost's own problem is its limit's reach: the attempt just made
        own = {limit: run for limit, (cost, *_) in LIMITS.items() if cost == self.cost.name and run is not None}
        reaches = self._elastic.reach(design / problem.scale, self.max_rounds, own)
        elastic_s = time.perf_counter() - began
        unmet = [reach for reach in reaches if not reach.met]
        if unmet or not reaches:
            fields = {}
            if unmet:
                failure = "; ".join(reach.message() for reach in unmet)
                statuses = [*result.round_statuses, INFEASIBLE]
                fields = {"status": INFEASIBLE, "failure": failure, "round_statuses": statuses}
            return replace(result, wall_time_s=result.wall_time_s + elastic_s, **fields)
        retry, _ = self._active_attempt(start, start_name, reaches[0].design)
        summed = self._summed(retry, [result, retry])
        return replace(summed, wall_time_s=summed.wall_time_s + elastic_s)

    def _active_attempt(self, start, start_name: str, design):
        """SLSQP and its exchange (active_rows.py) from a full design (5,) in the gauge, then the
        verification of every attempt: (WorkspaceSolveResult, the ActiveResult or None where
        the start could not be used). The exchange's last pool check, which found no worse
        pose, is a verification too: its time goes to verify_time_s, every other to wall_time_s."""
        problem = self._first
        began = time.perf_counter()
        try:
            if not np.all(np.isfinite(design)):
                raise ValueError("the start is not finite")
            run = self._active.solve(design / problem.scale, self.max_rounds)
        except (np.linalg.LinAlgError, ValueError) as error:
            message = str(error).splitlines()[0] if str(error) else type(error).__name__
            wall = time.perf_counter() - began
            return self._result(start, start_name, design, "Invalid_Start", message, 0, wall, None, {}, 0.0, 0,
                                np.zeros((0, 6)), ["Invalid_Start"]), None  # fmt: skip
        wall = time.perf_counter() - began - run.final_check_s
        design = self._clip(problem.full_design(run.x[: problem.n_design]))
        added = run.added.copy()
        added[:, :3] *= problem.scale
        counts = {"f": run.evaluations, "grad_f": run.evaluations, "g": run.evaluations, "jac_g": run.evaluations}
        return self._result(
            start, start_name, design, run.status, "", run.nit, wall, run.nlp_value, counts,
            run.evaluation_time_s, run.rounds, added, run.statuses, checked_s=run.final_check_s,
        ), run  # fmt: skip

    def _initial_sizes(self) -> tuple[int, int]:
        count = len(self.samples)
        cost_poses = min(INITIAL_POSES, count) if self.cost.worst_case else count
        return cost_poses, min(INITIAL_CONSTRAINT_POSES, count) if self._nlp_limits.per_pose else 0

    def _initial_sets(self, design) -> tuple[np.ndarray, np.ndarray]:
        """The first round's cost and constraint poses: all samples where there are no more than
        the first round holds, else the samples worst at `design` (in sample order)."""
        cost_poses, constraint_poses = self._initial_sizes()
        cost_set = self.samples
        values, indices = self._evaluate(design, self.samples)
        if cost_poses < len(self.samples):
            cost_set = self._worst_rows(self.samples, self._badness_of(values), cost_poses)
        constraint_set = np.zeros((0, 6))
        if constraint_poses:
            constraint_set = self.samples
            if constraint_poses < len(self.samples):
                per_pose = violations(self._nlp_limits, indices, design=design)[1]
                constraint_set = self._worst_rows(self.samples, np.nan_to_num(per_pose, nan=np.inf), constraint_poses)
        return cost_set.copy(), constraint_set.copy()

    @staticmethod
    def _worst_rows(rows: np.ndarray, badness: np.ndarray, count: int) -> np.ndarray:
        """The `count` rows of largest badness, in their order."""
        return rows[np.sort(np.argsort(-badness, kind="stable")[:count])]

    def _problem(self, cost_poses: int, constraint_poses: int, attempt=ATTEMPTS[0], solver: bool = True):
        """The NLP and its IPOPT instance for these numbers of poses and attempt (form, Hessian),
        built once: (WorkspaceProblem, casadi nlpsol Function); solver=False: the instance is
        left for the first call that needs it (None until then)."""
        form, hessian = attempt
        key = (form, hessian, cost_poses, constraint_poses)
        if key not in self._solvers:
            # placeholders: the poses are parameters and set per solve (a mean cost's are built in)
            offsets = self.samples[:cost_poses] if not self.cost.worst_case else np.zeros((cost_poses, 6))
            problem = build_workspace_problem(
                self.cost.name,
                offsets,
                self.variables,
                self.three_points,
                self.gauge,
                self._nlp_limits,
                self.jacobian,
                self.length,
                constraint_offsets=np.zeros((constraint_poses, 6)),
                fixed_poses=0 if self.cost.worst_case else cost_poses,
                form="slack" if form == "slack" else "rows",
                derivative_order=1 if hessian == "slsqp" else 2,
            )
            self._solvers[key] = (problem, None)
        problem, built = self._solvers[key]
        if solver and built is None:
            ipopt = self.ipopt_options
            if attempt != self.attempts[-1]:
                ipopt = ipopt | {"max_iter": min(int(ipopt.get("max_iter", EARLY_MAX_ITER)), EARLY_MAX_ITER)}
            options = {
                "ipopt": QUIET_IPOPT | ipopt,
                "print_time": False,
                "show_eval_warnings": False,
                "error_on_fail": False,
            }
            name = f"workspace_{self.cost.name}_{form}_{cost_poses}_{constraint_poses}"
            if hessian == "slsqp":
                built = SlsqpSolver(problem.nlp, name=name)
            else:
                built = ca.nlpsol(name, "ipopt", problem.nlp, options)
            self._solvers[key] = (problem, built)
        return self._solvers[key]

    def _indices(self, design, offsets, full: bool = False) -> WorkspaceIndices:
        # the rounds need the leg clearance only when it is imposed (it is most of the cost)
        clearance = full or bool(self.limits.leg_clearance)
        return evaluate_over_poses(design, offsets, self.three_points, self.length, clearance)

    def _cost_values(self, design, offsets) -> tuple[np.ndarray, np.ndarray]:
        if self.cost.pose_values is not None:  # a cost on the physical indices
            return self.cost.pose_values(design, offsets, self.limits.physical.physics)
        return pose_values(design, offsets, self.three_points, self.jacobian, self.length)

    def _evaluate(self, design, offsets) -> tuple[tuple[np.ndarray, np.ndarray], WorkspaceIndices | None]:
        """(cond, sigma_min) per pose and the constraints' indices (None without pose
        constraints) at offsets (N, 6), from one SVD of M over them where it serves both."""
        from_svd = self.jacobian == "M" and self.cost.pose_values is None  # not a cost on the physical indices
        indices = self._indices(design, offsets) if self._nlp_limits.per_pose or from_svd else None
        if from_svd:
            return (indices.cond_M, indices.min_sigma_M), indices if self._nlp_limits.per_pose else None
        return self._cost_values(design, offsets), indices

    def solve(self, start_design, start_name: str = "start") -> WorkspaceSolveResult:
        """Solve from a full design start (5,) in any scale (a sequence, a design mapping or a
        previous result); never raises on solver failure, ValueError for a start that is not a
        design (solve.check_start). Thread-safe: concurrent calls on one WorkspaceSolver wait
        for each other.

        The attempts (ATTEMPTS) run in order until one is verified or ends in a FINAL_STATUSES
        status (every attempt but the last with at most EARLY_MAX_ITER iterations per round);
        the result is the last one's, with the iterations, wall time and evaluations of all and `attempts` their count.
        """
        if not isinstance(start_name, str):
            raise ValueError(f"start_name must be a string, got {type(start_name).__name__}")
        start = check_start(start_design, self._first)
        with self._lock:
            return self._solve(start, start_name)

    def solve_many(self, starts, seed=None, workers: int = 1, names=None) -> SolveResults:
        """Solve from many starts; a SolveResults list in the starts' order (`.to_frame()`).

        starts, seed, workers, names: as `Solver.solve_many` (workers: forked processes, each
        with its own copy of this solver; each result equals what `solve` gives from its start).
        """
        return solve_many(self, self._first, check_start, starts, seed, workers, names)

    def __repr__(self) -> str:
        return (
            f"WorkspaceSolver(cost={self.cost.name!r}, jacobian={self.jacobian!r}, samples={len(self.samples)}, "
            f"verify={len(self.verify)}, solver={self._solver_name!r}, first attempt={self.attempts[0][0]!r})"
        )

    def _solve(self, start_design, start_name: str) -> WorkspaceSolveResult:
        """RELAXED_FIRST's two phases where the run has physical limits, else `_solve_attempts`;
        the result counts the iterations, time and evaluations of every solve made."""
        if self._relaxed is None:
            return self._solve_attempts(start_design, start_name)
        start = np.asarray(start_design, dtype=float)
        relaxed = self._relaxed._solve_attempts(start, start_name)
        design = relaxed.design_vector
        runs = [relaxed]
        near = False
        if np.all(np.isfinite(design)):
            violation = physical_violations(self._nlp_limits.physical, design, self.samples)
            near = bool(len(violation)) and float(np.max(violation)) <= RELAXED_VIOLATION
        if near:
            # the relaxed optimum at the start's scale, so the record's scale is the start's
            gauge = self._first.gauge
            radius = gauge.radius(start)
            scale = radius / gauge.value if gauge.kind != "none" and radius > 0 else 1.0
            result = replace(self._solve_attempts(design * scale, start_name), warm_start=True)
            runs.append(result)
            if result.success:
                return self._counted(result, runs, start)
        result = self._solve_attempts(start, start_name)
        return self._counted(result, runs + [result], start)

    @staticmethod
    def _summed(result: WorkspaceSolveResult, runs, **fields) -> WorkspaceSolveResult:
        """`result` with the iterations, wall, verify and evaluation times and evaluations of all
        `runs` (every solve made for it), and `fields`."""
        evaluations: dict[str, int] = {}
        for run in runs:
            for name, value in run.evaluations.items():
                evaluations[name] = evaluations.get(name, 0) + value
        return replace(
            result,
            iterations=sum(run.iterations for run in runs),
            wall_time_s=sum(run.wall_time_s for run in runs),
            verify_time_s=sum(run.verify_time_s for run in runs),  # the failed runs' too
            evaluation_time_s=sum(run.evaluation_time_s for run in runs),
            evaluations=evaluations,
            **fields,
        )

    @classmethod
    def _counted(cls, result: WorkspaceSolveResult, runs, start) -> WorkspaceSolveResult:
        """`result` with the sums of all `runs`, their attempts, and the start's design."""
        return cls._summed(result, runs, attempts=sum(run.attempts for run in runs), start_design=design_dict(start))

    def _solve_attempts(self, start_design, start_name: str) -> WorkspaceSolveResult:
        runs = []
        for attempt in self.attempts:
            runs.append(self._solve_attempt(start_design, start_name, attempt))
            if runs[-1].success or runs[-1].status in FINAL_STATUSES:
                break
        return self._summed(runs[-1], runs, attempts=len(runs))

    def _solve_attempt(self, start_design, start_name: str, attempt) -> WorkspaceSolveResult:
        """One attempt (form, Hessian) of the exchange method from a start."""
        if attempt[0] == "active":
            return self._solve_active(start_design, start_name)
        cost = self.cost
        start = np.asarray(start_design, dtype=float)
        design = self._first.gauged_start(start)
        began = time.perf_counter()
        cost_set, constraint_set = self._initial_sets(design)
        pool = unique_rows(self.samples, self.verify)
        added: list[np.ndarray] = []
        statuses: list[str] = []
        status, nit, nlp_value, message = "Invalid_Start", 0, None, ""
        evaluations, evaluation_time = {}, 0.0
        wall = time.perf_counter() - began
        rounds, checked_s = 0, 0.0
        restarted = False
        while True:
            problem, solver = self._problem(len(cost_set), len(constraint_set), attempt)
            problem = problem.at_poses(cost_set, constraint_set)
            began = time.perf_counter()
            try:
                x0 = problem.initial_point(design)
                if not np.all(np.isfinite(x0)):
                    raise ValueError("the start is singular at a pose: the eigenvalue bounds have no interior there")
                out = solver(x0=x0, lbx=problem.lbx, ubx=problem.ubx, lbg=problem.lbg, ubg=problem.ubg, p=problem.p)
            except (RuntimeError, np.linalg.LinAlgError, ValueError) as error:
                status = "Invalid_Start"
                message = str(error).splitlines()[0] if str(error) else type(error).__name__
                statuses.append(status)
                wall += time.perf_counter() - began
                break
            stats = solver.stats()
            status = str(stats.get("return_status", "unknown"))
            statuses.append(status)
            nit += int(stats.get("iter_count", 0))
            for name in EVALUATIONS:
                evaluations[name] = evaluations.get(name, 0) + int(stats.get(f"n_call_nlp_{name}", 0))
            evaluation_time += float(sum(stats.get(f"t_wall_nlp_{name}", 0.0) for name in EVALUATIONS))
            x = np.array(out["x"]).ravel()
            design = self._clip(problem.full_design(x))
            f = float(out["f"])
            nlp_value = cost.from_objective(f) if math.isfinite(f) else None
            failed = status not in (*CONVERGED_STATUSES, "Solved_To_Acceptable_Level")
            if failed and not restarted and np.all(np.isfinite(design)):
                # once per solve, a failed round is solved again with fresh slacks and multipliers:
                # the first round from the design it stopped at (IPOPT had stalled in heavy
                # regularisation far from the start), a later one from the start design (its warm
                # start at the last round's optimum can stall, new poses' slacks near their bound)
                restarted = True
                if rounds:
                    design = self._first.gauged_start(start)
                wall += time.perf_counter() - began
                continue
            if failed or rounds >= self.max_rounds:
                wall += time.perf_counter() - began
                break
            checking = time.perf_counter()
            exchange = self._exchange(design, nlp_value, pool, cost_set, constraint_set, rounds)
            if exchange is None:
                # the check that finds no worse pose is a verification, as on the active rows
                checked_s = time.perf_counter() - checking
                wall += checking - began
                break
            wall += time.perf_counter() - began
            cost_set, new_cost, constraint_set, new_constraint = exchange
            for row in list(new_cost) + list(new_constraint):
                if not contains(self.samples, row) and not any(np.array_equal(row, a) for a in added):
                    added.append(row)
            cost_set = np.vstack([cost_set, new_cost])
            constraint_set = np.vstack([constraint_set, new_constraint])
            rounds += 1
        return self._result(
            start,
            start_name,
            design,
            status,
            message,
            nit,
            wall,
            nlp_value,
            evaluations,
            evaluation_time,
            rounds,
            np.array(added).reshape(-1, 6),
            statuses,
            checked_s=checked_s,
        )

    def _physics_summary(self, design, offsets) -> dict:
        """{"physics": the physical indices over the poses} when the run has physics, else {}."""
        if self.limits.physical is None or not np.all(np.isfinite(design)):
            return {}
        return {"physics": physics_over_poses(design, offsets, self.limits.physical.physics).to_json()}

    def _clip(self, design: np.ndarray) -> np.ndarray:
        # IPOPT may step outside the bounds by its bound_relax_factor; report the clipped point
        problem = self._first
        for i, name in enumerate(DESIGN_NAMES):
            variable = problem.variables[name]
            design[i] = min(max(design[i], variable.lower), variable.upper)
        return design

    def _exchange(self, design, nlp_value, pool, cost_set, constraint_set, finished_rounds):
        """The next round's poses, or None when no pose of `pool` is worse than the NLP's poses
        by more than EXCHANGE_RTOL (cost or constraint violation).

        Returns (kept cost poses, new cost poses, constraint poses, new constraint poses). A
        worst-case cost keeps its INITIAL_POSES + POSES_PER_ROUND * finished_rounds worst poses
        (the others are inactive; should one become worse again, it comes back); each set gains
        its POSES_PER_ROUND worst poses of the pool, so the NLP sizes do not depend on the start.
        """
        cost, limits = self.cost, self._nlp_limits
        cost_excess = constraint_excess = None
        values, indices = self._evaluate(design, pool)  # one pass over the pool per round
        if cost.worst_case and nlp_value is not None:
            cost_excess = self._excess_of(values, nlp_value)
        if limits.per_pose:
            reference = self._indices(design, constraint_set)
            constraint_excess = violations(limits, indices, reference, design=design)[1]
        outside_cost = ~members(pool, cost_set)
        outside_constraint = ~members(pool, constraint_set)
        worse = (cost_excess is not None and np.any(outside_cost & (cost_excess > EXCHANGE_RTOL))) or (
            constraint_excess is not None and np.any(outside_constraint & (constraint_excess > EXCHANGE_RTOL))
        )
        if not worse:
            return None
        new_cost = new_constraint = np.zeros((0, 6))
        if cost_excess is not None:
            keep = INITIAL_POSES + POSES_PER_ROUND * finished_rounds
            if len(cost_set) > keep:
                cost_set = self._worst_rows(cost_set, self._excess(design, cost_set, nlp_value), keep)
                outside_cost = ~members(pool, cost_set)
            new_cost = self._worst(pool, cost_excess, outside_cost)
        if constraint_excess is not None:
            new_constraint = self._worst(pool, constraint_excess, outside_constraint)
        return cost_set, new_cost, constraint_set, new_constraint

    def _badness_of(self, values) -> np.ndarray:
        """Each pose's cost (N,) from its (cond, sigma_min), signed so that larger is worse; inf
        where it is undefined."""
        per_pose = self.cost.pose_value(*values)
        badness = per_pose if self.cost.sense == "minimise" else -per_pose
        return np.where(np.isnan(badness), np.inf, badness)

    def _excess_of(self, values, nlp_value) -> np.ndarray:
        """Relative amount (N,) by which each pose's cost is worse than the NLP's worst-case value."""
        signed = nlp_value if self.cost.sense == "minimise" else -nlp_value
        return (self._badness_of(values) - signed) / max(abs(nlp_value), 1e-300)

    def _excess(self, design, offsets, nlp_value) -> np.ndarray:
        return self._excess_of(self._cost_values(design, offsets), nlp_value)

    @staticmethod
    def _worst(pool: np.ndarray, excess: np.ndarray, outside: np.ndarray) -> np.ndarray:
        """The POSES_PER_ROUND poses of the pool outside the set with the largest excess."""
        candidates = np.flatnonzero(outside)
        chosen = candidates[np.argsort(-excess[candidates], kind="stable")[:POSES_PER_ROUND]]
        return pool[np.sort(chosen)]

    def _result(
        self,
        start,
        start_name,
        design,
        status,
        message,
        nit,
        wall,
        nlp_value,
        evaluations,
        evaluation_time,
        rounds,
        added,
        statuses,
        checked_s: float = 0.0,
    ) -> WorkspaceSolveResult:
        """The verified result at `design`; checked_s: time of a verification already made (the
        exchange's last pool check), added to verify_time_s."""
        cost, limits = self.cost, self.limits
        began = time.perf_counter()
        objective_set = unique_rows(self.samples, added) if cost.worst_case else self.samples
        fun = cost.value(*self._cost_values(design, objective_set))
        everything = unique_rows(self.samples, added, self.verify)
        indices = self._indices(design, everything, full=True)
        if self.jacobian == "M" and self.cost.pose_values is None:
            verified_values = indices.cond_M, indices.min_sigma_M
        else:
            verified_values = self._cost_values(design, everything)
        verified = cost.value(*verified_values)
        design_violation, pose_violation = violations(limits, indices, design=design)
        violation = max(0.0, design_violation, float(np.max(pose_violation)))
        if cost.worst_case:
            per_pose = cost.pose_value(*verified_values)
            worst = int(np.argmax(per_pose) if cost.sense == "minimise" else np.argmin(per_pose))
        else:
            worst = int(np.argmax(verified_values[0]))
        verify_time = time.perf_counter() - began + checked_s
        neutral = evaluate_design(design, self.three_points, length=self.length)
        mismatch = (
            nlp_value is not None
            and math.isfinite(fun)
            and abs(nlp_value - fun) > MISMATCH_RTOL * max(abs(fun), 1e-300)
        )
        if not message:
            message = neutral.reason or ""
        # a physical cost is re-evaluated by the physics model (model/workspace_physics.py), not by an SVD of M
        verified_by = "the physics model's value" if cost.pose_values is not None else "the SVD value"
        failure = workspace_failure(
            status, message, fun, nlp_value, bool(mismatch), violation, verified_by, _singular_at(indices)
        )
        gauge = self._first.gauge
        start_radius = gauge.radius(start)
        scale = start_radius / gauge.value if gauge.kind != "none" and start_radius > 0 else 1.0
        return WorkspaceSolveResult(
            cost=cost.name,
            start=start_name,
            design=design_dict(design),
            objective=fun if math.isfinite(fun) else None,
            success=failure is None,
            failure=failure,
            status=status,
            message=message,
            iterations=nit,
            wall_time_s=wall,
            nlp_objective=nlp_value,
            objective_mismatch=bool(mismatch),
            indices=neutral,
            start_design=design_dict(start),
            design_start_scale=design_dict(design * scale),
            evaluations=evaluations,
            evaluation_time_s=evaluation_time,
            jacobian=self.jacobian,
            verified_objective=verified if math.isfinite(verified) else None,
            worst_pose=offset_record(everything[worst]),
            exchange_rounds=rounds,
            constraint_violation=violation,
            verify_time_s=verify_time,
            workspace=indices.to_json() | self._physics_summary(design, everything),
            exchange_poses=[offset_record(row) for row in added],
            round_statuses=statuses,
        )
