"""Success means verified: IPOPT converged, the SVD value agrees with the NLP's, the design is
not singular. Bad starts are ValueErrors; records are strict JSON."""

import json
import math

import numpy as np
import pytest
import reference

from stewart_opt import COSTS, Gauge, Variable, build_problem, evaluate_design
from stewart_opt.model.design import DESIGN_NAMES
from stewart_opt.nlp.solvers.solve import CONVERGED, Solver, failure_reason

FIG4A = [3.464, 0.0, 1.732, 0.0, 1.732]
START = [2.0, 0.7, 1.7, 0.1, 1.0]


@pytest.fixture(scope="module")
def solvers():
    return {name: Solver(build_problem(name)) for name in COSTS}


@pytest.mark.parametrize("cost", list(COSTS))
def test_a_success_is_converged_verified_and_regular(solvers, cost):
    result = solvers[cost].solve(START, "s")
    assert result.success and result.status == CONVERGED and result.failure is None
    design = [result.design[n] for n in DESIGN_NAMES]
    sigma = reference.singular_values(design)
    assert sigma[-1] > 1e-6 * sigma[0]
    assert result.objective == pytest.approx(reference.COST_VALUES[cost](sigma), rel=1e-10)
    assert result.nlp_objective == pytest.approx(result.objective, rel=1e-6)


@pytest.mark.parametrize("cost", list(COSTS))
def test_iteration_limit_is_not_a_success_and_says_so(cost):
    # barrier strategy and Hessian fixed by the user: no retry
    fixed = {"max_iter": 2, "mu_strategy": "adaptive", "hessian_approximation": "exact"}
    result = Solver(build_problem(cost), fixed).solve(START, "s")
    assert result.status == "Maximum_Iterations_Exceeded"
    assert not result.success and "Maximum_Iterations_Exceeded" in result.failure
    assert result.to_json()["failure"] == result.failure and result.attempts == 1
    # otherwise every retry is made, and all of them failing is still a failure
    retried = Solver(build_problem(cost), {"max_iter": 2}).solve(START, "s")
    assert retried.attempts >= 2 and not retried.success and retried.status == "Maximum_Iterations_Exceeded"


def test_acceptable_level_is_not_a_success():
    options = {"tol": 1e-30, "acceptable_tol": 1e3, "acceptable_iter": 1, "mu_strategy": "adaptive"}
    result = Solver(build_problem("condition_number"), options).solve(START, "s")
    assert result.status == "Solved_To_Acceptable_Level"
    assert not result.success and "Solved_To_Acceptable_Level" in result.failure


def test_failure_reason_names_mismatch_and_singular_design():
    regular = evaluate_design(FIG4A)
    singular = evaluate_design(FIG4A[:4] + [0.0])
    assert failure_reason(CONVERGED, 2.5, 2.5, False, regular) is None
    assert "singular" in failure_reason(CONVERGED, 2.5, 2.5, False, singular)
    assert "disagrees" in failure_reason(CONVERGED, 2.56, 666.8, True, regular)
    assert "no finite value" in failure_reason(CONVERGED, None, 1.0, False, regular)
    assert "Restoration_Failed" in failure_reason("Restoration_Failed", 2.5, 2.5, False, regular)


def test_a_singular_design_is_never_a_success():
    # zp fixed at 0: every design is coplanar, M is singular whatever IPOPT reports
    variables = {"zp": Variable(0.0, 0.0)}
    for cost in ("determinant", "mean_singular_value", "min_singular_value"):
        result = Solver(build_problem(cost, variables)).solve(FIG4A[:4] + [0.0], "flat")
        assert not result.success and result.failure
        json.dumps(result.to_json(), allow_nan=False)


BAD_STARTS = [
    [1.0, 2.0, 3.0, 4.0],  # too short
    [1.0] * 6,  # too long
    [[1.0] * 5],  # (1, 5)
    np.ones((5, 1)),
    "1,2,3,4,5",
    {"a1": 1},
    None,
    ["a", 1, 1, 1, 1],
    [1.0, math.nan, 1.0, 1.0, 1.0],
    [1.0, 1.0, math.inf, 1.0, 1.0],
    [1.0, -0.5, 1.0, 1.0, 1.0],
    [1e300, 1.0, 1.0, 1.0, 1.0],
    [object()] * 5,
]


@pytest.mark.parametrize("start", BAD_STARTS, ids=range(len(BAD_STARTS)))
def test_a_bad_start_is_a_value_error(solvers, start):
    with pytest.raises(ValueError):
        solvers["determinant"].solve(start, "bad")


def test_out_of_bound_start_without_gauge_and_bad_name_are_value_errors():
    variables = {n: Variable(0.0, 2.0) for n in DESIGN_NAMES}
    solver = Solver(build_problem("determinant", variables, gauge=Gauge("none")))
    with pytest.raises(ValueError, match="outside the bounds"):
        solver.solve([1.0, 1.0, 3.0, 1.0, 1.0], "out")
    with pytest.raises(ValueError):
        solver.solve([1.0] * 5, 7)
    with pytest.raises(ValueError):
        Solver("not a problem")
    with pytest.raises(ValueError):
        Solver(build_problem("determinant"), ipopt_options=[("tol", 1)])


@pytest.mark.parametrize(
    "start",
    [[1e-300] * 5, [0.0] * 5, [1.0, 0.0, 1.0, 0.0, 0.0], [5e-324] * 5, [1e99, 1.0, 1e99, 1.0, 1.0], FIG4A],
    ids=["tiny", "zero", "flat", "subnormal", "huge", "fig4a"],
)
@pytest.mark.parametrize("cost", list(COSTS))
def test_records_are_strict_json_whatever_the_start(solvers, cost, start):
    record = solvers[cost].solve(start, "edge").to_json()
    text = json.dumps(record, allow_nan=False)
    assert json.loads(text)["success"] == (record["failure"] is None)


def test_options_ipopt_cannot_use_give_a_clean_record():
    # ma57 is not part of this IPOPT: it refuses to start; the record stays sane JSON
    result = Solver(build_problem("determinant"), {"linear_solver": "ma57"}).solve(START, "s")
    assert result.status == "Invalid_Option" and not result.success and result.iterations == 0
    json.dumps(result.to_json(), allow_nan=False)


@pytest.mark.parametrize("cost", ["condition_number", "min_singular_value"])
def test_the_benchmark_starts_are_verified_mostly_at_once_and_precise(solvers, cost):
    # near the optimum's double eigenvalue a minor violated by e lets the eigenvalue bound pass
    # the eigenvalue by about sqrt(e): with IPOPT's default constr_viol_tol (1e-4, which caps its
    # bound relaxation of 1e-8) 21 of these 33 cond(M) starts and 18 of the sigma_min ones
    # stopped 6.5e-5 from the SVD value and needed a retry; with the relaxation left at 1e-12,
    # 20 of the cond(M) ones stopped 6.5e-7 from it
    from stewart_opt.bench.neutral import bench_starts

    results = [solvers[cost].solve(start, "s") for start in bench_starts(30, 0)]
    assert all(r.success for r in results), [r.failure for r in results if not r.success]
    # 29 of 33 cond(M) starts verified at once (the rest retried for precision), all sigma_min
    # ones; with the relaxation at 1e-12 13 of 33, with sigma_min's former settings 15 of 33
    assert np.mean([r.attempts == 1 for r in results]) >= 0.75
    gaps = []
    for result in results:
        sigma = reference.singular_values([result.design[n] for n in DESIGN_NAMES])
        svd = reference.COST_VALUES[cost](sigma)
        gaps.append(abs(result.nlp_objective - svd) / svd)
    assert np.mean(np.array(gaps) <= 1e-7) >= 0.95


@pytest.mark.parametrize("index", [144, 158])
def test_a_value_refuted_in_any_attempt_brings_the_slack_factor_form(index):
    # from these starts the first, tight attempt ends unconverged and the retries converge to a
    # sigma_min the SVD refutes (the minors admit a bound past a near-double eigenvalue): the
    # slack factorisation, tried only after a refuted value, then reaches the optimum
    from stewart_opt.study.config.run_config import random_designs

    start = random_designs(200, 1, 0.2, 3.0)[index]
    solver = Solver(build_problem("min_singular_value"))
    result = solver.solve(start, "s")
    assert result.success, result.failure
    assert solver._alternative is not None  # the slack form was built for this start
    sigma = reference.singular_values([result.design[n] for n in DESIGN_NAMES])
    assert result.nlp_objective == pytest.approx(reference.COST_VALUES["min_singular_value"](sigma), rel=1e-7)
