"""Solve a DesignProblem with IPOPT from one start; verify the optimum by SVD.

`Solver.solve` never raises on non-convergence or on a failed evaluation: the outcome is a
`SolveResult` with IPOPT's return_status and success flag.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from ..model.design import DESIGN_NAMES, design_dict
from ..model.indices import Indices, evaluate_design
from .ipopt_options import DEFAULT_IPOPT, QUIET_IPOPT
from .problem import DesignProblem

#: Relative gap between the NLP's objective and the SVD recomputation that is flagged.
MISMATCH_RTOL = 1e-6


@dataclass(frozen=True)
class SolveResult:
    """One IPOPT solve of one cost from one start.

    x: design in the gauge {name: length}; fun: the cost at x recomputed by SVD (not negated);
    status: IPOPT's return_status; nit: iterations; wall_time_s: the solve alone (s).
    """

    cost: str
    start: str
    x: dict[str, float]
    fun: float | None
    success: bool
    status: str
    message: str
    nit: int
    wall_time_s: float
    nlp_value: float | None
    objective_mismatch: bool
    indices: Indices
    start_design: dict[str, float]
    x_start_scale: dict[str, float] = field(default_factory=dict)
    #: IPOPT's function evaluation counts: f, g, grad_f, jac_g, hess_l
    evaluations: dict[str, int] = field(default_factory=dict)
    #: wall time (s) spent evaluating those functions, the rest of wall_time_s is IPOPT itself
    evaluation_time_s: float = 0.0

    def __str__(self) -> str:
        design = ", ".join(f"{k}={v:.4f}" for k, v in self.x.items())
        value = "n/a" if self.fun is None else f"{self.fun:.10g}"
        return f"{self.cost} from {self.start}: {self.status} after {self.nit} it, {value} at {design}"

    def to_json(self) -> dict:
        """The results.json record (contract keys first, then extensions)."""
        indices = self.indices.to_json()
        return {
            "cost": self.cost,
            "start": self.start,
            "status": self.status,
            "success": self.success,
            "iterations": self.nit,
            "wall_time_s": self.wall_time_s,
            "design": self.x,
            "objective": _json_number(self.fun),
            "cond_M": indices["cond_M"],
            "cond_J": indices["cond_J"],
            "sigma_M": indices["sigma_M"],
            "det_M": indices["det_M"],
            "mean_sigma_M": indices["mean_sigma_M"],
            "min_sigma_M": indices["min_sigma_M"],
            "singular": indices["singular"],
            "reason": indices["reason"],
            "nlp_objective": _json_number(self.nlp_value),
            "objective_mismatch": self.objective_mismatch,
            "message": self.message,
            "design_start_scale": self.x_start_scale,
            "start_design": self.start_design,
            "evaluations": self.evaluations,
        }


def _json_number(value):
    return float(value) if value is not None and math.isfinite(value) else None


EVALUATIONS = ("f", "g", "grad_f", "jac_g", "hess_l")

#: Costs whose NLP cannot start at a singular M (cond(M) is infinite there).
SINGULAR_START_FAILS = ("condition_number",)


class Solver:
    """IPOPT (casadi.nlpsol) for one DesignProblem, built once and reused for every start."""

    def __init__(self, problem: DesignProblem, ipopt_options: dict | None = None, jit: bool = False):
        self.problem = problem
        options = DEFAULT_IPOPT | dict(ipopt_options or {})
        ipopt = QUIET_IPOPT | options
        self.ipopt_options = options
        solver_options = {"ipopt": ipopt, "print_time": False, "show_eval_warnings": False, "error_on_fail": False}
        if jit:
            # compile the NLP's functions to C (needs a C compiler; takes seconds per cost)
            solver_options |= {"jit": True, "compiler": "shell", "jit_options": {"flags": ["-O1"]}}
        self._solver = ca.nlpsol(f"design_{problem.cost.name}", "ipopt", problem.nlp, solver_options)

    def solve(self, start_design, start_name: str = "start") -> SolveResult:
        """Solve from a full design start (5,) in any scale; never raises on solver failure."""
        problem = self.problem
        start = np.asarray(start_design, dtype=float)
        message, wall = "", 0.0
        gauged = problem.gauged_start(start)
        at_start = evaluate_design(gauged, problem.three_points, length=problem.length)
        try:
            if at_start.singular and problem.cost.name in SINGULAR_START_FAILS:
                raise ValueError(f"singular start ({at_start.reason}): the eigenvalue bounds have no interior there")
            x0 = problem.initial_point(gauged)
            began = time.perf_counter()
            out = self._solver(x0=x0, lbx=problem.lbx, ubx=problem.ubx, lbg=problem.lbg, ubg=problem.ubg, p=problem.p)
            wall = time.perf_counter() - began  # the solve alone
            stats = self._solver.stats()
            status = str(stats.get("return_status", "unknown"))
            success = bool(stats.get("success", False))
            nit = int(stats.get("iter_count", 0))
            evaluations = {name: int(stats.get(f"n_call_nlp_{name}", 0)) for name in EVALUATIONS}
            evaluation_time = float(sum(stats.get(f"t_wall_nlp_{name}", 0.0) for name in EVALUATIONS))
            x = np.array(out["x"]).ravel()
            nlp_value = problem.cost.from_objective(float(out["f"]))
        except (RuntimeError, np.linalg.LinAlgError, ValueError) as error:
            # e.g. the start itself is singular (no Cholesky slack exists there)
            status, success, nit, nlp_value, evaluations, evaluation_time = "Invalid_Start", False, 0, None, {}, 0.0
            x = gauged[[DESIGN_NAMES.index(n) for n in problem.free]]
            message = str(error).splitlines()[0] if str(error) else type(error).__name__
        design = problem.full_design(x)
        # IPOPT may step outside the bounds by its bound_relax_factor; report the clipped point.
        for i, name in enumerate(DESIGN_NAMES):
            variable = problem.variables[name]
            design[i] = min(max(design[i], variable.lower), variable.upper)
        indices = evaluate_design(design, problem.three_points, length=problem.length)
        sigma = indices.sigma_J if problem.jacobian == "J" else indices.sigma_M
        fun = None if sigma is None else problem.cost.value(sigma)
        mismatch = (
            nlp_value is not None
            and fun is not None
            and math.isfinite(fun)
            and abs(nlp_value - fun) > MISMATCH_RTOL * max(abs(fun), 1e-300)
        )
        if not message:
            message = indices.reason or ""
        start_radius = problem.gauge.radius(start)
        scale = start_radius / problem.gauge.value if problem.gauge.kind != "none" and start_radius > 0 else 1.0
        return SolveResult(
            cost=problem.cost.name,
            start=start_name,
            x=design_dict(design),
            fun=fun,
            success=success,
            status=status,
            message=message,
            nit=nit,
            wall_time_s=wall,
            nlp_value=nlp_value,
            objective_mismatch=bool(mismatch),
            indices=indices,
            start_design=design_dict(start),
            x_start_scale=design_dict(design * scale),
            evaluations=evaluations,
            evaluation_time_s=evaluation_time,
        )
