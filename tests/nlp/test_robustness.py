"""Robustness: every solve of the paper's config is a verified success, and at least 99% of 200
seeded random starts are, for each cost, with the default points T and with the other
admissible joint choice."""

from pathlib import Path

import pytest
import reference

from stewart_opt import COSTS, build_problem, load_config
from stewart_opt.model.design import DESIGN_NAMES
from stewart_opt.model.three_points import ThreePoints
from stewart_opt.nlp.solve import Solver
from stewart_opt.study.config import random_designs

CONFIG = Path(__file__).parents[2] / "configs" / "paper_fig4.yaml"


def _check_verified(result):
    """A success's value is the cost of the returned design by an independent SVD."""
    design = [result.x[n] for n in DESIGN_NAMES]
    sigma = reference.singular_values(design)
    assert result.fun == pytest.approx(reference.COST_VALUES[result.cost](sigma), rel=1e-9)
    assert sigma[-1] > 1e-9 * sigma[0]


@pytest.mark.slow
@pytest.mark.parametrize("cost", list(COSTS))
def test_every_solve_of_the_paper_config_succeeds(cost):
    config = load_config(CONFIG)
    solver = Solver(build_problem(cost, config.variables, config.three_points, config.gauge), config.ipopt)
    results = [solver.solve(start.design, start.name) for start in config.starts]
    failed = {r.start: r.failure for r in results if not r.success}
    assert not failed
    assert all(r.status == "Solve_Succeeded" for r in results)
    for result in results:
        _check_verified(result)


@pytest.mark.slow
@pytest.mark.parametrize("joints", [(1, 3, 5), (2, 4, 6)], ids=["B1B3B5", "B2B4B6"])
@pytest.mark.parametrize("cost", list(COSTS))
def test_99_percent_of_200_random_starts_succeed(cost, joints):
    solver = Solver(build_problem(cost, three_points=ThreePoints(joints=joints)))
    results = [solver.solve(design, f"random{i:03d}") for i, design in enumerate(random_designs(200, 0, 0.2, 3.0))]
    succeeded = [r for r in results if r.success]
    assert len(succeeded) >= 198, {r.start: r.failure for r in results if not r.success}
    for result in succeeded[::10]:
        _check_verified(result)
