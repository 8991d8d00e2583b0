"""The attempt policy of a workspace solve: which (form, solver) attempts run in which order, which
status ends them, and the relaxed-first phase where the run has leg-force or frequency limits."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ...model.limits import PhysicalLimits
from ..active.elastic import INFEASIBLE
from ..costs.registry import declared
from ..costs.workspace_costs import get_workspace_cost
from ..formulations.physics_constraints import physical_violations
from ..formulations.pose_constraints import WorkspaceLimits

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
    active: whether the problem has the active-rows form (active_rows.py: the costs
    registered `active`), SLSQP's first attempt where it does; clearance: a leg clearance, which
    the active rows verify but do not impose (SLSQP on the form, where it is a row, comes next)."""
    get_workspace_cost(cost_name)  # a workspace cost, or the error naming them
    cost = declared(cost_name)
    if cost.kind == "mean_over_poses":
        attempts = (("direct", "exact"),)
    elif cost.physical:
        attempts = (("slack", "exact"),)  # IPOPT on a cost on the physical indices: the slack form only
    else:
        # the chosen form first, then the fallbacks of ATTEMPTS (the slack form where the cost has one)
        fallbacks = tuple(
            a for a in ATTEMPTS if a != (form, "exact") and (a[0] != "slack" or cost.form.formulate is not None)
        )
        attempts = ((form, "exact"),) + fallbacks
    # the active rows replace the default forms ("rows", "direct"; a physical cost's "slack"), not
    # a form the caller chose by name ("slack" of a kinematic cost)
    chosen = attempts[0][0] in ("rows", "direct") or cost.physical
    if solver == "slsqp" and active and cost.active and chosen:
        first = (("active", "slsqp"),)
        if clearance and attempts[0][0] in ("rows", "direct"):
            first += ((attempts[0][0], "slsqp"),)
        attempts = first + attempts
    elif solver == "slsqp" and attempts[0][0] in ("rows", "direct"):
        # SLSQP on the first form; IPOPT's attempts stay as the fallbacks
        attempts = ((attempts[0][0], "slsqp"),) + attempts
    return attempts


def ends_attempts(result) -> bool:
    """Whether no further attempt follows `result` (a SolveResult): verified, or a FINAL_STATUSES status."""
    return result.success or result.status in FINAL_STATUSES


def early_ipopt(options: dict, last: bool) -> dict:
    """IPOPT's options of an attempt: every attempt but the last at most EARLY_MAX_ITER iterations a round."""
    if last:
        return options
    return options | {"max_iter": min(int(options.get("max_iter", EARLY_MAX_ITER)), EARLY_MAX_ITER)}


def without_own_limit(limits: WorkspaceLimits, cost_name: str) -> WorkspaceLimits:
    """The limits the NLP imposes as rows: `limits` less the cost's own limit (the registry's
    `own_limit`). That limit is a level set of the cost (worst_leg_force <= F at every pose is
    max |f_i| <= F), so the NLP leaves its rows out (the optimum without them meets it, or no
    design near the start does) and only the verification checks it; the cost's exchange adds
    any pose that breaks it (its force is above the NLP's value)."""
    physical, own = limits.physical, declared(cost_name).own_limit
    if limits.physics is None or own is None or getattr(physical, own) is None:
        return limits
    return replace(limits, physical=replace(physical, **{own: None}))


def relaxed_limits(limits: WorkspaceLimits, imposed: WorkspaceLimits, active: bool) -> WorkspaceLimits | None:
    """The relaxed phase's limits (RELAXED_FIRST): `limits` without the leg-force and frequency
    limits, where the NLP imposes them per pose (`imposed`: without_own_limit's) and the first
    attempt is not the active rows (which impose them from the start); else None, the start
    solved directly."""
    if not RELAXED_FIRST or not imposed.physical_per_pose or active:
        return None
    return replace(limits, physical=PhysicalLimits())


def near_limits(imposed: WorkspaceLimits, design: np.ndarray, samples: np.ndarray) -> bool:
    """Whether the relaxed optimum `design` (5,) violates the imposed physical limits by at most
    RELAXED_VIOLATION (relative) on the samples, so that the limited solve starts there."""
    if not np.all(np.isfinite(design)):
        return False
    violation = physical_violations(imposed.physics, imposed.physical, design, samples)
    return bool(len(violation)) and float(np.max(violation)) <= RELAXED_VIOLATION
