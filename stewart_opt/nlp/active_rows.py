"""A workspace NLP on its active rows only, as numpy arrays, solved by scipy's SLSQP.

The exchange method (exchange.py) with its rows chosen one by one instead of pose by pose: a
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
  (pose_rows.geometry_derivatives) at the constraint poses.

Rows: e - log(lambda_max / lambda_min)_k >= 0 (worst cond, e minimised) or log(lambda_min)_k - e
>= 0 (worst sigma_min, e maximised); cos - cos(limit) >= 0 per chosen joint; L_min^2 <= l^2 <=
L_max^2 per chosen leg and pose; rho^2 l_i(p)^2 - l_i(q)^2 >= 0 per leg i and chosen pair (p
short, q long); the base radius and the gauge on the design. The conditioning index is the mean
of sqrt(lambda_min / lambda_max) over every sample, its gradient from the same eigenpairs.

After each solve the design is evaluated over the pool (samples and verify grid; values only):
a cost pose worse than the NLP's value, or a constraint row violated, by more than the exchange
tolerance adds its rows, and SLSQP starts again from the last design. `ActiveRowsSolver.solve`
returns the design and statuses; exchange.WorkspaceSolver verifies it as every other attempt.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from functools import lru_cache

import casadi as ca
import numpy as np

from . import slsqp
from .extreme_rows import matrix_derivatives
from .pose_rows import PER_POSE, geometry_derivatives
from .pose_sets import members
from .slsqp import SUCCEEDED, status_name

#: The costs with an active-rows form (on M's extreme eigenvalues).
ACTIVE_COSTS = ("worst_condition_number", "worst_min_singular_value", "conditioning_index")
#: Per leg and bound: the poses of the first round's rows (those nearest to the bound at the start).
INITIAL_PER_LEG = 2
#: Cost poses of the first round: the samples worst at the start design.
INITIAL_COST_POSES = 8
#: Cost poses added per round: the pool's worst outside the set.
COST_POSES_PER_ROUND = 4
#: Poses are evaluated in blocks of this many (a mapped Function per block size, built once).
BLOCK = 1024


def _bucket(count: int) -> int:
    """The size a set of `count` poses is padded to: one mapped Function serves several sizes."""
    return max(8, 8 * math.ceil(count / 8))


class _Kernel:
    """A Function(design (5), offset (6)) mapped over `count` poses, evaluated through one
    buffer kept with its numpy arrays (a new buffer per call cost about 0.1 ms, the
    evaluation of 8 poses less)."""

    def __init__(self, function: ca.Function, count: int, per_pose: tuple[int, ...]):
        mapped = function.map(f"{function.name()}_{count}", "serial", count, [0], [])
        self.design, self.offsets = np.zeros(5), np.zeros(6 * count)
        self.outputs = [np.zeros(count * size) for size in per_pose]
        self.buffer, self.evaluate = mapped.buffer()
        self.buffer.set_arg(0, memoryview(self.design))
        self.buffer.set_arg(1, memoryview(self.offsets))
        for index, output in enumerate(self.outputs):
            self.buffer.set_res(index, memoryview(output))

    def __call__(self, design, offsets) -> list[np.ndarray]:
        self.design[:] = design
        self.offsets[:] = offsets.ravel()
        self.evaluate()
        return self.outputs


@lru_cache(maxsize=64)
def _kernel(function: ca.Function, count: int, per_pose: tuple[int, ...]) -> _Kernel:
    return _Kernel(function, count, per_pose)


def _over_poses(function: ca.Function, design: np.ndarray, offsets: np.ndarray, per_pose: tuple[int, ...]):
    """The outputs of Function(design (5), offset (6)) at each offset (K, 6), flat per pose:
    a list of arrays (K, size) in CasADi's column-major order, evaluated in padded blocks."""
    count = len(offsets)
    outputs = [np.empty((count, size)) for size in per_pose]
    for start in range(0, count, BLOCK):
        block = offsets[start : start + BLOCK]
        size = _bucket(len(block))
        padded = np.empty((size, 6))
        padded[: len(block)], padded[len(block) :] = block, block[-1]
        parts = _kernel(function, size, per_pose)(design, padded)
        for output, part, s in zip(outputs, parts, per_pose):
            output[start : start + len(block)] = part.reshape(size, s)[: len(block)]
    return outputs


class PoseArrays:
    """M (K, n, n), dM/dx (K, 5, n, n), the 18 leg numbers q (K, 18) and dq/dx (K, 18, 5) of
    pose_rows (squared lengths, base cosines, platform cosines) at offsets (K, 6), for a
    design (5,), all in the NLP's unit; values alone for a pool check."""

    def __init__(self, matrix: ca.Function):
        self.n = matrix.size2_out(0)
        self._values = matrix_derivatives(matrix, 0)
        self._derivatives = matrix_derivatives(matrix, 1)
        self._geometry_values = geometry_derivatives(0)
        self._geometry = geometry_derivatives(1)

    def matrices(self, design, offsets):
        n = self.n
        a, da = _over_poses(self._derivatives, design, offsets, (n * n, 5 * n * n))
        # column-major per pose: A is [c, r]; d vec(A)/dx (n^2, 5) is [j, c, r]
        return a.reshape(-1, n, n).transpose(0, 2, 1), da.reshape(-1, 5, n, n).transpose(0, 1, 3, 2)

    def geometry(self, design, offsets):
        q, dq = _over_poses(self._geometry, design, offsets, (PER_POSE, 5 * PER_POSE))
        return q, dq.reshape(-1, 5, PER_POSE).transpose(0, 2, 1)

    def values(self, design, offsets):
        """(lambda (K, n) of M^T M ascending, nan where not finite; q (K, 18))."""
        n = self.n
        (a,) = _over_poses(self._values, design, offsets, (n * n,))
        (q,) = _over_poses(self._geometry_values, design, offsets, (PER_POSE,))
        a = a.reshape(-1, n, n)
        gram = np.einsum("kci,kcj->kij", a, a)  # the transpose of A^T A: same eigenvalues
        finite = np.all(np.isfinite(gram), axis=(1, 2))
        values = np.full((len(a), n), np.nan)
        values[finite] = np.linalg.eigvalsh(gram[finite])
        return values, q


@dataclass
class Limits:
    """The pose constraints in the NLP's unit: squared leg bounds, cosine bounds, stroke^2, base radius^2."""

    leg_squared: tuple[float, float] | None = None
    base_cos: float | None = None
    platform_cos: float | None = None
    stroke_squared: float | None = None
    base_radius_squared: float | None = None

    @classmethod
    def of(cls, limits, scale: float) -> Limits:
        """From pose_constraints.PoseLimits (lengths in the design's unit) and the NLP's reference length."""

        def cos(deg):
            return None if deg is None else math.cos(math.radians(deg))

        return cls(
            None if limits.leg_length is None else tuple((v / scale) ** 2 for v in limits.leg_length),
            cos(limits.base_angle),
            cos(limits.platform_angle),
            None if limits.stroke_ratio is None else limits.stroke_ratio**2,
            None if limits.base_radius_max is None else (limits.base_radius_max / scale) ** 2,
        )

    @property
    def per_pose(self) -> bool:
        return any(v is not None for v in (self.leg_squared, self.base_cos, self.platform_cos, self.stroke_squared))


class RowSet:
    """The NLP's rows at some poses: cost poses (K, 6) and constraint poses (C, 6) with, per
    constraint row, `single` (pose, column of q, bound, sign): sign (q - bound) >= 0, and
    `pairs` (leg, short pose, long pose) of the stroke. Rows are only added."""

    def __init__(self):
        self.cost = np.zeros((0, 6))
        self._poses: list[np.ndarray] = []
        self._index: dict[bytes, int] = {}
        self.single: dict[tuple[int, int, float, float], None] = {}
        self.pairs: dict[tuple[int, int, int], None] = {}

    @property
    def poses(self) -> np.ndarray:
        return np.array(self._poses).reshape(-1, 6)

    def pose_index(self, offset: np.ndarray) -> int:
        """The index of `offset` among the constraint poses, added if new."""
        key = (np.round(offset, 12) + 0.0).tobytes()
        if key not in self._index:
            self._index[key] = len(self._poses)
            self._poses.append(np.array(offset, dtype=float))
        return self._index[key]

    def add_single(self, offset, column: int, bound: float, sign: float) -> bool:
        row = (self.pose_index(offset), column, bound, sign)
        new = row not in self.single
        self.single[row] = None
        return new

    def add_pair(self, leg: int, short, long) -> bool:
        row = (leg, self.pose_index(short), self.pose_index(long))
        new = row not in self.pairs
        self.pairs[row] = None
        return new


def extreme_pairs(a: np.ndarray, da: np.ndarray, free: list[int]):
    """Smallest and largest eigenvalue (K, 2) of A_k^T A_k and their gradients (K, 2, p) in the
    `free` design columns, from A (K, n, n) and dA/dx (K, 5, n, n): d lambda = 2 (A v)^T (dA v)
    (extreme_rows.eigen_derivatives, both ends in one pass); nan for a non-finite A."""
    gram = np.swapaxes(a, 1, 2) @ a
    if not np.isfinite(gram).all():
        values = np.full((len(a), 2), np.nan)
        gradients = np.full((len(a), 2, len(free)), np.nan)
        finite = np.isfinite(gram).all(axis=(1, 2))
        if finite.any():
            values[finite], gradients[finite] = extreme_pairs(a[finite], da[finite], free)
        return values, gradients
    eigenvalues, vectors = np.linalg.eigh(gram)
    ends = vectors[:, :, [0, -1]]  # (K, n, 2)
    av = a @ ends  # (K, n, 2)
    dav = da[:, free] @ ends[:, None]  # (K, p, n, 2)
    return eigenvalues[:, [0, -1]], 2.0 * np.einsum("krm,kjrm->kmj", av, dav)


@dataclass(frozen=True)
class ActiveResult:
    """The end of an active-rows solve: scaled free values and epigraph x, the NLP's cost value
    (None when not finite), SLSQP's status per round, iterations and evaluations."""

    x: np.ndarray
    nlp_value: float | None
    status: str
    statuses: list[str]
    nit: int
    evaluations: int
    evaluation_time_s: float
    rounds: int
    #: pool poses that are not samples and whose rows entered the NLP (N, 6), in the NLP's unit
    added: np.ndarray
    #: the pool checks that added rows
    exchange_time_s: float
    #: the last pool check, which found no pose worse than the NLP: a verification
    final_check_s: float


class ActiveRowsSolver:
    """One workspace cost (worst_condition_number, worst_min_singular_value or
    conditioning_index, on M) with pose limits (no clearance, no physics), solved by SLSQP on
    active rows; samples and pool (samples and verify grid) are offsets in the NLP's unit.

    free: indices (into the 5 design values) of the free variables; lower, upper their scaled
    bounds; gauge: (long, short, value) indices and value of the gauge row, or None."""

    def __init__(
        self, cost, matrix, limits: Limits, samples, pool, free, lower, upper, gauge, tolerance: float, options=None
    ):
        self.cost, self.limits, self.tolerance = cost, limits, tolerance
        self.arrays = PoseArrays(matrix)
        self.samples, self.pool = np.asarray(samples, float), np.asarray(pool, float)
        self.free, self.lower, self.upper, self.gauge = list(free), np.asarray(lower), np.asarray(upper), gauge
        self.options = dict(options or {})
        self.worst_case = cost.pose_value is not None
        from scipy.optimize import minimize

        self._minimize = minimize

    # --- the per-pose numbers ------------------------------------------------------------
    def _pose_logs(self, values: np.ndarray) -> np.ndarray:
        """The per-pose row value (K,) from eigenvalues (K, n): log(l_max / l_min) or log(l_min)."""
        with np.errstate(divide="ignore", invalid="ignore"):
            low = np.log(np.where(values[:, 0] > 0, values[:, 0], np.nan))
            return np.log(values[:, -1]) - low if self.cost.sense == "minimise" else low

    def _badness(self, values: np.ndarray) -> np.ndarray:
        """Per pose, larger is worse (K,): the cost's per-pose value (cond, or minus sigma_min for
        the maximised cost), in the unit of the NLP's value; inf where undefined."""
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
        """SLSQP on the rows from x0; (x, status, nit, evaluations, evaluation time)."""
        arrays, limits, free = self.arrays, self.limits, self.free
        width, n_free = len(x0), len(free)
        minimised = self.cost.sense == "minimise"
        cache: dict = {}
        clock = {"t": 0.0, "n": 0}
        single = np.array(list(rows.single), dtype=float).reshape(-1, 4)
        pairs = np.array(list(rows.pairs), dtype=int).reshape(-1, 3)
        single_pose, single_column = single[:, 0].astype(int), single[:, 1].astype(int)
        single_bound, single_sign = single[:, 2], single[:, 3]
        poses = rows.poses
        cost_offsets = rows.cost if self.worst_case else self.samples
        n_cost = len(cost_offsets) if self.worst_case else 0
        radius = limits.base_radius_squared is not None
        count = n_cost + len(single) + len(pairs) + int(radius)
        # the rows' Jacobian: its epigraph column is constant
        jacobian = np.zeros((count, width))
        if self.worst_case:
            jacobian[:n_cost, -1] = 1.0 if minimised else -1.0
        gradient = np.zeros(width)
        if self.worst_case:
            gradient[-1] = 1.0 if minimised else -1.0
        radius_columns = [(free.index(c), c) for c in (0, 1) if c in free]

        def evaluate(x):
            key = x.tobytes()
            if cache.get("key") == key:
                return cache
            began = time.perf_counter()
            design = self._design(x, base)
            g = np.empty(count)
            a, da = arrays.matrices(design, cost_offsets)
            values, gradients = extreme_pairs(a, da, free)
            with np.errstate(divide="ignore", invalid="ignore"):
                logs = np.log(values)
                relative = gradients / values[:, :, None]  # d log lambda (K, 2, p)
                if self.worst_case:
                    if minimised:  # e - log(l_max / l_min) >= 0
                        g[:n_cost] = x[-1] - (logs[:, 1] - logs[:, 0])
                        jacobian[:n_cost, :n_free] = relative[:, 0] - relative[:, 1]
                    else:  # log l_min - e >= 0
                        g[:n_cost] = logs[:, 0] - x[-1]
                        jacobian[:n_cost, :n_free] = relative[:, 0]
                    objective = x[-1] if minimised else -x[-1]
                else:  # minus the mean of sqrt(l_min / l_max)
                    ratio = np.exp(0.5 * (logs[:, 0] - logs[:, 1]))
                    objective = -float(np.mean(ratio))
                    gradient[:n_free] = -np.mean(0.5 * ratio[:, None] * (relative[:, 0] - relative[:, 1]), axis=0)
            row = n_cost
            if len(poses):
                q, dq = arrays.geometry(design, poses)
                if len(single):
                    g[row : row + len(single)] = single_sign * (q[single_pose, single_column] - single_bound)
                    jacobian[row : row + len(single), :n_free] = (
                        single_sign[:, None] * dq[single_pose, single_column][:, free]
                    )
                    row += len(single)
                if len(pairs):
                    leg, short, long = pairs[:, 0], pairs[:, 1], pairs[:, 2]
                    rho = limits.stroke_squared
                    g[row : row + len(pairs)] = rho * q[short, leg] - q[long, leg]
                    jacobian[row : row + len(pairs), :n_free] = (rho * dq[short, leg] - dq[long, leg])[:, free]
                    row += len(pairs)
            if radius:
                a1, a2 = design[0], design[1]
                g[row] = limits.base_radius_squared - (a1**2 + a1 * a2 + a2**2) / 3
                for column, c in radius_columns:
                    jacobian[row, column] = -((2 * a1 + a2) if c == 0 else (a1 + 2 * a2)) / 3
            # a singular pose: rows far violated and no gradient, so SLSQP steps back
            bad = ~np.isfinite(g)
            if bad.any():
                g[bad] = -1e3
            finite = np.isfinite(gradient).all() and np.isfinite(jacobian).all()
            grad, jac = (gradient, jacobian) if finite else (np.nan_to_num(gradient), np.nan_to_num(jacobian))
            cache.update(key=key, f=objective, grad=grad, g=g, jac=jac)
            clock["t"] += time.perf_counter() - began
            clock["n"] += 1
            return cache

        constraints = [
            {"type": "ineq", "fun": lambda x: evaluate(x)["g"], "jac": lambda x: evaluate(x)["jac"]},
        ]
        if self.gauge is not None:
            long, short, value = self.gauge

            def gauge_row(x):
                design = self._design(x, base)
                return np.array(
                    [(design[long] ** 2 + design[long] * design[short] + design[short] ** 2) / 3 - value**2]
                )

            def gauge_jacobian(x):
                design = self._design(x, base)
                row = np.zeros((1, width))
                for index, other in ((long, short), (short, long)):
                    if index in free:
                        row[0, free.index(index)] = (2 * design[index] + design[other]) / 3
                return row

            constraints.append({"type": "eq", "fun": gauge_row, "jac": gauge_jacobian})
        bounds = list(zip(self.lower, self.upper)) + ([(None, None)] if self.worst_case else [])

        def objective(x):
            values = evaluate(x)
            return values["f"], values["grad"]

        options = slsqp.DEFAULT_SLSQP | self.options
        with np.errstate(all="ignore"):
            result = self._minimize(
                objective, x0, jac=True, method="SLSQP", bounds=bounds, constraints=constraints,
                options={"ftol": options["ftol"], "maxiter": int(options["maxiter"])},
            )  # fmt: skip
        x = np.asarray(result.x, dtype=float)
        x[: len(free)] = np.clip(x[: len(free)], self.lower, self.upper)
        finite = bool(np.all(np.isfinite(x)) and np.isfinite(result.fun))
        status = status_name(int(result.status), str(result.message)) if finite else "SLSQP_Failed: not finite"
        return x, status, int(result.nit), clock["n"], clock["t"]

    # --- the exchange --------------------------------------------------------------------
    def _choose(self, rows: RowSet, offsets, values, q, value, initial: bool) -> np.ndarray:
        """Add to `rows` the rows at `offsets` (N, 6) worse than the NLP's `value` or violated by
        more than the tolerance (initial: the rows nearest their bounds, whatever their value),
        from the eigenvalues (N, n) and leg numbers q (N, 18) there; which offsets (N,) gave rows."""
        chosen = np.zeros(len(offsets), dtype=bool)
        tolerance = self.tolerance
        if self.worst_case:
            badness = self._badness(values)
            if initial:
                worst = np.argsort(-badness, kind="stable")[:INITIAL_COST_POSES]
            else:
                signed = value if self.cost.sense == "minimise" else -value
                excess = (badness - signed) / max(abs(value), 1e-300)
                candidates = np.flatnonzero(~members(offsets, rows.cost) & (excess > tolerance))
                worst = candidates[np.argsort(-excess[candidates], kind="stable")[:COST_POSES_PER_ROUND]]
            if len(worst):
                rows.cost = np.vstack([rows.cost, offsets[np.sort(worst)]])
                chosen[worst] = True
        if not self.limits.per_pose:
            return chosen
        limits = self.limits
        excess = self._violations(q)
        count = INITIAL_PER_LEG if initial else 1

        def add(index, column, bound, sign):
            if (initial or excess[index, column] > tolerance) and rows.add_single(offsets[index], column, bound, sign):
                chosen[index] = True

        for column in range(PER_POSE):
            if not np.isfinite(excess[:, column]).any():
                continue  # no bound on this number
            if column < 6:  # a leg's length: its shortest and its longest poses
                order = np.argsort(q[:, column], kind="stable")
                for index in order[:count]:
                    add(index, column, limits.leg_squared[0], 1.0)
                for index in order[::-1][:count]:
                    add(index, column, limits.leg_squared[1], -1.0)
            else:  # a joint's cosine: the poses tilting it most
                bound = limits.base_cos if column < 12 else limits.platform_cos
                for index in np.argsort(-excess[:, column], kind="stable")[:count]:
                    add(index, column, bound, 1.0)
        if limits.stroke_squared is not None:
            for leg in range(6):
                order = np.argsort(q[:, leg], kind="stable")
                stretch = q[order[-1], leg] / (limits.stroke_squared * q[order[0], leg]) - 1.0
                if initial or not stretch <= tolerance:
                    for short in order[:count]:
                        for long in order[::-1][:count]:
                            if rows.add_pair(leg, offsets[short], offsets[long]):
                                chosen[[short, long]] = True
        return chosen

    def solve(self, design: np.ndarray, max_rounds: int) -> ActiveResult:
        """From a full scaled design (5,) in the gauge: the exchange of active rows, at most
        max_rounds re-solves; never raises on non-convergence."""
        base = np.asarray(design, dtype=float).copy()
        values, q = self.arrays.values(base, self.samples)
        rows = RowSet()
        self._choose(rows, self.samples, values, q, None, initial=True)
        x = base[self.free]
        if self.worst_case:
            # the epigraph at the worst sample: every cost row holds at the start
            logs = self._pose_logs(values)
            start = np.nanmax(logs) if self.cost.sense == "minimise" else np.nanmin(logs)
            x = np.append(x, start if np.isfinite(start) else 0.0)
        statuses, nit, evaluations, evaluation_time, rounds = [], 0, 0, 0.0, 0
        exchange_time = final_check = 0.0
        known = members(self.pool, self.samples)  # pool poses that are samples
        added = np.zeros(len(self.pool), dtype=bool)
        while True:
            x, status, iterations, count, seconds = self._solve_nlp(rows, x, base)
            statuses.append(status)
            nit, evaluations, evaluation_time = nit + iterations, evaluations + count, evaluation_time + seconds
            nlp_value = self._nlp_value(x, base)
            if status != SUCCEEDED or nlp_value is None or rounds >= max_rounds:
                break
            began = time.perf_counter()
            values, q = self.arrays.values(self._design(x, base), self.pool)
            chosen = self._choose(rows, self.pool, values, q, nlp_value, initial=False)
            if not chosen.any():
                final_check = time.perf_counter() - began
                break
            added |= chosen & ~known
            exchange_time += time.perf_counter() - began
            rounds += 1
        return ActiveResult(
            x, nlp_value, status, statuses, nit, evaluations, evaluation_time, rounds,
            self.pool[added], exchange_time, final_check,
        )  # fmt: skip

    def _nlp_value(self, x, base) -> float | None:
        """The cost the NLP reached: exp(e / 2) for a worst case (e the epigraph of log cond^2 or
        log sigma_min^2), the mean of 1 / cond over the samples for the conditioning index."""
        if not np.all(np.isfinite(x)):
            return None
        if self.worst_case:
            value = math.exp(x[-1] / 2) if x[-1] < 700 else math.inf
            return value if math.isfinite(value) else None
        values, _ = self.arrays.values(self._design(x, base), self.samples)
        with np.errstate(divide="ignore", invalid="ignore"):
            ratio = np.sqrt(values[:, 0] / values[:, -1])
        value = float(np.mean(ratio))
        return value if math.isfinite(value) else None
