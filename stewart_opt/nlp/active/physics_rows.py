"""The physical rows of an active-rows NLP: leg forces and the first frequency at chosen poses.

Each row is >= 0 for scipy's SLSQP; per pose k, load case c and leg i, with
phi_F(f) = log(1 + (f / F)^2) (force_epigraph):

- worst_leg_force (cost, epigraph e minimised, F0 a leg's share of the weight): e - phi_F0(f_kci),
  the worst |f_i| being F0 sqrt(e^e - 1) (force_from_epigraph);
- lowest_natural_frequency (cost, epigraph e = log mu, maximised): log mu_k - e;
- the leg-force limit |f| <= F: log 2 - phi_F(f_kci), exactly |f_kci| <= F;
- the frequency limit f_1 >= f_min: log mu_k - log mu_min (mu_min the limit's mu).

Why phi: it grows as 2 log |f| where |f| >> F, so the rows of a start whose forces are tens of
times the limit linearise as the log cond rows do, and its slope 2 f / (F^2 + f^2) is at most
1 / F through f = 0, where log |f| would make a slack row's linearisation cut SLSQP's step.
Measured against the signed rows 1 -+ f / F and t -+ f / F0 (one row per sign): the same
optima; configs/datasheet_h840.yaml's median solves 17.8 -> 8.0 ms (worst cond), 13.7 -> 9.5 ms
(worst force), 9.2 -> 7.0 ms (lowest frequency), the demo sheet's 8.0 -> 7.5, 4.8 -> 4.5,
10.9 -> 10.0 ms; log(F^2) - log(f^2 + (1e-6 F)^2) instead took two of the demo's random starts
from 23 to 60-72 iterations.

Values and gradients from physics_arrays.PhysicsArrays, one batch for every physical pose of the
NLP (the cost's, the force limit's and the frequency limit's, in that order).
"""

from __future__ import annotations

import math

import numpy as np

from ..costs.registry import REGISTRY
from .physics_arrays import PhysicsArrays, PhysicsState
from .pose_arrays import PoseBatch


def force_epigraph(forces, scale: float) -> np.ndarray:
    """log(1 + (f / scale)^2), elementwise: increasing in |f|, about 2 log |f| where |f| >> scale and
    smooth through f = 0 (its slope bounded by 1 / scale), the form of the force rows."""
    return np.log1p((np.asarray(forces) / scale) ** 2)


def force_from_epigraph(epigraph: float, scale: float) -> float:
    """|f| (N) whose force_epigraph is `epigraph`: scale sqrt(e^epigraph - 1)."""
    return float(scale * math.sqrt(max(math.expm1(epigraph), 0.0)))


def _log_slope(forces: np.ndarray, scale: float) -> np.ndarray:
    """d force_epigraph / d f = 2 f / (scale^2 + f^2) (any shape)."""
    return 2 * forces / (scale**2 + forces**2)


def physical_cost(name: str) -> bool:
    """Whether `name` is a registered cost on the physical indices (registry kind "physical_blocks")."""
    entry = REGISTRY.get(name)
    return entry is not None and entry.physical


def physical_index(name: str | None) -> str | None:
    """The physical index ("leg_force" or "natural_frequency") the cost `name` is on, or None."""
    entry = REGISTRY.get(name) if name is not None else None
    return entry.index if entry is not None else None


class PhysicalRows:
    """The physical rows of one NLP: cost rows at `cost_poses` (K, 6) when `cost_name` is a cost on
    the physical indices, limit rows at `force_poses` (F, 6) (with force_max N) and `frequency_poses`
    (W, 6) (with mu_min), offsets in the NLP's unit."""

    def __init__(self, arrays: PhysicsArrays, cost_name, cost_poses, force_poses, frequency_poses, force_max, mu_min):
        self.arrays, self.cost_name = arrays, cost_name if physical_cost(cost_name) else None
        self.force_max, self.mu_min = force_max, mu_min
        cost_poses = np.zeros((0, 6)) if self.cost_name is None else np.asarray(cost_poses).reshape(-1, 6)
        force_poses = np.zeros((0, 6)) if force_max is None else np.asarray(force_poses).reshape(-1, 6)
        frequency_poses = np.zeros((0, 6)) if mu_min is None else np.asarray(frequency_poses).reshape(-1, 6)
        self.counts = (len(cost_poses), len(force_poses), len(frequency_poses))
        self.batch = PoseBatch(np.vstack([cost_poses, force_poses, frequency_poses]))
        per_force_pose = 6 * len(arrays.cases)
        self.index = physical_index(self.cost_name)
        self.cost_rows = self.counts[0] * (per_force_pose if self.index == "leg_force" else 1)
        self.limit_rows = self.counts[1] * per_force_pose + self.counts[2]
        from ..costs.physics_costs import nominal_force  # physics_costs imports the cost registry, which imports this

        self.nominal = nominal_force(arrays.physics)
        # which poses need forces and which mu: the cost's as its kind, then each limit's own
        k, f, w = self.counts
        force_cost = self.index == "leg_force"
        self.wanted = (
            np.r_[np.full(k, force_cost), np.ones(f, bool), np.zeros(w, bool)],
            np.r_[np.full(k, not force_cost), np.zeros(f, bool), np.ones(w, bool)],
        )

    def values(self, design, epigraph):
        """(cost rows (R,), limit rows (L,), the PhysicsState that `jacobians` takes at the same
        design); a singular pose's rows -inf (the caller marks them violated)."""
        state = self.arrays.state(design, self.batch, self.wanted)
        k, f, _ = self.counts
        cost_g = np.zeros(0)
        if self.cost_name is not None and self.index == "leg_force":  # e - phi_F0(f) >= 0
            cost_g = epigraph - force_epigraph(state.forces[:k], self.nominal).ravel()
        elif self.cost_name is not None:  # log mu - e >= 0
            cost_g = _logs(state.mu[:k]) - epigraph
        parts = []
        if f:  # log 2 - log(1 + (f / F)^2) >= 0: |f| <= F
            parts.append((math.log(2.0) - force_epigraph(state.forces[k : k + f], self.force_max)).ravel())
        if self.counts[2]:
            parts.append(_logs(state.mu[k + f :]) - np.log(self.mu_min))
        return cost_g, np.concatenate(parts) if parts else np.zeros(0), state

    def jacobians(self, design, state: PhysicsState, free: list[int]):
        """(cost rows' Jacobian (R, p), limit rows' (L, p)) from `values`' state; a singular
        pose's rows zero."""
        p = len(free)
        numbers = self.arrays.derivatives(design, self.batch, state, free)
        k, f, _ = self.counts
        cost_jac = np.zeros((0, p))
        if self.cost_name is not None and self.index == "leg_force":
            cost_jac = -(_log_slope(numbers.forces[:k], self.nominal)[..., None] * numbers.dforces[:k]).reshape(-1, p)
        elif self.cost_name is not None:
            cost_jac = _log_gradients(numbers.mu[:k], numbers.dmu[:k])
        parts = []
        if f:
            slope = _log_slope(numbers.forces[k : k + f], self.force_max)
            parts.append(-(slope[..., None] * numbers.dforces[k : k + f]).reshape(-1, p))
        if self.counts[2]:
            parts.append(_log_gradients(numbers.mu[k + f :], numbers.dmu[k + f :]))
        return cost_jac, np.vstack(parts) if parts else np.zeros((0, p))


def _logs(mu: np.ndarray) -> np.ndarray:
    """log mu (K,); -inf where mu <= 0."""
    positive = mu > 0
    return np.where(positive, np.log(np.where(positive, mu, 1.0)), -np.inf)


def _log_gradients(mu: np.ndarray, dmu: np.ndarray) -> np.ndarray:
    """The gradient (K, p) of log mu from dmu (K, p); 0 where mu <= 0."""
    positive = mu > 0
    return np.where(positive[:, None], dmu / np.where(positive, mu, 1.0)[:, None], 0.0)
