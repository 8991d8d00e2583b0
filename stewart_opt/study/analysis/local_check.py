"""Is a design a local optimum of a cost? First-order and perturbation checks on the SVD cost.

Both checks use only the SVD of M (no NLP), so they also hold where the cost is not smooth:
- first order: one-sided difference quotients along every feasible coordinate direction
  (+e_i, and -e_i unless the variable sits at its lower bound 0), a non-smooth analogue of a
  projected gradient; an improving rate beyond `rate_tol` is a descent direction;
- perturbation: the best of `samples` random feasible perturbations of relative size `radius`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...model.design import DESIGN_NAMES
from ...model.indices import evaluate_design
from ...nlp.costs import get_cost

STEP = 1e-6


@dataclass(frozen=True)
class LocalCheck:
    cost: str
    value: float
    best_rate: float  # most improving one-sided rate (per unit length); > 0 means improving
    best_direction: str  # e.g. "+zp"
    perturbation_gain: float  # best relative improvement among the random perturbations
    is_local_optimum: bool

    def to_json(self) -> dict:
        return dict(self.__dict__)


def _cost_value(cost, design: np.ndarray) -> float:
    indices = evaluate_design(np.maximum(design, 0.0))
    if indices.sigma_M is None or indices.singular:
        return np.inf if cost.sense == "minimise" else -np.inf
    return cost.value(indices.sigma_M)


def check_local_optimum(
    design,
    cost_name: str,
    rate_tol: float = 1e-3,
    gain_tol: float = 1e-6,
    radius: float = 1e-3,
    samples: int = 400,
    seed: int = 0,
) -> LocalCheck:
    """First-order and perturbation tests of `design` (5,) for `cost_name` (tolerances relative)."""
    cost = get_cost(cost_name)
    design = np.asarray(design, dtype=float)
    sign = 1.0 if cost.sense == "minimise" else -1.0  # improvement = sign * (f0 - f)
    f0 = _cost_value(cost, design)
    best_rate, best_direction = -np.inf, ""
    for i, name in enumerate(DESIGN_NAMES):
        for direction in (1.0, -1.0):
            if direction < 0 and design[i] < STEP:
                continue  # the lower bound 0 (Eq. 16) is active
            trial = design.copy()
            trial[i] += direction * STEP
            rate = sign * (f0 - _cost_value(cost, trial)) / STEP
            if rate > best_rate:
                best_rate, best_direction = rate, f"{'+' if direction > 0 else '-'}{name}"
    rng = np.random.default_rng(seed)
    scale = radius * max(np.abs(design).max(), 1e-12)
    gain = -np.inf
    for _ in range(samples):
        trial = np.maximum(design + rng.normal(0.0, scale, design.size), 0.0)
        gain = max(gain, sign * (f0 - _cost_value(cost, trial)) / abs(f0))
    local = best_rate <= rate_tol * abs(f0) and gain <= gain_tol
    return LocalCheck(cost_name, float(f0), float(best_rate), best_direction, float(gain), bool(local))
