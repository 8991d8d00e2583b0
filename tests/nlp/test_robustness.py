"""Robustness: every solve of the paper's config is a verified success, and at least 99% of 200
seeded random starts are, for each cost, with the default points T, the other admissible joint
choice and an asymmetric choice of coordinates (and all of 40 with a turned symmetric one)."""

import math
from pathlib import Path

import numpy as np
import pytest
import reference

from stewart_opt import COSTS, build_problem, load_config
from stewart_opt.model.design import DESIGN_NAMES
from stewart_opt.model.three_points import ThreePoints
from stewart_opt.nlp.solvers.solve import Solver
from stewart_opt.study.config.run_config import random_designs

#: end-to-end multistarts, processes, signals or clusters: left out of the quick loop
pytestmark = pytest.mark.slow

CONFIG = Path(__file__).parents[2] / "configs" / "paper_fig4.yaml"


def _check_verified(result, three_points: ThreePoints = ThreePoints()):
    """A success's value is the cost of the returned design by an independent SVD (the numpy
    model of tests/reference.py, with the same points T)."""
    design = [result.design[n] for n in DESIGN_NAMES]
    sigma = np.linalg.svd(_reference_M(design, three_points), compute_uv=False)
    assert result.objective == pytest.approx(reference.COST_VALUES[result.cost](sigma), rel=1e-9)
    assert sigma[-1] > 1e-9 * sigma[0]


def _reference_M(design, three_points: ThreePoints) -> np.ndarray:
    base, platform = reference.joints(design)
    if three_points.joints is not None:
        points = platform[[j - 1 for j in three_points.joints], :2]
    else:
        radius = np.linalg.norm(platform[0, :2])
        points = radius * np.array(three_points.coordinates)
    return reference.pose_M(base, platform, points, [0.0, 0.0, design[4], 0.0, 0.0, 0.0])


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


def _turned_triangle(radius: float, turn: float) -> ThreePoints:
    angles = turn + np.array([0.0, 2.0, 4.0]) * np.pi / 3
    return ThreePoints(joints=None, coordinates=tuple((radius * np.cos(a), radius * np.sin(a)) for a in angles))


CHOICES = {
    "B1B3B5": (ThreePoints(joints=(1, 3, 5)), 200),
    "B2B4B6": (ThreePoints(joints=(2, 4, 6)), 200),
    "asymmetric": (ThreePoints(joints=None, coordinates=((0.9, 0.1), (-0.3, 0.8), (-0.5, -0.6))), 200),
    # slow to converge (a degenerate optimum): fewer starts, every one must succeed
    "turned_symmetric": (_turned_triangle(0.6, 0.35), 40),
}


@pytest.mark.slow
@pytest.mark.parametrize("choice", list(CHOICES))
@pytest.mark.parametrize("cost", list(COSTS))
def test_99_percent_of_random_starts_succeed(cost, choice):
    three_points, count = CHOICES[choice]
    solver = Solver(build_problem(cost, three_points=three_points))
    results = [solver.solve(d, f"random{i:03d}") for i, d in enumerate(random_designs(count, 0, 0.2, 3.0))]
    succeeded = [r for r in results if r.success]
    assert len(succeeded) >= math.ceil(0.99 * count), {r.start: r.failure for r in results if not r.success}
    for result in succeeded[:: max(1, count // 20)]:
        _check_verified(result, three_points)
