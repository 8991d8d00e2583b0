"""Workspace solves by the exchange method: solve on a set of poses, verify on a grid, add the
poses where the design is worse, solve again from the last design.

A sampled workspace is not the workspace: after every solve the design is evaluated by SVD
over the samples and the verify grid (model.workspace_indices.evaluate_over_poses); poses
where the cost is worse than the NLP's value, or a constraint is violated, by more than
EXCHANGE_RTOL (relative) enter the NLP for the next round. The NLP keeps only the poses that
matter: a worst-case cost starts from the samples worst at the start design, and each round
adds a few poses, so the NLPs stay small and, having the same sizes across starts, are built
once per process. `WorkspaceSolver.solve` never raises on non-convergence.

Which attempts run, and when they end, is attempts.py's policy; the verification of each
attempt's design is verification.py's; its record is records.py's.
"""

from __future__ import annotations

import math
import threading
import time
from dataclasses import replace

import casadi as ca
import numpy as np

from ...model.arguments import checked_length, checked_three_points
from ...model.design import DESIGN_NAMES
from ...model.limits import PhysicalLimits
from ...model.three_points import ThreePoints
from ...model.workspace import sample_offsets, verify_offsets
from ..active.active_rows import ActiveRowsSolver, Limits
from ..active.elastic import INFEASIBLE, LIMITS, ElasticPhase
from ..active.physics_arrays import PhysicsArrays
from ..costs.workspace_costs import get_workspace_cost
from ..formulations.pose_constraints import WorkspaceLimits, violations
from ..formulations.pose_sets import contains, members, unique_rows
from ..problems.problem import Gauge, Variable, checked_gauge
from ..problems.workspace_problem import (
    WorkspaceProblem,
    build_workspace_problem,
    check_form,
    pose_matrix,
    scaled_offsets,
)
from ..solvers.ipopt_options import DEFAULT_IPOPT, QUIET_IPOPT
from ..solvers.multistart_memory import SolveResults, solve_many
from ..solvers.slsqp import SlsqpSolver
from ..solvers.solve import CONVERGED_STATUSES, EVALUATIONS, check_start
from .attempts import (
    ATTEMPTS,
    DEFAULT_SOLVER,
    SOLVERS,
    attempts_for,
    early_ipopt,
    ends_attempts,
    near_limits,
    relaxed_limits,
    without_own_limit,
)
from .records import WorkspaceSolveResult, counted, summed, workspace_record
from .verification import VIOLATION_TOL, Verifier

#: A pose is worse than the NLP's poses when its cost or violation exceeds them by this (relative).
EXCHANGE_RTOL = 1e-6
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


class WorkspaceSolver:
    """A workspace cost solved by the exchange method (SLSQP first, then IPOPT's attempts, or
    IPOPT alone: `solver`, one of SOLVERS), for one cost; reuse it for every start.

    samples (N, 6) and verify (n, 6) are offsets; by default those of `workspace`
    (model.workspace.sample_offsets / verify_offsets). constraints: WorkspaceLimits (the pose
    limits, the physics and its physical limits), PoseLimits or any object with its attribute
    names. form: the NLP form a worst-case cost tries first (FORMS; the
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
        self.limits = WorkspaceLimits.of(constraints)
        self._nlp_limits = without_own_limit(self.limits, self.cost.name)
        self.variables, self.three_points, self.gauge = variables, three_points, gauge
        self.jacobian, self.length, self.max_rounds = jacobian, length, max_rounds
        self._verifier = Verifier(
            self.cost, self.limits, self._nlp_limits, self.samples, self.verify, three_points, jacobian, length
        )
        self.ipopt_options = DEFAULT_IPOPT | dict(ipopt_options or {})
        self._user_options = dict(ipopt_options or {})
        self._solvers: dict[tuple, tuple[WorkspaceProblem, ca.Function]] = {}
        self._lock = threading.RLock()
        # a leg clearance is not among the active rows: with physics (whose other forms take
        # seconds) the verification checks it, a design that breaks it going on to the forms
        # where it is a row; without, those forms come first, as they did
        clearance = bool(self.limits.pose.leg_clearance)
        active = (jacobian == "M" or self.cost.pose_values is not None) and (
            not clearance or self.limits.physics is not None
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
        relaxed = relaxed_limits(self.limits, self._nlp_limits, active=self._active is not None)
        if relaxed is not None:
            self._relaxed = WorkspaceSolver(
                cost_name,
                None,
                variables,
                three_points,
                gauge,
                relaxed,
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
            constraints=WorkspaceLimits.of_config(config),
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
        if not self.limits.physical_per_pose:
            return None
        solvers = {}
        for limit, (cost_name, *_) in LIMITS.items():
            if getattr(physical, limit) is not None:
                others = replace(self.limits, physical=replace(physical, **{limit: None}))
                solvers[limit] = (self._active_rows(get_workspace_cost(cost_name), others), others)
        problem = self._first
        pool = unique_rows(self.samples, self.verify)

        def violation(design, limits):
            design_violation, pose_violation = violations(limits, self._verifier.indices(design, pool), design=design)
            return max(0.0, design_violation, float(np.max(pose_violation, initial=-np.inf)))

        full = lambda x: self._clip(problem.full_design(x))  # noqa: E731
        kinematic = replace(self.limits, physics=None, physical=PhysicalLimits())
        conditioner = self._active_rows(get_workspace_cost("worst_condition_number"), kinematic)
        return ElasticPhase(solvers, self.limits, pool, full, violation, VIOLATION_TOL, conditioner, self._conditioned)

    def _conditioned(self, design: np.ndarray) -> np.ndarray | None:
        """The elastic phase's last resort: worst cond(M) under the kinematic limits (no leg
        clearance) by IPOPT from a full scaled design (5,); its optimum scaled, or None. Built
        at its first use (IPOPT's NLP takes a second to build)."""
        if self._kinematic is None:
            limits = WorkspaceLimits(replace(self.limits.pose, leg_clearance=None))
            self._kinematic = WorkspaceSolver(
                "worst_condition_number", None, self.variables, self.three_points, self.gauge, limits,
                ipopt_options=self._user_options, samples=self.samples, verify=self.verify,
                max_rounds=self.max_rounds, solver="ipopt",
            )  # fmt: skip
        result = self._kinematic.solve(design * self._first.scale, "conditioned")
        return result.design_vector / self._first.scale if result.success else None

    def _active_rows(self, cost=None, limits: WorkspaceLimits | None = None) -> ActiveRowsSolver:
        """The active-rows SLSQP solver of this problem (or of `cost` under `limits`), in the
        NLP's unit (the first problem's scale)."""
        cost, limits = cost or self.cost, limits or self._nlp_limits
        problem = self._first
        scale, free = problem.scale, [DESIGN_NAMES.index(n) for n in problem.free]
        gauge = None
        if problem.gauge.kind != "none":
            gauge = ((2, 3) if problem.gauge.kind == "platform_radius" else (0, 1)) + (problem.gauge.value / scale,)
        physics = self.limits.physics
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
            physics=None if physics is None else PhysicsArrays(physics, scale),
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
        total = summed(retry, [result, retry])
        return replace(total, wall_time_s=total.wall_time_s + elastic_s)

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
        values, derivatives = run.evaluations, run.derivative_evaluations  # the rows' values and Jacobians
        counts = {"f": values, "grad_f": derivatives, "g": values, "jac_g": derivatives}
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
        values, indices = self._verifier.evaluate(design, self.samples)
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
            ipopt = early_ipopt(self.ipopt_options, last=attempt == self.attempts[-1])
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
        if near_limits(self._nlp_limits, design, self.samples):
            # the relaxed optimum at the start's scale, so the record's scale is the start's
            result = replace(self._solve_attempts(design * self._start_scale(start), start_name), warm_start=True)
            runs.append(result)
            if result.success:
                return counted(result, runs, start)
        result = self._solve_attempts(start, start_name)
        return counted(result, runs + [result], start)

    def _start_scale(self, start) -> float:
        """The factor from the gauge's scale to the start's (1 without a gauge)."""
        gauge = self._first.gauge
        radius = gauge.radius(start)
        return radius / gauge.value if gauge.kind != "none" and radius > 0 else 1.0

    def _solve_attempts(self, start_design, start_name: str) -> WorkspaceSolveResult:
        runs = []
        for attempt in self.attempts:
            runs.append(self._solve_attempt(start_design, start_name, attempt))
            if ends_attempts(runs[-1]):
                break
        return summed(runs[-1], runs, attempts=len(runs))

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
        values, indices = self._verifier.evaluate(design, pool)  # one pass over the pool per round
        if cost.worst_case and nlp_value is not None:
            cost_excess = self._excess_of(values, nlp_value)
        if limits.per_pose:
            reference = self._verifier.indices(design, constraint_set)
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
        return self._excess_of(self._verifier.cost_values(design, offsets), nlp_value)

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
        """The verified result at `design` (verification.Verifier.check); checked_s: time of a
        verification already made (the exchange's last pool check), added to verify_time_s."""
        check = self._verifier.check(design, added, status, message, nlp_value, checked_s)
        return workspace_record(
            check, self.cost.name, start, start_name, design, self._start_scale(start), self.limits.physics,
            self.jacobian, status=status, iterations=nit, wall_time_s=wall, nlp_value=nlp_value,
            evaluations=evaluations, evaluation_time_s=evaluation_time, rounds=rounds, added=added, statuses=statuses,
        )  # fmt: skip
