"""The design NLPs: IPOPT success rates, optimality against a derivative-free search, verification."""

from pathlib import Path

import derivative_free
import numpy as np
import pytest
import reference

from stewart_opt import COSTS, Gauge, Variable, build_problem, load_config, parse_config, run
from stewart_opt.model.design import DESIGN_NAMES, hexagon_radius
from stewart_opt.model.symmetry import block_parts, spectral_blocks
from stewart_opt.model.three_points import ThreePoints
from stewart_opt.nlp.problems.problem import DesignProblem
from stewart_opt.nlp.solvers.solve import Solver

#: end-to-end multistarts, processes, signals or clusters: left out of the quick loop
pytestmark = pytest.mark.slow

CONFIG = Path(__file__).parents[2] / "configs" / "paper_fig4.yaml"
UPPER = 10.0


@pytest.fixture(scope="module")
def paper_records(tmp_path_factory):
    config = load_config(CONFIG)
    return run(config, tmp_path_factory.mktemp("paper"), progress=False).records


@pytest.fixture(scope="module")
def random_records(tmp_path_factory):
    config = parse_config({"name": "random50", "random_starts": {"count": 50, "seed": 1, "low": 0.2, "high": 3.0}})
    return run(config, tmp_path_factory.mktemp("random"), progress=False).records


def _by_cost(records, cost):
    return [r for r in records if r["cost"] == cost]


@pytest.mark.parametrize("cost", list(COSTS))
def test_at_least_95_percent_of_solves_succeed(paper_records, random_records, cost):
    for records in (paper_records, random_records):
        mine = _by_cost(records, cost)
        succeeded = sum(r["status"] == "Solve_Succeeded" for r in mine)
        assert succeeded >= 0.95 * len(mine), {r["status"] for r in mine}
        assert all(r["status"] == "Solve_Succeeded" for r in mine if r["success"])


@pytest.mark.parametrize("cost", list(COSTS))
def test_designs_respect_bounds_and_objective_is_the_svd_cost(paper_records, cost):
    value = reference.COST_VALUES[cost]
    for record in _by_cost(paper_records, cost):
        design = [record["design"][n] for n in DESIGN_NAMES]
        assert all(0.0 <= v <= UPPER for v in design)
        if record["success"]:
            assert hexagon_radius(design[2], design[3]) == pytest.approx(1.0, abs=1e-6)  # the gauge
            expected = value(reference.singular_values(design))
            assert record["objective"] == pytest.approx(expected, rel=1e-10)
            assert not record["objective_mismatch"]


@pytest.mark.slow
@pytest.mark.parametrize("cost", list(COSTS))
def test_no_derivative_free_result_beats_ipopt(paper_records, cost):
    successful = [r["objective"] for r in _by_cost(paper_records, cost) if r["status"] == "Solve_Succeeded"]
    ipopt_best = min(successful) if cost in reference.MINIMISED else max(successful)
    nelder_mead, _ = derivative_free.multistart(cost)
    gap = (ipopt_best - nelder_mead) if cost in reference.MINIMISED else (nelder_mead - ipopt_best)
    assert gap <= 1e-6 * abs(ipopt_best)


def test_blocks_of_X_carry_its_whole_spectrum(rng):
    for choice in (ThreePoints(), ThreePoints(joints=(2, 4, 6)), ThreePoints(joints=(1, 2, 3))):
        blocks = spectral_blocks(choice)
        for design in rng.uniform(0.2, 3.0, (4, 5)):
            M = reference.neutral_M(design, choice.joints)
            X = M.T @ M
            spectrum = []
            for block in blocks:
                re, im = block_parts(M, block)
                hermitian = re if im is None else re + 1j * im
                spectrum += list(np.linalg.eigvalsh(hermitian)) * block.multiplicity
            np.testing.assert_allclose(np.sort(spectrum), np.linalg.eigvalsh(X), rtol=1e-10, atol=1e-12)
    assert len(spectral_blocks(ThreePoints(joints=(1, 2, 3)))) == 1  # no symmetry: X itself


def test_builder_returns_the_nlp_and_solves_nothing():
    problem = build_problem("condition_number", {"b2": Variable(0.0, 0.0)})
    assert isinstance(problem, DesignProblem)
    assert set(problem.nlp) == {"x", "f", "g", "p"}
    assert problem.free == ["a1", "a2", "b1", "zp"]
    assert problem.x_names[:4] == ["a1", "a2", "b1", "zp"]
    assert len(problem.lbx) == len(problem.ubx) == problem.nlp["x"].numel()
    assert len(problem.lbg) == len(problem.ubg) == problem.nlp["g"].numel()


def test_builder_rejects_bad_requests():
    with pytest.raises(ValueError, match="valid costs: condition_number, determinant"):
        build_problem("conditon_number")
    with pytest.raises(ValueError, match="gauge"):
        build_problem("determinant", {"zp": Variable(1.0, 1.0)})
    with pytest.raises(ValueError, match=">= 0"):
        Variable(-1.0, 2.0)


@pytest.mark.parametrize("cost", list(COSTS))
def test_both_psd_methods_reach_the_same_optimum(cost):
    start = [1.3, 0.4, 0.7, 0.9, 1.1]
    values = []
    for method in (None, "minors", "cholesky"):
        result = Solver(build_problem(cost, psd_method=method)).solve(start)
        assert result.success, result.status
        values.append(result.objective)
    assert values[1] == pytest.approx(values[0], rel=1e-6)
    assert values[2] == pytest.approx(values[0], rel=1e-6)


def test_fixed_variables_and_no_gauge():
    variables = {"zp": Variable(1.0, 1.0), "b2": Variable(0.0, 0.0), "b1": Variable(0.0, 3.0)}
    result = Solver(build_problem("condition_number", variables, gauge=Gauge("none"))).solve([2, 0.5, 1.5, 0, 1])
    assert result.status == "Solve_Succeeded"
    assert result.design["zp"] == 1.0 and result.design["b2"] == 0.0 and result.design["b1"] <= 3.0
    assert result.objective == pytest.approx(
        reference.COST_VALUES["condition_number"](reference.singular_values([result.design[n] for n in DESIGN_NAMES])),
        rel=1e-12,
    )


def test_non_convergence_is_a_result_not_a_crash():
    result = Solver(build_problem("condition_number"), {"max_iter": 2}).solve([1.3, 0.4, 0.7, 0.9, 1.1], "short")
    assert not result.success and result.status == "Maximum_Iterations_Exceeded"
    assert result.iterations == 2 and result.objective is not None
    gap = abs(result.nlp_objective - result.objective) > 1e-6 * result.objective
    assert result.objective_mismatch == gap


def test_gauge_rescales_the_start_and_reports_both_scales():
    start = np.array([3.0, 1.0, 2.0, 0.5, 2.5])
    result = Solver(build_problem("mean_singular_value")).solve(start)
    design = np.array([result.design[n] for n in DESIGN_NAMES])
    scaled = np.array([result.design_start_scale[n] for n in DESIGN_NAMES])
    np.testing.assert_allclose(scaled, design * hexagon_radius(2.0, 0.5), rtol=1e-12)
    np.testing.assert_allclose(reference.singular_values(scaled), reference.singular_values(design), rtol=1e-9)
