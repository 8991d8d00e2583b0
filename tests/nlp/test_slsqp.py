"""SLSQP on a CasADi NLP (nlp/slsqp.py): optima derived by hand, statuses, counts."""

import casadi as ca
import numpy as np
import pytest

from stewart_opt.nlp.solvers.slsqp import SUCCEEDED, SlsqpSolver

x = ca.MX.sym("x", 2)
p = ca.MX.sym("p")
# min (x0 - p)^2 + (x1 - 2)^2  s.t.  x0 + x1 = 1,  x0 - x1 <= 0.5
NLP = {"x": x, "p": p, "f": (x[0] - p) ** 2 + (x[1] - 2) ** 2, "g": ca.vertcat(x[0] + x[1], x[0] - x[1])}
ROWS = {"lbg": [1.0, -np.inf], "ubg": [1.0, 0.5]}


def _solve(lbx=(-np.inf, -np.inf), ubx=(np.inf, np.inf), p_value=3.0, rows=ROWS):
    solver = SlsqpSolver(NLP)
    out = solver(x0=[0.0, 0.0], lbx=list(lbx), ubx=list(ubx), p=[p_value], **rows)
    return np.array(out["x"]).ravel(), float(out["f"]), solver.stats()


def test_an_active_row_and_an_equality():
    # on the line x0 + x1 = 1 the cost (x0 - 3)^2 + (x0 + 1)^2 falls toward x0 = 1, until
    # x0 - x1 = 0.5 stops it: x = (0.75, 0.25), f = 2.25^2 + 1.75^2
    solution, value, stats = _solve()
    np.testing.assert_allclose(solution, [0.75, 0.25], atol=1e-8)
    assert value == pytest.approx(2.25**2 + 1.75**2, rel=1e-10)
    assert stats["return_status"] == SUCCEEDED and stats["success"]
    assert stats["iter_count"] >= 1 and stats["n_call_nlp_g"] >= 1 and stats["n_call_nlp_f"] >= 1


def test_an_active_bound_and_the_parameter():
    # x1 >= 0.3 binds first: x = (0.7, 0.3); with p = 0 the line's optimum x0 = -0.5 is free
    solution, _, _ = _solve(lbx=(-np.inf, 0.3))
    np.testing.assert_allclose(solution, [0.7, 0.3], atol=1e-8)
    solution, value, _ = _solve(p_value=0.0)
    # (x0)^2 + (x0 + 1)^2 is least at x0 = -0.5, where x0 - x1 = -2 <= 0.5
    np.testing.assert_allclose(solution, [-0.5, 1.5], atol=1e-8)
    assert value == pytest.approx(0.5, rel=1e-10)


def test_an_infeasible_problem_is_a_status_not_an_exception():
    solution, _, stats = _solve(ubx=(0.4, 0.4))  # x0 + x1 <= 0.8 < 1
    assert stats["return_status"].startswith("SLSQP_Failed") and not stats["success"]
    assert np.all(solution <= 0.4 + 1e-12)  # returned inside the bounds


def test_the_iteration_limit_is_reported():
    solver = SlsqpSolver(NLP, {"maxiter": 1})
    solver(x0=[0.0, 0.0], lbx=[-np.inf] * 2, ubx=[np.inf] * 2, p=[3.0], **ROWS)
    assert solver.stats()["return_status"].startswith("SLSQP_Failed_9")


def test_the_config_key_chooses_the_first_solver():
    from dataclasses import replace
    from pathlib import Path

    from stewart_opt.nlp.workspace.solver import WorkspaceSolver
    from stewart_opt.study.config.run_config import load_config

    config = load_config(Path(__file__).resolve().parents[2] / "configs" / "workspace_demo.yaml")
    assert config.workspace_solver == "slsqp" and "workspace_solver" not in config.to_dict()
    ipopt = replace(config, workspace_solver="ipopt")
    assert ipopt.to_dict()["workspace_solver"] == "ipopt"
    for cost, form in (("worst_condition_number", "rows"), ("conditioning_index", "direct")):
        # the active rows first (these limits have them), then IPOPT's attempts on the form
        attempts = WorkspaceSolver.from_config(config, cost).attempts
        assert attempts[0] == ("active", "slsqp") and attempts[1] == (form, "exact")
        assert all(attempt[1] != "slsqp" for attempt in WorkspaceSolver.from_config(ipopt, cost).attempts)
    # leg clearance has no active rows: SLSQP goes through CasADi on the form
    clearance = replace(config, constraints=replace(config.constraints, leg_clearance=0.05))
    assert WorkspaceSolver.from_config(clearance, "worst_condition_number").attempts[0] == ("rows", "slsqp")
