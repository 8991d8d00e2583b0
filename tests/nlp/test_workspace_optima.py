"""The worst-case optima of workspace_demo and workspace_box on the active rows and in the rows
form (SLSQP and IPOPT) equal those of the slack-factor form before them (commit df0f701,
`stewart-opt run` on both configs: the best value of each cost over the config's five starts)
to 1e-7 relative, each verified by SVD over its samples and verify grid; dropping an active
pose from the NLP makes the check fail."""

import copy
from pathlib import Path

import numpy as np
import pytest

from stewart_opt.model.design import DESIGN_NAMES
from stewart_opt.model.workspace_indices import evaluate_over_poses
from stewart_opt.nlp.formulations import extreme_rows
from stewart_opt.nlp.workspace.solver import WorkspaceSolver
from stewart_opt.study.config.run_config import load_config

CONFIGS = Path(__file__).resolve().parents[2] / "configs"
#: (config, cost, a start that reached the best there) -> the slack form's best value
PREVIOUS = {
    ("workspace_demo", "worst_condition_number", "wide_base"): 3.9093992667889954,
    ("workspace_demo", "worst_min_singular_value", "tall"): 0.4562689820492803,
    ("workspace_box", "worst_condition_number", "wide_base"): 3.102723568368370,
    ("workspace_box", "worst_min_singular_value", "wide_base"): 0.5635491753196588,
}


@pytest.fixture(scope="module")
def solvers():
    out = {}
    for name, cost, _ in PREVIOUS:
        config = load_config(CONFIGS / f"{name}.yaml")
        out[name, cost] = (config, WorkspaceSolver.from_config(config, cost))
    return out


def _check(config, solver, result, expected):
    """The result is verified, its value is `expected` to 1e-7 and is the SVD value over the
    samples and the verify grid (an independent evaluation of the returned design)."""
    assert result.success, result
    assert abs(result.objective - expected) <= 1e-7 * abs(expected), (result.objective, expected)
    design = np.array([result.design[n] for n in DESIGN_NAMES])
    indices = evaluate_over_poses(design, np.vstack([solver.samples, solver.verify]), config.three_points)
    value = indices.worst_cond_M if result.cost == "worst_condition_number" else indices.worst_min_sigma_M
    assert abs(value - expected) <= 1e-7 * abs(expected), (value, expected)


def _start(config, name):
    return next(s for s in config.starts if s.name == name)


#: SLSQP on the active rows (the default first attempt), SLSQP on the rows form (the first
#: attempt with leg clearance) and IPOPT on it (the first with workspace_solver: ipopt)
ATTEMPTS = [("active", "slsqp"), ("rows", "slsqp"), ("rows", "exact")]


@pytest.mark.parametrize("attempt", ATTEMPTS, ids="-".join)
@pytest.mark.parametrize("key", list(PREVIOUS), ids=lambda k: f"{k[0]}-{k[1]}")
def test_optimum_equals_the_slack_forms(solvers, key, attempt):
    # each attempt alone reaches the slack form's optimum
    config, solver = solvers[key[:2]]
    start = _start(config, key[2])
    assert solver.attempts[0] == ATTEMPTS[0]
    _check(config, solver, solver._solve_attempt(start.design, start.name, attempt), PREVIOUS[key])


def _worst_poses(config, solver, key):
    """The samples within 1e-7 of the worst cond(M) at the optimum from key's start (N >= 2, 6)."""
    start = _start(config, key[2])
    design = np.array([solver.solve(start.design, start.name).design[n] for n in DESIGN_NAMES])
    cond = evaluate_over_poses(design, solver.samples, config.three_points).cond_M
    active = solver.samples[cond >= cond.max() * (1 - 1e-7)].copy()
    assert len(active) >= 2
    active[:, :3] /= solver._first.scale  # the NLP's offsets are in its unit
    return start, active


def test_a_dropped_active_pose_fails_the_check_of_the_active_rows(solvers, monkeypatch):
    # the mutation: the NLP leaves out the rows of the poses that decide the cost at the
    # optimum while the exchange counts them as in its set (so it does not add them again)
    from stewart_opt.nlp.active import active_rows
    from stewart_opt.nlp.formulations.pose_sets import members

    key = ("workspace_box", "worst_condition_number", "wide_base")
    config, solver = solvers[key[:2]]
    start, active = _worst_poses(config, solver, key)
    real = active_rows.ActiveNLP

    def dropped(cost, arrays, limits, rows, *rest):
        kept = copy.copy(rows)
        kept.cost = rows.cost[~members(rows.cost, active)]
        return real(cost, arrays, limits, kept, *rest)

    monkeypatch.setattr(active_rows, "ActiveNLP", dropped)
    result = solver._solve_attempt(start.design, start.name, ATTEMPTS[0])
    with pytest.raises(AssertionError):
        _check(config, solver, result, PREVIOUS[key])


def test_a_dropped_active_pose_fails_the_check(solvers, monkeypatch):
    # the mutation: the poses that decide the cost at the optimum (worst cond(M) within 1e-7 of
    # the largest, a mirror pair and more) are left out of the rows form's NLP, their rows
    # replaced by the best row; the exchange method does not add poses already in its set
    key = ("workspace_box", "worst_condition_number", "wide_base")
    config, solver = solvers[key[:2]]
    start, active = _worst_poses(config, solver, key)
    original = extreme_rows.ExtremeRows._evaluate

    def dropped(self, design, offsets, order=2):
        parts = original(self, design, offsets, order)
        value, gradient, hessian = (None if part is None else np.array(part) for part in parts)
        poses = offsets.reshape(-1, 6)
        gone = np.any(np.all(np.abs(poses[:, None, :] - active[None]) < 1e-12, axis=2), axis=1)
        if gone.any() and not gone.all():
            best = int(np.flatnonzero(~gone)[np.argmin(value[~gone])])
            value[gone], gradient[gone] = value[best], gradient[best]
            if hessian is not None:
                stacked = hessian.reshape(5, self.count, 5)
                stacked[:, gone] = stacked[:, [best]]
                hessian = stacked.reshape(5 * self.count, 5)
        return [value, gradient, hessian]

    monkeypatch.setattr(extreme_rows.ExtremeRows, "_evaluate", dropped)
    solver = WorkspaceSolver.from_config(config, key[1])  # its callbacks bind the mutated method
    result = solver._solve_attempt(start.design, start.name, ("rows", "slsqp"))
    with pytest.raises(AssertionError):
        _check(config, solver, result, PREVIOUS[key])


def test_the_slack_fallback_is_still_needed(monkeypatch):
    # an unconstrained box (x, y, z +-0.15, roll +-8 deg): from this start the exact Hessian of
    # the rows form wanders to a near-singular design (sigma_min 0.068, unverified after the
    # last round); the slack form reaches the optimum (the limited-memory rows attempt that once
    # came between them reached it too, and was removed: docs/formulation.md, "Fallbacks: measured")
    from stewart_opt.model.workspace import Workspace
    from stewart_opt.nlp.workspace import attempts

    box = Workspace(
        translation={"x": (-0.15, 0.15), "y": (-0.15, 0.15), "z": (-0.15, 0.15)},
        rotation_deg={"roll": (-8, 8)},
        verify_grid=3,
    )
    start = [2.0, 0.5, 1.5, 0.5, 1.2]
    with monkeypatch.context() as patch:
        patch.setattr(attempts, "ATTEMPTS", attempts.ATTEMPTS[:1])  # the rows form alone
        alone = WorkspaceSolver("worst_min_singular_value", box, solver="ipopt")
        assert alone.attempts == (("rows", "exact"),)
        assert not alone.solve(start, "s0").success
    solver = WorkspaceSolver("worst_min_singular_value", box, solver="ipopt")
    assert solver.attempts == (("rows", "exact"), ("slack", "exact"))
    result = solver.solve(start, "s0")
    assert result.success and result.attempts == 2
    # the slack form's value from this start (df0f701): 0.5934108125616252
    assert abs(result.objective - 0.5934108125616252) <= 1e-7 * 0.5934108125616252
    # SLSQP on the active rows (the default first attempt) and on the rows form reach it
    # without a fallback
    first = WorkspaceSolver("worst_min_singular_value", box)
    assert first.attempts[0] == ATTEMPTS[0]
    for attempt in ATTEMPTS[:2]:
        direct = first._solve_attempt(start, "s0", attempt)
        assert direct.success and abs(direct.objective - result.objective) <= 1e-7 * result.objective, (attempt, direct)
