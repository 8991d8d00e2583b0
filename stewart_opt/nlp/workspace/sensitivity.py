"""Which limits bind at a workspace optimum and what relaxing each would buy: d best / d limit.

The workspace NLPs are min over x of t with rows c_p(x) <= t (the cost at each pose p, the
epigraph of a worst-case cost) and g_k(x) <= 0 (each limit at each pose, the design's bounds and
base radius), and the gauge h(x) = 0. At the optimum the multipliers solve
    sum_p mu_p grad c_p + sum_k lambda_k grad g_k + nu grad h = 0,  sum_p mu_p = 1,
mu, lambda >= 0 on the active rows, and d best / d limit_k = -lambda_k for an upper limit (+ for
a lower one). The SLSQP solve on the active rows keeps its own scaled and exchanged rows, so the
multipliers are recovered here from this KKT system at the returned design: the active rows and
their gradients from the model's own numbers (central differences of the verified per-pose
values over the pool), the multipliers by non-negative least squares (`residual` says how well
they satisfy it). Each is reported per unit of its limit: per design unit of length (the caller
converts to mm), per degree, per N, per Hz, per unit of stroke ratio.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...model.design import DESIGN_NAMES, hexagon_radius
from ...model.physics import Physics
from ...model.workspace_indices import evaluate_over_poses
from ...model.workspace_physics import physics_over_poses

#: A row is active within this relative distance of its limit (or of the worst cost value).
ACTIVE_RTOL = 1e-5
#: Central-difference step, relative to the design's size.
STEP_RTOL = 1e-6
#: The costs whose per-pose rows are known here: (sense, per-pose value).
COSTS = ("worst_condition_number", "worst_min_singular_value", "worst_leg_force", "lowest_natural_frequency")


@dataclass(frozen=True)
class Binding:
    """One active limit: name (e.g. 'a2 lower', 'joint_angle_deg.platform'), its value, its kind
    ('length', 'deg', 'N', 'Hz', '1'), d best / d limit per unit of it, the multiplier and
    the number of active rows it has."""

    limit: str
    value: float
    kind: str
    d_best_d_limit: float
    multiplier: float
    rows: int


def _cost_rows(cost: str, design, offsets, physics: Physics | None) -> np.ndarray:
    """The cost per row, written so that the worst case is the largest (minimised: t >= c_p)."""
    if cost in ("worst_condition_number", "worst_min_singular_value"):
        indices = evaluate_over_poses(design, offsets, clearance=False)
        return indices.cond_M if cost == "worst_condition_number" else -indices.min_sigma_M
    over = physics_over_poses(design, offsets, physics)
    if cost == "worst_leg_force":
        return np.abs(over.leg_forces_N).ravel()
    return -over.first_frequency


def _limit_rows(design, offsets, constraints, physical: dict, physics: Physics | None, pairs) -> dict:
    """name -> (values (R,), limit, +1 upper / -1 lower, kind): each limit's rows at the design."""
    rows: dict = {}
    needs_clearance = getattr(constraints, "leg_clearance", None) is not None
    indices = evaluate_over_poses(design, offsets, clearance=needs_clearance)
    if constraints is not None:
        if constraints.leg_length is not None:
            rows["leg_length.min"] = (indices.leg_lengths.ravel(), constraints.leg_length[0], -1, "length")
            rows["leg_length.max"] = (indices.leg_lengths.ravel(), constraints.leg_length[1], +1, "length")
        if constraints.stroke_ratio is not None:
            # each leg's ratio between the poses of its longest and shortest length at the optimum
            legs = indices.leg_lengths
            ratio = legs[pairs[1], np.arange(6)] / legs[pairs[0], np.arange(6)]
            rows["stroke_ratio"] = (ratio, constraints.stroke_ratio, +1, "1")
        base, platform = constraints.joint_angle_deg or (None, None)
        if base is not None:
            rows["joint_angle_deg.base"] = (indices.base_angle_deg.ravel(), base, +1, "deg")
        if platform is not None:
            rows["joint_angle_deg.platform"] = (indices.platform_angle_deg.ravel(), platform, +1, "deg")
        if constraints.base_radius_max is not None:
            radius = np.array([hexagon_radius(design[0], design[1])])
            rows["base_radius.max"] = (radius, constraints.base_radius_max, +1, "length")
        if needs_clearance:
            rows["leg_clearance"] = (indices.clearance, constraints.leg_clearance, -1, "length")
    if physical.get("leg_force_N") is not None or physical.get("natural_frequency_hz") is not None:
        over = physics_over_poses(design, offsets, physics)
        if physical.get("leg_force_N") is not None:
            rows["leg_force_N.max"] = (np.abs(over.leg_forces_N).ravel(), physical["leg_force_N"], +1, "N")
        if physical.get("natural_frequency_hz") is not None:
            frequencies = over.first_frequency
            rows["natural_frequency_hz.min"] = (frequencies, physical["natural_frequency_hz"], -1, "Hz")
    return rows


def binding_limits(
    cost: str,
    design,
    offsets,
    variables: dict,
    gauge=None,
    constraints=None,
    physical: dict | None = None,
    physics: Physics | None = None,
) -> tuple[list[Binding], float]:
    """([Binding] of the active limits, the KKT residual relative to the cost's gradient) at the
    optimum `design` (5,) of `cost` over offsets (N, 6) (radians). variables: name -> object with
    lower, upper (the design's bounds); gauge: with kind, value and radius(design) (None: none);
    constraints: with leg_length, stroke_ratio, joint_angle_deg, base_radius_max, leg_clearance
    (None: none); physical: {'leg_force_N': max, 'natural_frequency_hz': min} (None: none).
    Raises ValueError for a cost this does not know (COSTS)."""
    if cost not in COSTS:
        raise ValueError(f"sensitivities are computed for the worst-case costs {', '.join(COSTS)}, not {cost}")
    design = np.asarray(design, dtype=float)
    offsets = np.asarray(offsets, dtype=float).reshape(-1, 6)
    physical = dict(physical or {})
    free = [i for i, name in enumerate(DESIGN_NAMES) if variables[name].lower != variables[name].upper]
    lengths = evaluate_over_poses(design, offsets, clearance=False).leg_lengths
    pairs = (np.argmin(lengths, axis=0), np.argmax(lengths, axis=0))
    step = STEP_RTOL * max(1.0, float(np.max(np.abs(design))))

    def gradient(function) -> np.ndarray:
        """d function / d x_free (R, F) by central differences."""
        columns = []
        for i in free:
            up, down = design.copy(), design.copy()
            up[i] += step
            down[i] -= step
            columns.append((function(up) - function(down)) / (2 * step))
        return np.stack(columns, axis=-1)

    values = _cost_rows(cost, design, offsets, physics)
    worst = float(np.max(values))
    cost_active = np.flatnonzero(values >= worst - ACTIVE_RTOL * max(1.0, abs(worst)))
    columns = [gradient(lambda d: _cost_rows(cost, d, offsets, physics)[cost_active])]
    names, kinds, limits, signs, counts = [], [], [], [], []

    def add(name, value, sign, kind, grad):
        names.append(name)
        kinds.append(kind)
        limits.append(value)
        signs.append(sign)
        counts.append(len(grad))
        columns.append(sign * grad)

    rows = _limit_rows(design, offsets, constraints, physical, physics, pairs)
    for name, (row_values, limit, sign, kind) in rows.items():
        active = np.flatnonzero(np.abs(row_values - limit) <= ACTIVE_RTOL * max(1.0, abs(limit)))
        if not len(active):
            continue

        def rows_of(d, name=name, active=active):
            return _limit_rows(d, offsets, constraints, physical, physics, pairs)[name][0][active]

        add(name, limit, sign, kind, gradient(rows_of))
    for column, i in enumerate(free):
        name, variable = DESIGN_NAMES[i], variables[DESIGN_NAMES[i]]
        unit = np.zeros((1, len(free)))
        unit[0, column] = 1.0
        for bound, sign, label in ((variable.lower, -1, "lower"), (variable.upper, +1, "upper")):
            if math.isfinite(bound) and abs(design[i] - bound) <= ACTIVE_RTOL * max(1.0, abs(bound)):
                add(f"{name} {label}", bound, sign, "length", unit)
    # the gauge: an equality, its multiplier of either sign
    gauge_column = None
    if gauge is not None and getattr(gauge, "kind", "none") != "none":
        gauge_column = gradient(lambda d: np.array([gauge.radius(d)]))
    matrix = np.vstack(columns).T  # (F, rows)
    epigraph = np.concatenate([np.ones(len(cost_active)), np.zeros(matrix.shape[1] - len(cost_active))])
    system = np.vstack([matrix, epigraph])
    lower = np.zeros(system.shape[1])
    if gauge_column is not None:
        system = np.hstack([system, np.concatenate([gauge_column[0], [0.0]])[:, None]])
        lower = np.append(lower, -np.inf)
    target = np.concatenate([np.zeros(len(free)), [1.0]])
    from scipy.optimize import lsq_linear

    solution = lsq_linear(system, target, bounds=(lower, np.inf), method="bvls")
    scale = max(1.0, float(np.max(np.abs(columns[0])))) if len(columns[0]) else 1.0
    residual = float(np.linalg.norm(system @ solution.x - target)) / scale
    multipliers = solution.x[len(cost_active) :]
    bindings, row = [], 0
    # the cost is written as a minimised worst case: a maximised one's best moves the other way
    direction = -1.0 if cost in ("worst_min_singular_value", "lowest_natural_frequency") else 1.0
    for name, kind, limit, sign, count in zip(names, kinds, limits, signs, counts):
        multiplier = float(np.sum(multipliers[row : row + count]))
        row += count
        # relaxing an upper limit (sign +1) by d lowers the minimised worst case by multiplier d
        bindings.append(Binding(name, float(limit), kind, direction * -sign * multiplier, multiplier, count))
    return bindings, residual
