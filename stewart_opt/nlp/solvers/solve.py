"""Solve a DesignProblem with IPOPT from one start; verify the optimum by SVD.

`Solver.solve` never raises on non-convergence or on a failed evaluation: the outcome is a
`SolveResult` with IPOPT's return_status and a verified success flag. `success` is true only
when IPOPT reports Solve_Succeeded, the SVD value of the returned design agrees with the
NLP's objective and the design is not singular; otherwise `failure` says why. A start that
is not a design (wrong shape or type, NaN, negative, outside the bounds) raises ValueError.
"""

from __future__ import annotations

import math
import threading
import time
import warnings
from collections.abc import Mapping
from dataclasses import dataclass, field, replace

import numpy as np

from ...model.design import DESIGN_NAMES, design_dict, design_vector
from ...model.indices import Indices, evaluate_design
from ...model.json_numbers import strict
from ...model.three_points import ThreePoints
from ..compiled import nlpsol as compiled_nlpsol
from ..problems.problem import DesignProblem, build_problem
from .ipopt_options import DEFAULT_IPOPT, QUIET_IPOPT, TIGHT_FEASIBILITY, TIGHT_RELAXATION, tuned_ipopt
from .multistart_memory import SolveResults, solve_many
from .slsqp import SUCCEEDED as SLSQP_SUCCEEDED

#: Relative gap between the NLP's objective and the SVD recomputation that is flagged.
MISMATCH_RTOL = 1e-6
#: cond and sigma_min: a verified attempt whose NLP value lies further than this from its SVD
#: value goes on to the exact-Hessian retries, and the closest verified attempt is kept: near the
#: optimum's double eigenvalue a bound can pass the eigenvalue by the square root of the minors'
#: feasibility (docs/formulation.md, "Solver settings").
PRECISE_RTOL = 1e-7
#: The only IPOPT status that counts as converged (Solved_To_Acceptable_Level does not).
CONVERGED = "Solve_Succeeded"
#: Statuses of a converged solve: IPOPT's, and SLSQP's for the workspace NLPs (nlp/slsqp.py).
CONVERGED_STATUSES = (CONVERGED, SLSQP_SUCCEEDED)
#: Largest start value accepted: the gauge squares lengths, so far larger ones overflow.
MAX_START = 1e100


def deprecated_alias(former: str, name: str) -> property:
    """A read-only former name of attribute `name` that warns (DeprecationWarning) on each read."""

    def read(self):
        message = f"{type(self).__name__}.{former} is deprecated: use .{name} (the JSON key)"
        warnings.warn(message, DeprecationWarning, stacklevel=2)
        return getattr(self, name)

    return property(read, doc=f"Deprecated name of `{name}`.")


@dataclass(frozen=True)
class SolveResult:
    """One IPOPT solve of one cost from one start; every attribute is the JSON key of `to_json()`.

    design: the design in the gauge {name: length}; objective: the cost at design recomputed by
    SVD (not negated); nlp_objective: the NLP's own value there; status: IPOPT's return_status;
    iterations; wall_time_s: the solve alone (s); jacobian: "M" or "J", the matrix the cost is
    of; design_start_scale: the design at the start's scale. The former names x, fun, nit,
    nlp_value and x_start_scale still read, with a DeprecationWarning.
    """

    cost: str
    start: str
    design: dict[str, float]
    objective: float | None
    success: bool
    status: str
    message: str
    iterations: int
    wall_time_s: float
    nlp_objective: float | None
    objective_mismatch: bool
    indices: Indices
    start_design: dict[str, float]
    design_start_scale: dict[str, float] = field(default_factory=dict)
    #: IPOPT's function evaluation counts: f, g, grad_f, jac_g, hess_l
    evaluations: dict[str, int] = field(default_factory=dict)
    #: wall time (s) spent evaluating those functions, the rest of wall_time_s is IPOPT itself
    evaluation_time_s: float = 0.0
    #: why the solve is not a success (None when it is): IPOPT's status, a mismatch, a singular design
    failure: str | None = None
    #: IPOPT runs made (a start that does not end verified, or for cond and sigma_min not within
    #: PRECISE_RTOL of its SVD value, is retried with other settings)
    attempts: int = 1
    #: whether the solve started from the optimum of the same cost with the default points T
    warm_start: bool = False
    #: the Jacobian the cost is of: "M" (three points) or "J" (classical)
    jacobian: str = "M"

    x = deprecated_alias("x", "design")
    fun = deprecated_alias("fun", "objective")
    nit = deprecated_alias("nit", "iterations")
    nlp_value = deprecated_alias("nlp_value", "nlp_objective")
    x_start_scale = deprecated_alias("x_start_scale", "design_start_scale")

    @property
    def design_vector(self) -> np.ndarray:
        """The design (5,) as an array in DESIGN_NAMES order."""
        return np.array([self.design[name] for name in DESIGN_NAMES])

    def __post_init__(self):
        # every non-success says why, whichever solver built the record
        if not self.success and not self.failure:
            why = f"{self.status}: {self.message}" if self.message else self.status
            object.__setattr__(self, "failure", f"not a verified success ({why})")

    def __str__(self) -> str:
        design = ", ".join(f"{k}={v:.4f}" for k, v in self.design.items())
        value = "n/a" if self.objective is None else f"{self.objective:.10g}"
        why = "" if self.failure is None else f" (not a success: {self.failure})"
        return f"{self.cost} from {self.start}: {self.status} after {self.iterations} it, {value} at {design}{why}"

    def __repr__(self) -> str:
        value = "n/a" if self.objective is None else f"{self.objective:.10g}"
        design = ", ".join(f"{k}={v:.6g}" for k, v in self.design.items())
        return (
            f"{type(self).__name__}(cost={self.cost!r}, start={self.start!r}, success={self.success}, "
            f"objective={value}, jacobian={self.jacobian!r}, design={{{design}}})"
        )

    def to_json(self) -> dict:
        """The results.json record (contract keys first, then extensions)."""
        indices = self.indices
        return strict(
            {
                "cost": self.cost,
                "start": self.start,
                "status": self.status,
                "success": self.success,
                "iterations": self.iterations,
                "wall_time_s": self.wall_time_s,
                "design": self.design,
                "objective": self.objective,
                "cond_M": indices.cond_M,
                "cond_J": indices.cond_J,
                "sigma_M": indices.sigma_M,
                "det_M": indices.det_M,
                "mean_sigma_M": indices.mean_sigma_M,
                "min_sigma_M": indices.min_sigma_M,
                "singular": indices.singular,
                "reason": indices.reason,
                "nlp_objective": self.nlp_objective,
                "objective_mismatch": self.objective_mismatch,
                "message": self.message,
                "design_start_scale": self.design_start_scale,
                "start_design": self.start_design,
                "evaluations": self.evaluations,
                "failure": self.failure,
                "attempts": self.attempts,
                "warm_start": self.warm_start,
                "jacobian": self.jacobian,
            }
        )


def not_converged(status: str) -> str:
    """The failure of a solve that ended in `status` without converging, naming its solver."""
    solver = "SLSQP" if str(status).startswith("SLSQP") else "IPOPT"
    return f"{solver} did not converge ({status})"


def failure_reason(
    status: str, fun, nlp_value, mismatch: bool, indices: Indices | None = None, verified_by: str = "the SVD value"
) -> str | None:
    """Why a solve is not a verified success, or None when it is one; indices: the design's at
    the neutral pose, whose singularity fails it (None: not judged here); verified_by: what `fun` is."""
    if status not in CONVERGED_STATUSES:
        return not_converged(status)
    if indices is not None and indices.singular:
        return f"singular design: {indices.reason}"
    if fun is None or not math.isfinite(fun):
        return "the cost has no finite value at the returned design"
    if nlp_value is None or not math.isfinite(nlp_value):
        return "the NLP's objective is not finite"
    if mismatch:
        return f"{verified_by} {fun:.10g} disagrees with the NLP's {nlp_value:.10g} (not an optimum of the cost)"
    return None


def start_values(start_design):
    """A start's values: a previous result's design, a {name: length} mapping's values in
    DESIGN_NAMES order (ValueError naming an unknown key), or the start itself."""
    if isinstance(getattr(start_design, "design", None), Mapping):
        start_design = start_design.design  # a SolveResult, to go on from its optimum
    if isinstance(start_design, Mapping):
        return design_vector(start_design)
    return start_design


def check_start(start_design, problem: DesignProblem) -> np.ndarray:
    """A start as a float array (5,) from a sequence or array (5,), a design mapping or a
    previous result; ValueError for a wrong shape or type, NaN or infinity, a negative length,
    or a free variable outside its bounds (the start is scaled into the gauge afterwards, so
    with a gauge only the sign is checked)."""
    start_design = start_values(start_design)
    if isinstance(start_design, (str, bytes)):
        raise ValueError(f"a start is a sequence of {len(DESIGN_NAMES)} numbers ({', '.join(DESIGN_NAMES)})")
    try:
        start = np.asarray(start_design, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"a start is a sequence of {len(DESIGN_NAMES)} numbers ({', '.join(DESIGN_NAMES)})") from None
    if start.ndim == 2 and start.shape[1] == len(DESIGN_NAMES):
        raise ValueError(f"solve takes one start (5,), got {start.shape}: use solve_many(starts) for several")
    if start.shape != (len(DESIGN_NAMES),):
        raise ValueError(f"a start has shape ({len(DESIGN_NAMES)},) ({', '.join(DESIGN_NAMES)}), got {start.shape}")
    if not np.all(np.isfinite(start)):
        raise ValueError(f"start values must be finite, got {start.tolist()}")
    negative = [n for n, v in zip(DESIGN_NAMES, start) if v < 0]
    if negative:
        raise ValueError(f"start values must be >= 0 (Eq. 16): {', '.join(negative)} negative")
    if np.any(start > MAX_START):
        raise ValueError(f"start values must be at most {MAX_START:g} (they are squared), got {start.max():g}")
    if problem.gauge.kind == "none":
        outside = [
            f"{n}={v:g} not in [{problem.variables[n].lower:g}, {problem.variables[n].upper:g}]"
            for n, v in zip(DESIGN_NAMES, start)
            if n in problem.free and not problem.variables[n].lower <= v <= problem.variables[n].upper
        ]
        if outside:
            raise ValueError(f"start outside the bounds: {'; '.join(outside)}")
    return start


EVALUATIONS = ("f", "g", "grad_f", "jac_g", "hess_l")

#: Costs whose NLP cannot start at a singular M (cond(M) is infinite there).
SINGULAR_START_FAILS = ("condition_number",)


def _gap(result: SolveResult) -> float:
    """Relative gap between a verified result's NLP value and its SVD value."""
    return abs(result.nlp_objective - result.objective) / max(abs(result.objective), 1e-300)


def _precise(result: SolveResult) -> bool:
    return _gap(result) <= PRECISE_RTOL


def _refuted(result: SolveResult) -> bool:
    """IPOPT converged, but to a value the SVD of the returned design refutes."""
    return result.status == CONVERGED and result.objective_mismatch


class Solver:
    """IPOPT (casadi.nlpsol) for one DesignProblem, built once and reused for every start.

    A start that does not end in a verified success is solved again: without the tuned tight
    feasibility (cond and sigma_min), with the exact Hessian if the cost's tuned settings use a
    limited-memory one, then with the other barrier strategy (adaptive <-> monotone), each unless
    the user's options fix it. The settings fail from different starts, so the retries recover
    almost every one (tests/nlp/test_robustness.py). For cond and sigma_min a verified attempt
    further than PRECISE_RTOL from its SVD value also goes on to the exact-Hessian retries, and
    the closest verified attempt is kept. With points T other than the default, the start goes
    first through the same cost's NLP with T = B1, B3, B5; a converged value that the SVD refutes
    in any attempt, with none verified, is solved again with slack factorisations for every
    semidefinite bound.

    Threads: one Solver may be shared by several threads; its solves then run one at a time (a
    lock: IPOPT's and MUMPS's work arrays belong to the solver, and two solves at once in them
    crash the interpreter). For solves in parallel, give each thread its own Solver.
    """

    def __init__(self, problem: DesignProblem, ipopt_options: dict | None = None, jit: bool | None = None):
        if not isinstance(problem, DesignProblem):
            raise ValueError(f"Solver needs a DesignProblem (from build_problem), got {type(problem).__name__}")
        if ipopt_options is not None and not isinstance(ipopt_options, dict):
            raise ValueError(f"ipopt_options must be a dict of IPOPT options, got {type(ipopt_options).__name__}")
        self.problem = problem
        # re-entrant: a solve builds and calls other Solvers, never this one, but be safe
        self._lock = threading.RLock()
        user = dict(ipopt_options or {})
        tuned = tuned_ipopt(problem.cost.name, problem.jacobian)
        options = DEFAULT_IPOPT | tuned | user
        self.ipopt_options = options
        self._jit = jit
        self._solver, self.build = self._build(options)
        # the retries, in order, each built when first needed
        self._fallback_options: list[dict] = []
        exact = options
        tight = (TIGHT_FEASIBILITY.keys() | TIGHT_RELAXATION.keys()) & tuned.keys()
        # index of the retry without the tight feasibility, if any: it helps only a start that
        # the tight one leaves unconverged (a verified but imprecise attempt it takes back to
        # the 6.5e-5 that the minors admit under IPOPT's default relaxation)
        self._loose_retry = None
        if tight and not (tight | {"hessian_approximation"}) & user.keys():
            # the tuned rows' tight feasibility (ipopt_options.TIGHT_FEASIBILITY) may end a
            # start unconverged that IPOPT's default relaxation takes to the optimum
            self._loose_retry = len(self._fallback_options)
            self._fallback_options.append({k: v for k, v in options.items() if k not in tight})
        # retries for precision only where the tuned settings set it and the user did not loosen it
        self._precision_retry = bool(tight) and not {"tol", "constr_viol_tol", "bound_relax_factor"} & user.keys()
        if tuned and "hessian_approximation" not in user:
            exact = DEFAULT_IPOPT | user  # the per-cost settings' retry: exact Hessian
            self._fallback_options.append(exact)
        if "mu_strategy" not in user:
            other = "monotone" if exact.get("mu_strategy") == "adaptive" else "adaptive"
            self._fallback_options.append(exact | {"mu_strategy": other})
        self._fallbacks: list = [None] * len(self._fallback_options)
        # Other points T than the default make the NLP's landscape rougher (for asymmetric T the
        # spectrum has no block structure): such a problem starts from the optimum of the same
        # cost with T = B1, B3, B5 found from the user's start, which converges from almost every
        # start, and falls back to the user's start itself.
        self._guided = problem.jacobian == "M" and problem.three_points != ThreePoints()
        self._guide: Solver | None = None
        self._alternative: Solver | None = None
        self._user_options = user

    def _build(self, options: dict):
        solver_options = {
            "ipopt": QUIET_IPOPT | options,
            "print_time": False,
            "show_eval_warnings": False,
            "error_on_fail": False,
        }
        try:
            # jit: True compiles the NLP's functions to C (cached on disk, nlp/compiled.py), None
            # reuses a cached library if there is one, False stays interpreted
            # (solver, Build); `self.build` stays the first attempt's, whatever retries build later
            return compiled_nlpsol(f"design_{self.problem.cost.name}", self.problem.nlp, solver_options, self._jit)
        except RuntimeError as error:
            raise ValueError(f"IPOPT rejects the options: {str(error).splitlines()[-1][:200]}") from None

    def solve(self, start_design, start_name: str = "start") -> SolveResult:
        """Solve from a full design start (5,) in any scale; never raises on solver failure.

        ValueError for a start that is not a design (see `check_start`) or a non-string name.
        Thread-safe: concurrent calls on one Solver wait for each other.
        """
        with self._lock:
            return self._solve(start_design, start_name)

    def solve_many(self, starts, seed=None, workers: int = 1, names=None) -> SolveResults:
        """Solve from many starts; a SolveResults list in the starts' order (`.to_frame()`).

        starts: an array (N, 5), a list of designs (sequences, mappings or results), a DataFrame
        with columns a1..zp, or a number n of random starts uniform within the bounds (an
        infinite upper bound taken as twice the NLP's reference length), drawn with `seed`.
        workers: processes forked from this one, each solving on its own copy of this Solver
        (serial where the platform cannot fork); each result equals what `solve` gives from its
        start. names: one string per start (default 'start i').
        """
        return solve_many(self, self.problem, check_start, starts, seed, workers, names)

    def __repr__(self) -> str:
        p = self.problem
        return (
            f"Solver(cost={p.cost.name!r}, jacobian={p.jacobian!r}, free={p.free}, gauge={p.gauge.kind!r}, "
            f"three_points={p.three_points.to_config()}, ipopt_options={len(self._user_options)} set)"
        )

    def _solve(self, start_design, start_name: str) -> SolveResult:
        if not isinstance(start_name, str):
            raise ValueError(f"start_name must be a string, got {type(start_name).__name__}")
        start = check_start(start_design, self.problem)
        runs: list[SolveResult] = []  # every solve made for this start, to add up its cost
        initials = [(start, False)]  # (initial design, whether it is the warm start)
        if self._guided:
            if self._guide is None:
                problem = self.problem
                guide = build_problem(problem.cost.name, problem.variables, ThreePoints(), problem.gauge)
                self._guide = Solver(guide, self._user_options, self._jit)
            guide = self._guide.solve(start, start_name)
            runs.append(guide)
            if guide.success:
                initials.insert(0, (guide.design_vector, True))
        # whether an attempt converged to a value the SVD refutes (the guide's record counts)
        refuted = any(_refuted(r) for r in runs)
        first, chosen = None, None
        for alternative in (False, True):
            if alternative:
                # last resort where IPOPT converged to a value the SVD refutes: every eigenvalue
                # bound as a slack factorisation. Sylvester's minors admit a bound past a
                # near-double eigenvalue by the square root of IPOPT's tolerance; a factor's
                # residual does not.
                if self.problem.jacobian != "M" or not refuted:
                    break
                solver = self._alternative_solver()
            else:
                solver = self
            for initial, warm in initials:
                result, any_refuted = solver._solve_from(initial, start, start_name)
                result = replace(result, warm_start=warm)
                refuted = refuted or any_refuted
                runs.append(result)
                first = first or result
                if result.success:
                    chosen = result
                    break
            if chosen is not None:
                break
        return replace(
            chosen or first,
            attempts=sum(r.attempts for r in runs),
            wall_time_s=sum(r.wall_time_s for r in runs),
            evaluation_time_s=sum(r.evaluation_time_s for r in runs),
        )

    def _alternative_solver(self) -> Solver:
        """The same NLP with slack factorisations for every positive semidefinite constraint."""
        if self._alternative is None:
            p = self.problem
            problem = build_problem(
                p.cost.name, p.variables, p.three_points, p.gauge, "cholesky", jacobian=p.jacobian, length=p.length
            )
            self._alternative = Solver(problem, self._user_options, self._jit)
            self._alternative._guided = False
        return self._alternative

    def _solve_from(self, initial: np.ndarray, start: np.ndarray, start_name: str) -> tuple[SolveResult, bool]:
        """(the solve from `initial` (5,) with the retries, whether any attempt converged to a
        value the SVD refutes); the record names `start` as its start."""
        first = result = self._solve_with(self._solver, initial, start_name, start)
        attempts, wall, evaluation = 1, result.wall_time_s, result.evaluation_time_s
        refuted = _refuted(result)
        verified = [result] if result.success else []
        for index, options in enumerate(self._fallback_options):
            if result.status == "Invalid_Start":
                break
            if verified and (_precise(verified[-1]) or not self._precision_retry):
                break
            if verified and index == self._loose_retry:
                continue
            if self._fallbacks[index] is None:
                self._fallbacks[index] = self._build(options)[0]
            result = self._solve_with(self._fallbacks[index], initial, start_name, start)
            attempts, wall, evaluation = attempts + 1, wall + result.wall_time_s, evaluation + result.evaluation_time_s
            refuted = refuted or _refuted(result)
            verified += [result] if result.success else []
        # the verified attempt closest to its SVD value; a start that fails every time is
        # reported as the first attempt left it
        chosen = min(verified, key=_gap) if verified else first
        return replace(chosen, attempts=attempts, wall_time_s=wall, evaluation_time_s=evaluation), refuted

    def _solve_with(self, solver, initial: np.ndarray, start_name: str, start: np.ndarray) -> SolveResult:
        problem = self.problem
        message, wall = "", 0.0
        gauged = problem.gauged_start(initial)
        at_start = evaluate_design(gauged, problem.three_points, length=problem.length)
        try:
            if at_start.singular and problem.cost.name in SINGULAR_START_FAILS:
                raise ValueError(f"singular start ({at_start.reason}): the eigenvalue bounds have no interior there")
            x0 = problem.initial_point(gauged)
            if not np.all(np.isfinite(x0)):
                raise ValueError("the NLP has no finite starting point here (degenerate start)")
            began = time.perf_counter()
            out = solver(x0=x0, lbx=problem.lbx, ubx=problem.ubx, lbg=problem.lbg, ubg=problem.ubg, p=problem.p)
            wall = time.perf_counter() - began  # the solve alone
            stats = solver.stats()
            status = str(stats.get("return_status", "unknown"))
            # IPOPT leaves the count unset (garbage) when it refuses the options before iterating
            nit = int(stats.get("iter_count", 0)) if status != "Invalid_Option" else 0
            nit = max(nit, 0)
            evaluations = {name: int(stats.get(f"n_call_nlp_{name}", 0)) for name in EVALUATIONS}
            evaluation_time = float(sum(stats.get(f"t_wall_nlp_{name}", 0.0) for name in EVALUATIONS))
            x = np.array(out["x"]).ravel()
            objective = float(out["f"])
            nlp_value = problem.cost.from_objective(objective) if math.isfinite(objective) else None
            if not np.all(np.isfinite(x[: problem.n_design])):
                # IPOPT gave up on a non-finite iterate: report the start, never NaN
                x = gauged[[DESIGN_NAMES.index(n) for n in problem.free]] / problem.scale
                nlp_value, message = None, "IPOPT returned a non-finite point; the start is reported"
        except (RuntimeError, np.linalg.LinAlgError, ValueError, OverflowError) as error:
            # e.g. the start itself is singular (no Cholesky slack exists there)
            status, nit, nlp_value, evaluations, evaluation_time = "Invalid_Start", 0, None, {}, 0.0
            x = gauged[[DESIGN_NAMES.index(n) for n in problem.free]] / problem.scale
            message = str(error).splitlines()[0] if str(error) else type(error).__name__
        design = problem.full_design(x)
        # IPOPT may step outside the bounds by its bound_relax_factor; report the clipped point.
        for i, name in enumerate(DESIGN_NAMES):
            variable = problem.variables[name]
            design[i] = min(max(design[i], variable.lower), variable.upper)
        indices = evaluate_design(design, problem.three_points, length=problem.length)
        sigma = indices.sigma_J if problem.jacobian == "J" else indices.sigma_M
        fun = None if sigma is None else problem.cost.value(sigma)
        if fun is not None and not math.isfinite(fun):
            fun = None
        mismatch = (
            nlp_value is not None and fun is not None and abs(nlp_value - fun) > MISMATCH_RTOL * max(abs(fun), 1e-300)
        )
        failure = failure_reason(status, fun, nlp_value, bool(mismatch), indices)
        if status == "Invalid_Start":
            failure = f"the NLP cannot start here: {message}"  # IPOPT never ran
        if not message:
            message = indices.reason or ""
        start_radius = problem.gauge.radius(start)
        scale = start_radius / problem.gauge.value if problem.gauge.kind != "none" and start_radius > 0 else 1.0
        return SolveResult(
            cost=problem.cost.name,
            start=start_name,
            design=design_dict(design),
            objective=fun,
            success=failure is None,
            status=status,
            message=message,
            iterations=nit,
            wall_time_s=wall,
            nlp_objective=nlp_value,
            objective_mismatch=bool(mismatch),
            indices=indices,
            start_design=design_dict(start),
            design_start_scale=design_dict(design * scale),
            evaluations=evaluations,
            evaluation_time_s=evaluation_time,
            failure=failure,
            jacobian=problem.jacobian,
        )
