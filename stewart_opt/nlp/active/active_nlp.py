"""One active-rows NLP: its rows at a set of poses, their values and exact Jacobian, as numpy arrays.

x = [free scaled design values (p), epigraph e] for a worst-case cost, the free values alone
for the conditioning index. Rows (each >= 0 for scipy's SLSQP):

- e - log(lambda_max / lambda_min)_k (worst cond, e minimised) or log(lambda_min)_k - e (worst
  sigma_min, e maximised) at each cost pose k, lambda of A_k^T A_k (PoseArrays.extremes);
- sign (q - bound) per chosen (pose, leg number, bound): L_min^2 <= l^2 <= L_max^2 and
  cos - cos(limit) >= 0 (pose_rows' numbers q);
- rho^2 l_i(p)^2 - l_i(q)^2 per leg i and chosen pair (p short, q long) of the stroke;
- the base radius on the design; the gauge as an equality;
- the physical rows (physics_rows.py): a physical cost's epigraph rows, the leg-force and
  frequency limits at their chosen poses.

The conditioning index is minus the mean of sqrt(lambda_min / lambda_max) over every sample.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from ...model.design import hexagon_radius_squared, hexagon_radius_squared_gradient
from ...model.limits import PhysicalLimits
from ..costs.registry import REGISTRY
from .physics_arrays import PhysicsArrays
from .physics_rows import PhysicalRows, physical_cost
from .pose_arrays import PoseArrays, PoseBatch

#: A row's value where it has none (a singular pose, a non-finite number): far violated, so
#: that SLSQP steps back.
VIOLATED = -1e3


@dataclass
class Limits:
    """The pose constraints in the NLP's unit: squared leg bounds, cosine bounds, stroke^2, base
    radius^2; the leg-force limit (N) and the frequency limit as mu (physics_arrays)."""

    leg_squared: tuple[float, float] | None = None
    base_cos: float | None = None
    platform_cos: float | None = None
    stroke_squared: float | None = None
    base_radius_squared: float | None = None
    force_max: float | None = None
    mu_min: float | None = None

    @classmethod
    def of(cls, limits, scale: float) -> Limits:
        """From pose_constraints.WorkspaceLimits (lengths in the design's unit) and the NLP's
        reference length; the physical limits hold only with the physics."""
        pose, physics = limits.pose, limits.physics
        physical = limits.physical if physics is not None else PhysicalLimits()
        mu = None
        if physical.natural_frequency_min_hz is not None:
            mu = PhysicsArrays.mu_at(physics, physical.natural_frequency_min_hz)
        return cls(
            None if pose.leg_length is None else tuple((v / scale) ** 2 for v in pose.leg_length),
            pose.base_cos,
            pose.platform_cos,
            None if pose.stroke_ratio is None else pose.stroke_ratio**2,
            None if pose.base_radius_max is None else (pose.base_radius_max / scale) ** 2,
            physical.leg_force_max_N,
            mu,
        )

    @property
    def per_pose(self) -> bool:
        return any(v is not None for v in (self.leg_squared, self.base_cos, self.platform_cos, self.stroke_squared))

    @property
    def physical(self) -> bool:
        return self.force_max is not None or self.mu_min is not None


class RowSet:
    """The NLP's rows at some poses: cost poses (K, 6) and constraint poses (C, 6) with, per
    constraint row, `single` (pose, column of q, bound, sign): sign (q - bound) >= 0, and
    `pairs` (leg, short pose, long pose) of the stroke; the poses (P, 6) of the leg-force and
    of the frequency limit. Rows are only added."""

    def __init__(self):
        self.cost = np.zeros((0, 6))
        self.force = np.zeros((0, 6))
        self.frequency = np.zeros((0, 6))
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


class ActiveNLP:
    """The rows of `rows` (RowSet) for one cost on one design `base` (5,) (the fixed values
    stay), with `samples` (S, 6) the conditioning index's poses; gauge: (long, short, value)
    or None; physics: the PhysicsArrays of a physical cost or limit (else None). evaluate(x)
    and its two stages (values, derivatives) cache the last point each."""

    def __init__(
        self, cost, arrays: PoseArrays, limits: Limits, rows: RowSet, samples, free, base, gauge, physics=None
    ):
        self.arrays, self.limits, self.free, self.base, self.gauge = arrays, limits, list(free), base, gauge
        self.worst_case = REGISTRY[cost.name].worst_case
        self.minimised = cost.sense == "minimise"
        self.physical = None
        if physics is not None:
            self.physical = PhysicalRows(
                physics, cost.name, rows.cost, rows.force, rows.frequency, limits.force_max, limits.mu_min
            )
        on_physics = physical_cost(cost.name)
        single = np.array(list(rows.single), dtype=float).reshape(-1, 4)
        self.single_pose, self.single_column = single[:, 0].astype(int), single[:, 1].astype(int)
        self.single_bound, self.single_sign = single[:, 2], single[:, 3]
        self.pairs = np.array(list(rows.pairs), dtype=int).reshape(-1, 3)
        self.poses = PoseBatch(rows.poses)
        self.cost_offsets = PoseBatch(np.zeros((0, 6)) if on_physics else rows.cost if self.worst_case else samples)
        self.n_cost = self.physical.cost_rows if on_physics else self.cost_offsets.count if self.worst_case else 0
        self.n_physical = 0 if self.physical is None else self.physical.limit_rows
        self.width = len(self.free) + int(self.worst_case)
        self.radius = limits.base_radius_squared is not None
        self.count = self.n_cost + len(single) + len(self.pairs) + self.n_physical + int(self.radius)
        # the rows' Jacobian: its epigraph column is constant
        self._jacobian = np.zeros((self.count, self.width))
        self._gradient = np.zeros(self.width)
        if self.worst_case:
            self._jacobian[: self.n_cost, -1] = 1.0 if self.minimised else -1.0
            self._gradient[-1] = 1.0 if self.minimised else -1.0
        self._radius_columns = [(self.free.index(c), c) for c in (0, 1) if c in self.free]
        self._values: dict = {}
        self._derivatives: dict = {}
        #: points whose values, and points whose derivatives, were computed
        self.evaluations, self.derivative_evaluations, self.evaluation_time_s = 0, 0, 0.0

    def design(self, x: np.ndarray) -> np.ndarray:
        design = self.base.copy()
        design[self.free] = x[: len(self.free)]
        return design

    def evaluate(self, x: np.ndarray) -> dict:
        """{f, grad (width,), g (count,), jac (count, width)} at x; a singular pose's cost row
        VIOLATED with a zero gradient, as any non-finite row."""
        values, derivatives = self.values(x), self.derivatives(x)
        return {"f": values["f"], "g": values["g"], "grad": derivatives["grad"], "jac": derivatives["jac"]}

    def values(self, x: np.ndarray) -> dict:
        """{f, g (count,)} at x, cached: SLSQP asks for values alone at its line search's points
        and for the derivatives (`derivatives`) only where it steps, so each stage keeps what
        the other needs at the same x."""
        key = x.tobytes()
        if self._values.get("key") == key:
            return self._values
        began = time.perf_counter()
        design = self.design(x)
        g = np.empty(self.count)
        stages = {}
        n_cost = self.n_cost
        physical = self.physical
        if physical is not None:
            cost_g, limit_g, stages["physics"] = physical.values(design, x[-1] if self.worst_case else 0.0)
        if physical is not None and physical.cost_name is not None:
            g[:n_cost] = cost_g
            objective = x[-1] if self.minimised else -x[-1]
        else:
            objective = self._matrix_values(x, design, g, stages)
        row = n_cost
        if self.poses.count:
            row = self._pose_rows(self.arrays.geometry_values(design, self.poses), g, row)
        if self.n_physical:
            g[row : row + self.n_physical] = limit_g
            row += self.n_physical
        if self.radius:
            g[row] = self.limits.base_radius_squared - hexagon_radius_squared(design[0], design[1])
        g[~np.isfinite(g)] = VIOLATED
        self._values = {"key": key, "f": objective, "g": g, "stages": stages}
        self.evaluation_time_s += time.perf_counter() - began
        self.evaluations += 1
        return self._values

    def derivatives(self, x: np.ndarray) -> dict:
        """{grad (width,), jac (count, width)} at x, cached; from the values stage at x."""
        key = x.tobytes()
        if self._derivatives.get("key") == key:
            return self._derivatives
        stages = self.values(x)["stages"]
        began = time.perf_counter()
        free, n_free, n_cost = self.free, len(self.free), self.n_cost
        jacobian, gradient = self._jacobian, self._gradient
        design = self.design(x)
        physical = self.physical
        if physical is not None:
            cost_jac, limit_jac = physical.jacobians(design, stages["physics"], free)
        if physical is not None and physical.cost_name is not None:
            jacobian[:n_cost, :n_free] = cost_jac
        else:
            self._matrix_derivatives(design, jacobian, gradient, stages)
        row = n_cost
        if self.poses.count:
            _, dq = self.arrays.geometry(design, self.poses)
            row = self._pose_jacobian(dq, jacobian, row)
        if self.n_physical:
            jacobian[row : row + self.n_physical, :n_free] = limit_jac
            row += self.n_physical
        if self.radius:
            gradient_a = hexagon_radius_squared_gradient(design[0], design[1])
            for column, c in self._radius_columns:
                jacobian[row, column] = -gradient_a[c]
        # copies, finite: the arrays handed to SLSQP stay as they were when a later point is
        # evaluated (nan_to_num only where needed: it cost a tenth of this stage)
        self._derivatives = {"key": key, "grad": _finite_copy(gradient), "jac": _finite_copy(jacobian)}
        self.evaluation_time_s += time.perf_counter() - began
        self.derivative_evaluations += 1
        return self._derivatives

    def _matrix_values(self, x, design, g, stages: dict) -> float:
        """The objective, with the cost rows on M's extreme eigenvalues written into g; their
        eigenpairs kept in `stages` for the derivatives."""
        n_cost = self.n_cost
        values, ends = self.arrays.extreme_values(design, self.cost_offsets)
        # a singular pose (lambda_min <= 0, or not finite) has no log and no gradient: its cost
        # row is far violated with a zero gradient, its share of the conditioning index 0
        regular = (values[:, 0] > 0) & np.isfinite(values).all(axis=1)
        safe = np.where(regular[:, None], values, 1.0)
        logs = np.log(safe)
        stages["extremes"] = (values, ends, regular, safe, logs)
        if not self.worst_case:  # minus the mean of sqrt(l_min / l_max)
            return -float(np.mean(np.where(regular, np.exp(0.5 * (logs[:, 0] - logs[:, 1])), 0.0)))
        if self.minimised:  # e - log(l_max / l_min) >= 0
            g[:n_cost] = np.where(regular, x[-1] - (logs[:, 1] - logs[:, 0]), VIOLATED)
            return x[-1]
        g[:n_cost] = np.where(regular, logs[:, 0] - x[-1], VIOLATED)  # log l_min - e >= 0
        return -x[-1]

    def _matrix_derivatives(self, design, jacobian, gradient, stages: dict) -> None:
        """The cost rows' Jacobian (and the conditioning index's gradient) from the eigenpairs."""
        free, n_free, n_cost = self.free, len(self.free), self.n_cost
        values, ends, regular, safe, logs = stages["extremes"]
        gradients = self.arrays.gradients_of_extremes(design, self.cost_offsets, values, ends, free)
        regular = regular & np.isfinite(gradients).all(axis=(1, 2))
        relative = np.where(regular[:, None, None], gradients / safe[:, :, None], 0.0)  # d log lambda (K, 2, p)
        if not self.worst_case:
            ratio = np.where(regular, np.exp(0.5 * (logs[:, 0] - logs[:, 1])), 0.0)
            gradient[:n_free] = -np.mean(0.5 * ratio[:, None] * (relative[:, 0] - relative[:, 1]), axis=0)
        elif self.minimised:
            jacobian[:n_cost, :n_free] = relative[:, 0] - relative[:, 1]
        else:
            jacobian[:n_cost, :n_free] = relative[:, 0]

    def _pose_rows(self, q, g, row: int) -> int:
        """The leg, joint and stroke rows' values from `row` on; the next row."""
        count = len(self.single_pose)
        if count:
            g[row : row + count] = self.single_sign * (q[self.single_pose, self.single_column] - self.single_bound)
            row += count
        if len(self.pairs):
            leg, short, long = self.pairs.T
            g[row : row + len(leg)] = self.limits.stroke_squared * q[short, leg] - q[long, leg]
            row += len(leg)
        return row

    def _pose_jacobian(self, dq, jacobian, row: int) -> int:
        """The leg, joint and stroke rows' Jacobian from `row` on; the next row."""
        free, n_free = self.free, len(self.free)
        count = len(self.single_pose)
        if count:
            sign = self.single_sign
            jacobian[row : row + count, :n_free] = sign[:, None] * dq[self.single_pose, self.single_column][:, free]
            row += count
        if len(self.pairs):
            leg, short, long = self.pairs.T
            rho = self.limits.stroke_squared
            jacobian[row : row + len(leg), :n_free] = (rho * dq[short, leg] - dq[long, leg])[:, free]
            row += len(leg)
        return row

    def objective(self, x):
        """f at x: the epigraph variable of a worst-case cost (no evaluation), else the values'."""
        if self.worst_case:
            return x[-1] if self.minimised else -x[-1]
        return self.values(x)["f"]

    def objective_gradient(self, x):
        if self.worst_case:
            return self._gradient.copy()
        return self.derivatives(x)["grad"]

    def gauge_row(self, x) -> np.ndarray:
        """(1,): the gauge's mean radius squared minus its value squared."""
        long, short, value = self.gauge
        design = self.design(x)
        return np.array([hexagon_radius_squared(design[long], design[short]) - value**2])

    def gauge_jacobian(self, x) -> np.ndarray:
        long, short, _ = self.gauge
        design = self.design(x)
        row = np.zeros((1, self.width))
        for index, derivative in zip((long, short), hexagon_radius_squared_gradient(design[long], design[short])):
            if index in self.free:
                row[0, self.free.index(index)] = derivative
        return row

    def constraints(self) -> list[dict]:
        """scipy's constraint dicts: the rows, then the gauge."""
        out = [{"type": "ineq", "fun": lambda x: self.values(x)["g"], "jac": lambda x: self.derivatives(x)["jac"]}]
        if self.gauge is not None:
            out.append({"type": "eq", "fun": self.gauge_row, "jac": self.gauge_jacobian})
        return out


def _finite_copy(array: np.ndarray) -> np.ndarray:
    """A copy of `array` with nan as 0 and +-inf as the largest finite floats (numpy's nan_to_num)."""
    return array.copy() if np.isfinite(array).all() else np.nan_to_num(array)
