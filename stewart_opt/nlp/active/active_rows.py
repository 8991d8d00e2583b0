"""A workspace NLP on its active rows only, as numpy arrays, solved by scipy's SLSQP.

The exchange method (workspace/solver.py) with its rows chosen one by one instead of pose by pose: a
worst-case cost keeps the rows of the poses where it is worst, each pose constraint the rows
nearest to their bounds (a leg's tilt at the poses tilting it most, its stroke on the pairs of
poses where it is shortest and longest), so an NLP has the free design variables, one epigraph
variable and some tens of rows, whatever the pose count. Per SLSQP evaluation:

- A = M at the cost poses and dA/dx from one compiled CasADi Function mapped over them
  (extreme_rows.matrix_derivatives), the extreme eigenvalues of A^T A by numpy's batched eigh
  and their exact gradients d lambda_i = 2 (A v_i)^T (dA v_i) (extreme_rows.eigen_derivatives:
  a cluster of equal eigenvalues gives the gradient of one member, which the three-fold symmetry
  of a pose makes the gradient of all);
- the legs' squared lengths and joint-angle cosines with their gradients likewise
  (pose_rows.geometry_derivatives) at the constraint poses;
- leg forces and the first frequency with their exact gradients (physics_arrays.py) at the
  poses of a physical cost (worst_leg_force, lowest_natural_frequency) and of the leg-force and
  frequency limits (physics_rows.py): each limit keeps the poses where it is nearest to its
  bound (per leg the pose of its largest |f_i|; the lowest frequencies), the exchange adding
  the pool's poses that break it.

Rows: e - log(lambda_max / lambda_min)_k >= 0 (worst cond, e minimised) or log(lambda_min)_k - e
>= 0 (worst sigma_min, e maximised); cos - cos(limit) >= 0 per chosen joint; L_min^2 <= l^2 <=
L_max^2 per chosen leg and pose; rho^2 l_i(p)^2 - l_i(q)^2 >= 0 per leg i and chosen pair (p
short, q long); the base radius and the gauge on the design. The conditioning index is the mean
of sqrt(lambda_min / lambda_max) over every sample, its gradient from the same eigenpairs.

After each solve the design is evaluated over the samples and, when they add nothing, over the
pool (samples and verify grid; values only): a cost pose worse than the NLP's value, or a
constraint row violated, by more than the exchange tolerance adds its rows, and SLSQP starts
again from the last design. `ActiveRowsSolver.solve`
returns the design and statuses; workspace.WorkspaceSolver verifies it as every other attempt.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from ..costs.registry import REGISTRY
from ..formulations.pose_sets import members
from ..solvers import slsqp
from ..solvers.slsqp import SUCCEEDED, status_name
from .active_nlp import ActiveNLP, Limits, RowSet
from .physics_arrays import PhysicsArrays, PhysicsNumbers
from .physics_rows import force_epigraph, force_from_epigraph, physical_cost, physical_index
from .pose_arrays import PoseArrays

__all__ = ["ACTIVE_COSTS", "ActiveResult", "ActiveRowsSolver", "Limits", "RowSet"]

#: The costs with an active-rows form on M's extreme eigenvalues.
ACTIVE_COSTS = tuple(name for name, c in REGISTRY.items() if c.active and not c.physical)
#: Poses of the frequency limit in the first round: the samples of lowest first frequency.
INITIAL_FREQUENCY_POSES = 4
#: Per leg and bound: the poses of the first round's rows (those nearest to the bound at the
#: start); 1 (the stroke: 1 pair per leg) measured faster than 2 on the benchmark configs, the
#: exchange adding what the optimum needs (docs/performance.md)
INITIAL_PER_LEG = 1
#: Cost poses of the first round: the samples worst at the start design (4 measured faster than 8
#: and than 2, which needs more rounds)
INITIAL_COST_POSES = 4
#: A first-frequency cost's first round also takes every sample whose first frequency is within
#: this share of the lowest at the start (one row each): on a small box the lowest frequencies are
#: nearly tied (configs/datasheet_demo.yaml's optimum: six samples tie, the next within 1 %), and
#: the four worst alone took three rounds. Measured on the data-sheet benchmark configs: the demo
#: sheet's median 10.4 -> 5.9-6.6 ms (28 -> 12 iterations), the H-840 sheet's unchanged (7.2 ms).
INITIAL_FREQUENCY_SHARE = 0.2
#: Cost poses added per round: the pool's worst outside the set.
COST_POSES_PER_ROUND = 4


@dataclass(frozen=True)
class ActiveResult:
    """The end of an active-rows solve: scaled free values and epigraph x, the NLP's cost value
    (None when not finite), SLSQP's status per round, iterations, the points whose rows were
    evaluated and those whose derivatives were (SLSQP's steps)."""

    x: np.ndarray
    nlp_value: float | None
    status: str
    statuses: list[str]
    nit: int
    evaluations: int
    derivative_evaluations: int
    evaluation_time_s: float
    rounds: int
    #: pool poses that are not samples and whose rows entered the NLP (N, 6), in the NLP's unit
    added: np.ndarray
    #: the pool checks that added rows
    exchange_time_s: float
    #: the last pool check, which found no pose worse than the NLP: a verification
    final_check_s: float
    #: how many times the pool (samples and verify grid) was checked, the last check included
    pool_checks: int = 0


class ActiveRowsSolver:
    """One workspace cost (worst_condition_number, worst_min_singular_value or
    conditioning_index on M, worst_leg_force or lowest_natural_frequency) with pose limits and
    physical limits (no clearance), solved by SLSQP on active rows; samples and pool (samples
    and verify grid) are offsets in the NLP's unit.

    free: indices (into the 5 design values) of the free variables; lower, upper their scaled
    bounds; gauge: (long, short, value) indices and value of the gauge row, or None; physics:
    the PhysicsArrays (NLP's unit) of a physical cost or limit, else None."""

    def __init__(
        self, cost, matrix, limits: Limits, samples, pool, free, lower, upper, gauge, tolerance: float, options=None,
        physics: PhysicsArrays | None = None,
    ):  # fmt: skip
        self.cost, self.limits, self.tolerance = cost, limits, tolerance
        self.physical_cost = physical_cost(cost.name)
        self.index = physical_index(cost.name)  # the physical index the cost is on, or None
        if (self.physical_cost or limits.physical) and physics is None:
            raise ValueError(f"{cost.name} with physical limits needs the physics")
        self.physics = physics
        self.arrays = PoseArrays(matrix)
        self.samples, self.pool = np.asarray(samples, float), np.asarray(pool, float)
        self.free, self.lower, self.upper, self.gauge = list(free), np.asarray(lower), np.asarray(upper), gauge
        self.options = dict(options or {})
        self.worst_case = REGISTRY[cost.name].worst_case
        from scipy.optimize import minimize

        self._minimize = minimize

    # --- the per-pose numbers ------------------------------------------------------------
    def _numbers(self, design, offsets):
        """(eigenvalues (N, n) of M^T M (None for a physical cost, which needs no M), leg numbers
        q (N, 18), PhysicsNumbers or None) at offsets (N, 6)."""
        if self.physical_cost:
            return None, self.arrays.leg_numbers(design, offsets), self.physics.values(design, offsets)
        values, q = self.arrays.values(design, offsets)
        return values, q, None if self.physics is None else self.physics.values(design, offsets)

    def _start_epigraph(self, values, physical: PhysicsNumbers | None) -> float:
        """The epigraph at the worst sample, so that every cost row holds at the start."""
        if self.index == "leg_force":
            start = float(force_epigraph(np.max(physical.pose_force), self.physics_nominal))
        elif self.index == "natural_frequency":
            with np.errstate(divide="ignore"):
                start = float(np.min(np.log(np.maximum(physical.mu, 0.0))))
        else:
            logs = self._pose_logs(values)
            start = np.nanmax(logs) if self.cost.sense == "minimise" else np.nanmin(logs)
        return start if np.isfinite(start) else 0.0

    @property
    def physics_nominal(self) -> float:
        """F0 (N), a leg's share of the weight: the unit of worst_leg_force's epigraph."""
        from ..costs.physics_costs import nominal_force  # physics_costs imports the cost registry, which imports this

        return nominal_force(self.physics.physics)

    def _pose_logs(self, values: np.ndarray) -> np.ndarray:
        """The per-pose row value (K,) from eigenvalues (K, n): log(l_max / l_min) or log(l_min)."""
        with np.errstate(divide="ignore", invalid="ignore"):
            low = np.log(np.where(values[:, 0] > 0, values[:, 0], np.nan))
            return np.log(values[:, -1]) - low if self.cost.sense == "minimise" else low

    def _badness(self, values: np.ndarray, physical: PhysicsNumbers | None = None) -> np.ndarray:
        """Per pose, larger is worse (K,): the cost's per-pose value (cond, or minus sigma_min for
        the maximised cost; the largest |f_i| (N) or minus the first frequency (Hz)), in the unit
        of the NLP's value; inf where undefined."""
        if self.index == "leg_force":
            return np.nan_to_num(physical.pose_force, nan=np.inf)
        if self.index == "natural_frequency":
            return np.nan_to_num(-self.physics.frequency(physical.mu), nan=np.inf)
        with np.errstate(invalid="ignore"):
            value = np.exp(0.5 * self._pose_logs(values))  # sqrt(l_max / l_min) or sqrt(l_min)
        badness = value if self.cost.sense == "minimise" else -value
        return np.where(np.isnan(badness), np.inf, badness)

    def _violations(self, q: np.ndarray) -> np.ndarray:
        """Per pose and column of q (K, 18) the amount its bounds are violated by (> 0:
        violated; relative for lengths, the cosine's gap for angles; -inf: no bound)."""
        limits = self.limits
        excess = np.full(q.shape, -np.inf)
        squares = q[:, :6]
        if limits.leg_squared is not None:
            low, high = limits.leg_squared
            excess[:, :6] = np.maximum((low - squares) / low, (squares - high) / high)
        if limits.base_cos is not None:
            excess[:, 6:12] = limits.base_cos - q[:, 6:12]
        if limits.platform_cos is not None:
            excess[:, 12:18] = limits.platform_cos - q[:, 12:18]
        return excess

    # --- one NLP -------------------------------------------------------------------------
    def _design(self, x: np.ndarray, base: np.ndarray) -> np.ndarray:
        design = base.copy()
        design[self.free] = x[: len(self.free)]
        return design

    def _solve_nlp(self, rows: RowSet, x0: np.ndarray, base: np.ndarray):
        """SLSQP on the rows from x0; (x, status, nit, (evaluations, derivative evaluations), evaluation time)."""
        nlp = self.nlp(rows, base)
        bounds = list(zip(self.lower, self.upper)) + ([(None, None)] if self.worst_case else [])
        options = slsqp.DEFAULT_SLSQP | self.options
        with np.errstate(all="ignore"):
            result = self._minimize(
                nlp.objective, x0, jac=nlp.objective_gradient, method="SLSQP", bounds=bounds,
                constraints=nlp.constraints(),
                options={"ftol": options["ftol"], "maxiter": int(options["maxiter"])},
            )  # fmt: skip
        x = np.asarray(result.x, dtype=float)
        x[: len(self.free)] = np.clip(x[: len(self.free)], self.lower, self.upper)
        finite = bool(np.all(np.isfinite(x)) and np.isfinite(result.fun))
        status = status_name(int(result.status), str(result.message)) if finite else "SLSQP_Failed: not finite"
        return x, status, int(result.nit), (nlp.evaluations, nlp.derivative_evaluations), nlp.evaluation_time_s

    def nlp(self, rows: RowSet, base: np.ndarray) -> ActiveNLP:
        """The NLP of `rows` around the full scaled design `base` (5,)."""
        return ActiveNLP(
            self.cost, self.arrays, self.limits, rows, self.samples, self.free, base, self.gauge, self.physics
        )

    # --- the exchange --------------------------------------------------------------------
    def _choose(self, rows: RowSet, offsets, values, q, value, initial: bool, physical=None) -> np.ndarray:
        """Add to `rows` the rows at `offsets` (N, 6) worse than the NLP's `value` or violated by
        more than the tolerance (initial: the rows nearest their bounds, whatever their value),
        from the eigenvalues (N, n), leg numbers q (N, 18) and PhysicsNumbers (or None) there;
        which offsets (N,) gave rows."""
        chosen = np.zeros(len(offsets), dtype=bool)
        tolerance = self.tolerance
        if self.worst_case:
            badness = self._badness(values, physical)
            if initial:
                worst = np.argsort(-badness, kind="stable")[:INITIAL_COST_POSES]
                if self.index == "natural_frequency" and np.isfinite(badness).any():
                    lowest = -np.max(badness[np.isfinite(badness)])  # Hz
                    near = np.flatnonzero(-badness <= lowest * (1 + INITIAL_FREQUENCY_SHARE))
                    worst = np.union1d(worst, near)
            else:
                signed = value if self.cost.sense == "minimise" else -value
                excess = (badness - signed) / max(abs(value), 1e-300)
                candidates = np.flatnonzero(~members(offsets, rows.cost) & (excess > tolerance))
                worst = candidates[np.argsort(-excess[candidates], kind="stable")[:COST_POSES_PER_ROUND]]
            if len(worst):
                rows.cost = np.vstack([rows.cost, offsets[np.sort(worst)]])
                chosen[worst] = True
        if physical is not None:
            chosen |= self._choose_physical(rows, offsets, physical, initial)
        if not self.limits.per_pose:
            return chosen
        limits = self.limits
        excess = self._violations(q)
        count = INITIAL_PER_LEG if initial else 1

        def add(index, column, bound, sign):
            if (initial or excess[index, column] > tolerance) and rows.add_single(offsets[index], column, bound, sign):
                chosen[index] = True

        # one sort per kind of number (the poses by each leg's length, by each joint's excess)
        bounded = np.isfinite(excess).any(axis=0)  # (18,): the numbers with a bound
        legs = np.argsort(q[:, :6], axis=0, kind="stable")  # (N, 6), shortest first
        if bounded[6:].any():
            tilted = np.argsort(-excess[:, 6:], axis=0, kind="stable")[:count]  # most tilted first
        for column in np.flatnonzero(bounded):
            if column < 6:  # a leg's length: its shortest and its longest poses
                for index in legs[:count, column]:
                    add(index, column, limits.leg_squared[0], 1.0)
                for index in legs[::-1][:count, column]:
                    add(index, column, limits.leg_squared[1], -1.0)
            else:  # a joint's cosine: the poses tilting it most
                bound = limits.base_cos if column < 12 else limits.platform_cos
                for index in tilted[:, column - 6]:
                    add(index, column, bound, 1.0)
        if limits.stroke_squared is not None:
            shortest, longest = legs[0], legs[-1]
            stretch = q[longest, range(6)] / (limits.stroke_squared * q[shortest, range(6)]) - 1.0
            for leg in np.flatnonzero(initial | ~(stretch <= tolerance)):
                for short in legs[:count, leg]:
                    for long in legs[::-1][:count, leg]:
                        if rows.add_pair(int(leg), offsets[short], offsets[long]):
                            chosen[[short, long]] = True
        return chosen

    def _choose_physical(self, rows: RowSet, offsets, physical: PhysicsNumbers, initial: bool) -> np.ndarray:
        """The leg-force and frequency limits' share of _choose: which offsets (N,) gave rows."""
        limits, chosen = self.limits, np.zeros(len(offsets), dtype=bool)

        def add(name, excess, first):
            current = getattr(rows, name)
            if initial:
                picked = first
            else:
                candidates = np.flatnonzero(~members(offsets, current) & ~(excess <= self.tolerance))
                picked = candidates[np.argsort(-np.nan_to_num(excess[candidates], nan=np.inf), kind="stable")]
                picked = picked[:COST_POSES_PER_ROUND]
            picked = np.unique(picked)
            if len(picked):
                setattr(rows, name, np.vstack([current, offsets[picked]]))
                chosen[picked] = True

        if limits.force_max is not None:
            legs = np.nan_to_num(np.max(np.abs(physical.forces), axis=1), nan=np.inf)  # (N, 6)
            # per leg, the pose of its largest |f_i|: the poses nearest to the limit
            add("force", legs.max(axis=1) / limits.force_max - 1.0, np.argmax(legs, axis=0))
        if limits.mu_min is not None:
            excess = 1.0 - physical.mu / limits.mu_min
            add("frequency", excess, np.argsort(-excess, kind="stable")[:INITIAL_FREQUENCY_POSES])
        return chosen

    def solve(self, design: np.ndarray, max_rounds: int) -> ActiveResult:
        """From a full scaled design (5,) in the gauge: the exchange of active rows, at most
        max_rounds re-solves after pool checks; never raises on non-convergence."""
        base = np.asarray(design, dtype=float).copy()
        numbers = self._numbers(base, self.samples)
        rows = RowSet()
        self._choose(rows, self.samples, *numbers[:2], None, initial=True, physical=numbers[2])
        x = base[self.free]
        if self.worst_case:
            x = np.append(x, self._start_epigraph(numbers[0], numbers[2]))
        statuses, nit, evaluations, evaluation_time, rounds = [], 0, np.zeros(2, int), 0.0, 0
        pool_checks = 0  # max_rounds counts these: every check but a last one added rows
        exchange_time = final_check = 0.0
        known = members(self.pool, self.samples)  # pool poses that are samples
        added = np.zeros(len(self.pool), dtype=bool)
        while True:
            x, status, iterations, count, seconds = self._solve_nlp(rows, x, base)
            statuses.append(status)
            nit, evaluations, evaluation_time = nit + iterations, evaluations + count, evaluation_time + seconds
            nlp_value = self._nlp_value(x, base)
            if status != SUCCEEDED or nlp_value is None or pool_checks >= max_rounds:
                break
            began = time.perf_counter()
            design = self._design(x, base)
            if len(self.pool) > 2 * len(self.samples):
                # the samples first (most active poses are corners): a round found there spares
                # the pool check, which costs several times more (794 against 65 poses); such
                # rounds do not count toward max_rounds (each adds a row, so they are finite),
                # so that the limit never ends the exchange before the pool was checked
                numbers = self._numbers(design, self.samples)
                if self._choose(rows, self.samples, *numbers[:2], nlp_value, False, numbers[2]).any():
                    exchange_time += time.perf_counter() - began
                    rounds += 1
                    continue
            values, q, physical = self._numbers(design, self.pool)
            chosen = self._choose(rows, self.pool, values, q, nlp_value, False, physical)
            pool_checks += 1
            if not chosen.any():
                final_check = time.perf_counter() - began
                break
            added |= chosen & ~known
            exchange_time += time.perf_counter() - began
            rounds += 1
        return ActiveResult(
            x, nlp_value, status, statuses, nit, int(evaluations[0]), int(evaluations[1]), evaluation_time, rounds,
            self.pool[added], exchange_time, final_check, pool_checks,
        )  # fmt: skip

    def _nlp_value(self, x, base) -> float | None:
        """The cost the NLP reached: exp(e / 2) for a worst case (e the epigraph of log cond^2 or
        log sigma_min^2), the mean of 1 / cond over the samples for the conditioning index."""
        if not np.all(np.isfinite(x)):
            return None
        if self.index == "leg_force":
            return force_from_epigraph(float(x[-1]), self.physics_nominal)
        if self.index == "natural_frequency":
            return float(self.physics.frequency(math.exp(min(x[-1], 700.0))))
        if self.worst_case:
            value = math.exp(x[-1] / 2) if x[-1] < 700 else math.inf
            return value if math.isfinite(value) else None
        values, _ = self.arrays.values(self._design(x, base), self.samples)
        with np.errstate(divide="ignore", invalid="ignore"):
            ratio = np.sqrt(values[:, 0] / values[:, -1])
        value = float(np.mean(ratio))
        return value if math.isfinite(value) else None
