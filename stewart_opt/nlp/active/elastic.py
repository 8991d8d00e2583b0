"""The elastic phase: when a start's limits cannot all hold, which one cannot, and how near it comes.

For each physical limit of a run (the leg-force maximum, the first-frequency minimum) its own
cost (worst_leg_force, lowest_natural_frequency) is solved on the active rows under every other
limit, from the start: the least worst |f_i| (the highest lowest frequency) reachable there. A
limit that this value breaks cannot be met near the start, and the failure names it with that
value, its pose and leg; when every limit can be met, the first such solve's design meets them
all and is the start the failed solve is tried again from. A limit's solve that fails from the
start (one near a singularity: forces hundreds of times the limit) is made again from the best
conditioned design under the kinematic limits alone (worst cond(M), no physics; on the active
rows, else by IPOPT, which leaves starts near an architectural singularity that SLSQP does not),
where the forces are of the order of the payload's.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from ...model.workspace import offset_record
from ...model.workspace_physics import physics_over_poses
from ..solvers.slsqp import SUCCEEDED

#: Per limit of PhysicalLimits: its cost and how the failure names it.
LIMITS = {
    "leg_force_max_N": ("worst_leg_force", "leg_force_N max {bound:g} N", "the least worst |f_i|", "N"),
    "natural_frequency_min_hz": (
        "lowest_natural_frequency",
        "natural_frequency_hz min {bound:g} Hz",
        "the highest lowest first frequency",
        "Hz",
    ),
}
#: Values this close (relative) to the worst are ties: the failure names the first such pose.
TIE_RTOL = 1e-9
#: The status of a start whose limits the elastic phase showed cannot all hold: final, as IPOPT's
#: Infeasible_Problem_Detected (the other attempts do not change the limits).
INFEASIBLE = "Limits_Cannot_Hold"


@dataclass(frozen=True)
class Reach:
    """What one limit's cost reached under the other limits: `value` (N or Hz) over the pool at
    `design` (5,, the user's unit), whether it meets the limit `bound`, where (offset record, leg
    1..6 or None) and the solve's wall time (s)."""

    limit: str
    bound: float
    value: float
    met: bool
    design: np.ndarray
    offset: dict
    leg: int | None
    wall_time_s: float

    def message(self) -> str:
        cost, name, what, unit = LIMITS[self.limit]
        where = ", ".join(f"{key} {value:.4g}" for key, value in self.offset.items())
        leg = "" if self.leg is None else f", leg {self.leg}"
        return (
            f"{name.format(bound=self.bound)} cannot be met: {what} under the other limits is "
            f"{self.value:.4g} {unit} (pose {where}{leg})"
        )


class ElasticPhase:
    """The limits' costs on the active rows: `solvers` {limit name: (ActiveRowsSolver of its
    cost under the other limits, those limits)}, `limits` the run's WorkspaceLimits, `pool`
    (N, 6) the samples and verify grid (user's unit), `full_design` maps an NLP's scaled free
    values to a full design (5,, the user's unit), `violation(design, limits)` the largest
    relative violation of `limits` over the pool (0 when they hold), `conditioner` the
    ActiveRowsSolver of worst cond(M) under the kinematic limits alone, `fallback(design)` the
    same cost's optimum by IPOPT from a full scaled design (5,), None where it fails."""

    def __init__(
        self, solvers: dict, limits, pool: np.ndarray, full_design, violation, tolerance: float, conditioner,
        fallback=None,
    ):  # fmt: skip
        self.solvers, self.limits, self.pool = solvers, limits, pool
        self.full_design, self.violation, self.tolerance = full_design, violation, tolerance
        self.conditioner, self.fallback = conditioner, fallback

    def reach(self, design: np.ndarray, max_rounds: int, known: dict | None = None) -> list[Reach]:
        """Each limit's reach from a full scaled design (5,) in the gauge (limits whose cost's
        solve did not converge, or ended where the other limits do not hold, are left out);
        known: {limit: ActiveResult} of solves of a limit's problem already made from there."""
        found, known, conditioned = [], known or {}, None
        for limit, (solver, others) in self.solvers.items():
            began = time.perf_counter()
            run = known[limit] if limit in known else solver.solve(design, max_rounds)
            if run.status != SUCCEEDED or run.nlp_value is None:
                if conditioned is None:
                    conditioned = self._conditioned(design, max_rounds)
                if conditioned is not False:
                    run = solver.solve(conditioned, max_rounds)
            if run.status != SUCCEEDED or run.nlp_value is None:
                continue
            reached = self.full_design(run.x[: len(solver.free)])
            if not self.violation(reached, others) <= self.tolerance:
                continue  # the others cannot hold near the start either: no reach under them
            over = physics_over_poses(reached, self.pool, self.limits.physics)
            bound = getattr(self.limits.physical, limit)
            if limit == "leg_force_max_N":
                per_leg = np.max(np.abs(over.leg_forces_N), axis=1)  # (N, 6)
                pose, leg = _first_of_worst(per_leg)
                value, met, leg = float(per_leg[pose, leg]), per_leg[pose, leg] <= bound * (1 + self.tolerance), leg + 1
            else:
                pose, _ = _first_of_worst(-over.first_frequency[:, None])
                value, leg = float(over.first_frequency[pose]), None
                met = value >= bound * (1 - self.tolerance)
            wall = time.perf_counter() - began
            found.append(Reach(limit, bound, value, bool(met), reached, offset_record(self.pool[pose]), leg, wall))
        return found

    def _conditioned(self, design: np.ndarray, max_rounds: int):
        """The full scaled design (5,) of worst cond(M) under the kinematic limits from `design`,
        or False when neither solve converges."""
        run = self.conditioner.solve(design, max_rounds)
        if run.status != SUCCEEDED:
            found = None if self.fallback is None else self.fallback(design)
            return False if found is None else found
        conditioned = np.array(design, dtype=float)
        conditioned[self.conditioner.free] = run.x[: len(self.conditioner.free)]
        return conditioned


def _first_of_worst(values: np.ndarray) -> tuple[int, int]:
    """(row, column) of the first entry (row-major) within TIE_RTOL of the largest of `values`
    (N, m): of poses that symmetry makes equally bad, the same one whatever the rounding, so
    that starts that reach one optimum give one failure text."""
    largest = float(np.max(values))
    close = values >= largest - TIE_RTOL * max(abs(largest), 1e-300)
    row, column = np.unravel_index(int(np.argmax(close)), values.shape)
    return int(row), int(column)
