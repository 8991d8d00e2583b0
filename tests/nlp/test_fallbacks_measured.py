"""The fallbacks the measurement kept (docs/formulation.md, "Fallbacks: measured"), each from a
start that needs it: with the fallback left out the solve fails, with it the solve is verified;
the measurement's records and counts; the removed eigenpair form refused in one line."""

import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import reference
from cli_driver import cli_many

from stewart_opt.bench import fallbacks
from stewart_opt.model.indices import evaluate_design
from stewart_opt.model.workspace import sample_offsets, verify_offsets
from stewart_opt.model.workspace_indices import evaluate_over_poses
from stewart_opt.nlp.problems.problem import build_problem
from stewart_opt.nlp.problems.workspace_problem import build_workspace_problem
from stewart_opt.nlp.workspace.solver import WorkspaceSolver
from stewart_opt.study.config.run_config import load_config

#: bench.neutral.bench_starts(20, 0)'s 14th random start: on configs/workspace_demo.yaml SLSQP on
#: the active rows stops short for worst cond(M) and the conditioning index.
DEMO_START = [2.081585658277806, 0.7586432431109973, 2.837916709418194, 1.2223084710855199, 0.49538678279664267]


def _svd_value(config, cost_name, design):
    """The cost at `design` over samples and verify grid by the model's SVD (numpy), not the NLP."""
    offsets = np.unique(np.vstack([sample_offsets(config.workspace), verify_offsets(config.workspace)]), axis=0)
    indices = evaluate_over_poses(np.asarray(design, dtype=float), offsets, clearance=False)
    if cost_name == "worst_condition_number":
        return float(np.max(indices.cond_M))
    return float(np.mean(1 / indices.cond_M))  # the conditioning index: mean of 1 / cond(M)


@pytest.mark.parametrize(
    "cost_name, fallback", [("worst_condition_number", ("rows", "exact")), ("conditioning_index", ("direct", "exact"))]
)
def test_ipopt_after_the_active_rows_is_needed(cost_name, fallback):
    config = load_config("configs/workspace_demo.yaml")
    solver = WorkspaceSolver.from_config(config, cost_name)
    assert solver.attempts[:2] == (("active", "slsqp"), fallback)
    every = solver.attempts
    solver.attempts = every[:1]  # without the fallback: the active rows alone
    assert not solver.solve(DEMO_START, "wide13").success
    solver.attempts = every
    result = solver.solve(DEMO_START, "wide13")
    assert result.success and result.attempts == 2, result
    # verified against the SVD over samples and grid, independently of the solver's own check
    verified = _svd_value(config, cost_name, result.design_vector)
    assert verified == pytest.approx(result.verified_objective, rel=1e-9)


def test_the_slack_form_after_the_active_rows_is_needed_with_a_leg_clearance():
    # the H-840-like sheet at 25 mm between legs: the active rows verify the clearance but do not
    # impose it, and their optimum breaks it; IPOPT's slack form, where it is a row, meets it
    config = load_config("configs/datasheet_h840.yaml")
    config = replace(config, constraints=replace(config.constraints, leg_clearance=25.0))
    solver = WorkspaceSolver.from_config(config, "worst_leg_force")
    assert solver.attempts == (("active", "slsqp"), ("slack", "exact"))
    start = next(s.design for s in config.starts if s.name == "random000")
    active = solver._solve_attempt(start, "random000", solver.attempts[0])
    assert not active.success and "violated" in active.failure
    result = solver.solve(start, "random000")
    assert result.success and result.attempts == 2, result
    offsets = np.vstack([sample_offsets(config.workspace), verify_offsets(config.workspace)])
    clearance = evaluate_over_poses(result.design_vector, offsets).clearance
    assert float(np.min(clearance)) >= 25.0 * (1 - 1e-6)


def test_the_measurement_records_the_attempt_that_ended_each_solve():
    config = load_config("configs/workspace_demo.yaml")
    config = replace(config, starts=[s for s in config.starts if s.name in ("wide_base", "tall")])
    report = fallbacks.workspace_fallbacks(config, ["worst_condition_number"], wide=14, seed=0)
    entry = report["worst_condition_number"]
    assert entry["attempts"][:2] == [["active", "slsqp"], ["rows", "exact"]]
    records = {r["start"]: r for r in entry["solves"]}
    assert len(records) == 2 + 14
    assert records["wide13"]["attempt"] == 2 and records["wide13"]["tried"] == entry["attempts"][:2]
    assert records["tall"]["attempt"] == 1 and records["tall"]["success"]
    counts = fallbacks.summary(entry["solves"])
    ended = [r["attempt"] for r in entry["solves"] if r["success"]]
    assert counts["verified_on"] == {str(n): ended.count(n) for n in sorted(set(ended))}
    assert counts["starts"] == 16 and counts["verified"] == len(ended)


def test_the_summary_counts_verified_solves_by_attempt_and_failures_by_reason():
    records = [
        {"attempt": 1, "success": True, "failure": None},
        {"attempt": 2, "success": True, "failure": None},
        {"attempt": 1, "success": True, "failure": None},
        {"attempt": 3, "success": False, "failure": "IPOPT did not converge (x)"},
        {"start": "s", "rejected": "start outside the bounds"},
    ]
    assert fallbacks.summary(records) == {
        "starts": 4,
        "rejected": 1,
        "verified": 3,
        "verified_on": {"1": 2, "2": 1},
        "failures": {"IPOPT did not converge (x)": 1},
    }


def test_the_neutral_slack_factor_retry_is_needed(monkeypatch):
    # the paper's example, condition_number, its start random033: IPOPT on Sylvester's minors
    # fails or converges to values the SVD refutes on every setting; the slack-factor NLP, tried
    # after a refuted value, is verified at the SVD's value
    import stewart_opt.nlp.solvers.solve as solve

    config = load_config("configs/paper_fig4.yaml")
    config = replace(config, costs=["condition_number"], starts=[s for s in config.starts if s.name == "random033"])
    record = fallbacks.neutral_fallbacks(config, wide=0)["condition_number"]["solves"][0]
    assert record["success"] and record["ended_on"] == ["alternative", 0]
    assert [form for form, _ in record["tried"][:-1]] == ["minors"] * (len(record["tried"]) - 1)
    assert record["attempts"] == len(record["tried"]) >= 2
    start = config.starts[0].design
    problem = build_problem("condition_number", config.variables, config.three_points, config.gauge)
    with monkeypatch.context() as patch:
        patch.setattr(solve, "_refuted", lambda result: False)  # the slack-factor retry never starts
        assert not solve.Solver(problem, config.ipopt).solve(start, "random033").success
    result = solve.Solver(problem, config.ipopt).solve(start, "random033")
    sigma = reference.singular_values(result.design_vector)  # the tests' own model of M, not the toolbox's
    assert result.success and result.objective == pytest.approx(sigma[0] / sigma[-1], rel=1e-9)


def test_the_removed_eigen_form_is_refused_in_one_line():
    with pytest.raises(ValueError, match="eigenpair form was removed"):
        build_workspace_problem("worst_condition_number", np.zeros((1, 6)), form="eigen")
    with pytest.raises(ValueError, match="eigenpair form was removed"):
        WorkspaceSolver("worst_condition_number", samples=np.zeros((1, 6)), form="eigen")
    [(status, out, err)] = cli_many([["bench", "--workspace", "configs/workspace_demo.yaml", "--form", "eigen"]])
    assert status == 2 and out == "" and len(err.strip().splitlines()) == 1
    assert "--form" in err and "eigenpair form was removed" in err and "valid: rows, slack" in err


def test_the_counting_solver_changes_no_result():
    # guard: the counting solvers change no result (the same record as the plain solver's)
    config = load_config("configs/workspace_demo.yaml")
    plain = WorkspaceSolver.from_config(config, "worst_condition_number").solve(DEMO_START, "wide13")
    counting = fallbacks._CountingWorkspaceSolver.from_config(config, "worst_condition_number")
    counting.tried = []
    counted = counting.solve(DEMO_START, "wide13")
    assert counted.design == plain.design and counted.attempts == plain.attempts
    assert evaluate_design(counted.design_vector).cond_M == evaluate_design(plain.design_vector).cond_M


def test_the_formulation_page_shows_the_measurement_as_measured():
    # the table of docs/formulation.md is the committed report's, rendered (no figure typed by hand)
    root = Path(__file__).parents[2]
    page = (root / "docs" / "formulation.md").read_text()
    report = json.loads((root / "docs" / "bench_fallbacks.json").read_text())
    start = "<!-- generated from bench_fallbacks.json -->\n"
    block = page.split(start, 1)[1].split("<!-- end generated -->", 1)[0]
    assert block == fallbacks.fallbacks_table(report)
    records = [r for entries in report["configs"].values() for costs in entries.values() for e in costs.values()
               for r in e["solves"]]  # fmt: skip
    assert all(r["success"] for r in records) and len(records) == int(page.split("none of\n  the ")[1].split()[0])
