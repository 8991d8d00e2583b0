"""docs/architecture.md's recipe for a new cost, followed literally: a workspace cost of an existing kind
(the worst case on M's extreme eigenvalues), one registration, solved by WorkspaceSolver and checked
against the independent numpy model (tests/reference.py) and a derivative-free search; and the
registry's refusals of an incomplete or duplicate registration."""

import dataclasses

import numpy as np
import pytest
import reference
from scipy.optimize import minimize

from stewart_opt.model.design import DESIGN_NAMES
from stewart_opt.model.workspace import Workspace
from stewart_opt.nlp.costs import registry
from stewart_opt.nlp.costs.registry import Cost, register
from stewart_opt.nlp.costs.workspace_costs import WORKSPACE, WorkspaceCost, exp_or_inf
from stewart_opt.nlp.workspace.solver import WorkspaceSolver


def _sigma_max(cond, sigma_min):
    # sigma_max = cond sigma_min per pose; undefined (inf) where the pose is singular
    with np.errstate(invalid="ignore"):
        return np.where(np.isfinite(cond), np.asarray(cond, dtype=float) * sigma_min, np.inf)


# the recipe's module: the form, from the kind's row coefficients (c_max, c_min, logarithmic) ...
WORST_MAX_SIGMA = WorkspaceCost(
    "worst_max_singular_value",
    "minimise",
    "max over the poses of sigma_max(M)",
    lambda cond, sigma: float(np.max(_sigma_max(cond, sigma))),
    _sigma_max,
    None,  # no slack form: the rows form alone
    lambda f: exp_or_inf(f / 2),  # f = log sigma_max^2
    rows=(1.0, 0.0, True),
)
# ... and its one registration line
DECLARED = Cost.of(WORST_MAX_SIGMA, "worst_case_extremes", WORKSPACE)

BOX = Workspace(translation={"x": (-0.1, 0.1), "z": (-0.1, 0.1)}, rotation_deg={"roll": (-5, 5)}, verify_grid=3)
START = np.array([2.0, 0.5, 1.5, 0.5, 1.2])


@pytest.fixture
def registered():
    register(DECLARED)
    yield DECLARED
    registry.unregister(DECLARED.name)  # other tests see the registry as it was


def _numpy_worst_sigma_max(design, offsets) -> float:
    """max over offsets (N, 6) of sigma_max(M) by numpy's SVD of the reference model's M."""
    base, platform = reference.joints(design)
    points = platform[[0, 2, 4], :2]  # T = platform joints 1, 3, 5 (the default three points)
    poses = np.asarray(offsets) + np.array([0, 0, design[4], 0, 0, 0])
    return max(np.linalg.svd(reference.pose_M(base, platform, points, p), compute_uv=False)[0] for p in poses)


def _gauged(u) -> np.ndarray:
    """(a1, a2, b2, zp) -> the design with platform circumradius 1 (b1 from b1^2 + b1 b2 + b2^2 = 3)."""
    a1, a2, b2, zp = u
    return np.array([a1, a2, (-b2 + np.sqrt(12 - 3 * b2**2)) / 2, b2, zp])


def test_a_registered_cost_is_solved_and_verified(registered):
    assert registry.WORKSPACE_COSTS["worst_max_singular_value"] == "min"
    solver = WorkspaceSolver("worst_max_singular_value", BOX)
    assert all(form != "slack" for form, _ in solver.attempts)  # it has no slack form
    result = solver.solve(START, "s0")
    assert result.success, result
    design = np.array([result.design[n] for n in DESIGN_NAMES])
    poses = np.vstack([solver.samples, solver.verify])
    value = _numpy_worst_sigma_max(design, poses)
    assert value == pytest.approx(result.verified_objective, rel=1e-9)
    assert value == pytest.approx(result.objective, rel=1e-9)
    # Nelder-Mead on the numpy value over the same poses, from the same start (gauged as the NLP's)
    start = START / reference.hexagon(START[2], START[3])[0]
    bounds = [(0, 10), (0, 10), (0, 2), (0, 10)]
    found = minimize(
        lambda u: _numpy_worst_sigma_max(_gauged(u), poses),
        start[[0, 1, 3, 4]],
        method="Nelder-Mead",
        bounds=bounds,
        options={"xatol": 1e-9, "fatol": 1e-12, "maxfev": 4000},
    )
    assert found.fun >= value * (1 - 1e-6), (found.fun, value, found.x)


def test_an_undeclared_sense_is_refused():
    undeclared = Cost("no_sense", None, "worst_case_extremes", WORST_MAX_SIGMA, WORKSPACE)
    with pytest.raises(ValueError, match=r"^cost 'no_sense': sense must be 'minimise' or 'maximise', got None$"):
        register(undeclared)
    assert "no_sense" not in registry.REGISTRY and "no_sense" not in registry.WORKSPACE_COSTS


def test_a_physical_cost_declares_its_index():
    # the active engine reads which physical index a cost is on from its declaration, never its name
    assert {n: c.index for n, c in registry.REGISTRY.items() if c.physical} == {
        "worst_leg_force": "leg_force",
        "lowest_natural_frequency": "natural_frequency",
    }
    physical = registry.WORKSPACE_COST_FORMS["worst_leg_force"]
    renamed = Cost("no_index", "minimise", "physical_blocks", dataclasses.replace(physical, name="no_index"))
    with pytest.raises(ValueError, match=r"^cost 'no_index': index must be one of leg_force, natural_frequency"):
        register(renamed)
    with pytest.raises(ValueError, match=r"^cost 'max_sigma_indexed': index must be one of"):
        register(
            Cost("max_sigma_indexed", "minimise", "worst_case_extremes", WORST_MAX_SIGMA, WORKSPACE, index="leg_force")
        )
    assert "no_index" not in registry.REGISTRY and "max_sigma_indexed" not in registry.REGISTRY


def test_a_duplicate_name_is_refused():
    kept = registry.REGISTRY["worst_condition_number"]
    duplicate = Cost.of(registry.WORKSPACE_COST_FORMS["worst_condition_number"], "mean_over_poses", WORKSPACE)
    with pytest.raises(ValueError, match=r"^cost 'worst_condition_number' is registered already$"):
        register(duplicate)
    assert registry.REGISTRY["worst_condition_number"] is kept


def test_the_views_follow_the_registry():
    # the two views of the registry, as their readers knew them
    assert list(registry.COSTS) == ["condition_number", "determinant", "mean_singular_value", "min_singular_value"]
    assert registry.WORKSPACE_COSTS == {
        "worst_condition_number": "min",
        "worst_min_singular_value": "max",
        "conditioning_index": "max",
        "worst_leg_force": "min",
        "lowest_natural_frequency": "max",
    }
    assert {n for n, c in registry.REGISTRY.items() if "physics" in c.needs} == {
        "worst_leg_force",
        "lowest_natural_frequency",
    }


def test_a_config_may_name_a_cost_registered_after_the_package_loaded(registered):
    """The recipe's cost, registered by a user's own module after `import stewart_opt`, is a
    valid config cost (the config reads the registry when it is checked, not a copy of it)."""
    from stewart_opt.study import ConfigError, parse_config

    raw = {
        "costs": [registered.name],
        "workspace": {"translation": {"x": [-0.1, 0.1]}},
        "initial_guesses": [{"name": "s", **dict(zip(DESIGN_NAMES, START.tolist()))}],
    }
    assert parse_config(raw).costs == (registered.name,)
    registry.unregister(registered.name)
    try:
        with pytest.raises(ConfigError, match="unknown cost 'worst_max_singular_value'"):
            parse_config(raw)
    finally:
        register(registered)  # the fixture unregisters it
