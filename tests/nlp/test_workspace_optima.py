"""The worst-case optima of workspace_demo and workspace_box in the rows form equal those of
the slack-factor form before it (commit df0f701, `stewart-opt run` on both configs: the best
value of each cost over the config's five starts) to 1e-7 relative, each verified by SVD over
its samples and verify grid; dropping an active pose from the NLP makes the check fail."""

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from stewart_opt.model.design import DESIGN_NAMES
from stewart_opt.model.workspace_indices import evaluate_over_poses
from stewart_opt.nlp import extreme_rows
from stewart_opt.nlp.exchange import WorkspaceSolver
from stewart_opt.study.config import load_config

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
        ipopt = replace(config, workspace_solver="ipopt")
        out[name, cost, "ipopt"] = (ipopt, WorkspaceSolver.from_config(ipopt, cost))
    return out


def _check(config, solver, result, expected):
    """The result is verified, its value is `expected` to 1e-7 and is the SVD value over the
    samples and the verify grid (an independent evaluation of the returned design)."""
    assert result.success, result
    assert abs(result.fun - expected) <= 1e-7 * abs(expected), (result.fun, expected)
    design = np.array([result.x[n] for n in DESIGN_NAMES])
    indices = evaluate_over_poses(design, np.vstack([solver.samples, solver.verify]), config.three_points)
    value = indices.worst_cond_M if result.cost == "worst_condition_number" else indices.worst_min_sigma_M
    assert abs(value - expected) <= 1e-7 * abs(expected), (value, expected)


def _start(config, name):
    return next(s for s in config.starts if s.name == name)


@pytest.mark.parametrize("solver_name", ["slsqp", "ipopt"])
@pytest.mark.parametrize("key", list(PREVIOUS), ids=lambda k: f"{k[0]}-{k[1]}")
def test_optimum_equals_the_slack_forms(solvers, key, solver_name):
    # SLSQP (the default first attempt) and IPOPT alone reach the same optimum on the rows form
    config, solver = solvers[key[:2] + (("ipopt",) if solver_name == "ipopt" else ())]
    start = _start(config, key[2])
    result = solver.solve(start.design, start.name)
    assert result.attempts == 1, "the rows form alone reaches it"
    assert solver.attempts[0] == ("rows", "slsqp" if solver_name == "slsqp" else "exact")
    _check(config, solver, result, PREVIOUS[key])


def test_a_dropped_active_pose_fails_the_check(solvers, monkeypatch):
    # the mutation: the poses that decide the cost at the optimum (worst cond(M) within 1e-7 of
    # the largest, a mirror pair and more) are left out of the NLP, their rows replaced by the
    # best row; the exchange method does not add poses already in its set, and the fallbacks
    # are dropped too
    key = ("workspace_box", "worst_condition_number", "wide_base")
    config, solver = solvers[key[:2]]
    start = _start(config, key[2])
    design = np.array([solver.solve(start.design, start.name).x[n] for n in DESIGN_NAMES])
    cond = evaluate_over_poses(design, solver.samples, config.three_points).cond_M
    active = solver.samples[cond >= cond.max() * (1 - 1e-7)].copy()
    active[:, :3] /= solver._first.scale  # the NLP's offsets are in its unit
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
    monkeypatch.setattr(solver, "attempts", solver.attempts[:1])
    assert len(active) >= 2
    result = solver.solve(start.design, start.name)
    with pytest.raises(AssertionError):
        _check(config, solver, result, PREVIOUS[key])


def test_the_limited_memory_fallback_is_still_needed():
    # an unconstrained box (x, y, z +-0.15, roll +-8 deg): from this start the exact Hessian of
    # the rows form wanders to a near-singular design (sigma_min 0.068, unverified after the
    # last round); the limited-memory attempt reaches the slack form's optimum
    from stewart_opt.model.workspace import Workspace

    box = Workspace(
        translation={"x": (-0.15, 0.15), "y": (-0.15, 0.15), "z": (-0.15, 0.15)},
        rotation_deg={"roll": (-8, 8)},
        verify_grid=3,
    )
    solver = WorkspaceSolver("worst_min_singular_value", box, solver="ipopt")
    start = [2.0, 0.5, 1.5, 0.5, 1.2]
    assert not solver._solve_attempt(start, "s0", solver.attempts[0]).success
    result = solver.solve(start, "s0")
    assert result.success and result.attempts == 2
    # the slack form's value from this start (df0f701): 0.5934108125616252
    assert abs(result.fun - 0.5934108125616252) <= 1e-7 * 0.5934108125616252
    # SLSQP on the rows form (the default first attempt) reaches it without a fallback
    first = WorkspaceSolver("worst_min_singular_value", box)
    direct = first._solve_attempt(start, "s0", first.attempts[0])
    assert first.attempts[0] == ("rows", "slsqp") and direct.success
    assert abs(direct.fun - result.fun) <= 1e-7 * result.fun
