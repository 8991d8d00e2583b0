"""Workspace NLPs on the physical indices: optima checked by the independent reference
(tests/reference.py, complex-step Jacobian and kinetic-energy mass matrix) and Nelder-Mead."""

import math

import numpy as np
import pytest
import reference
from scipy.optimize import minimize

from stewart_opt.model.design import DESIGN_NAMES
from stewart_opt.model.limits import PhysicalLimits
from stewart_opt.model.physics import Physics
from stewart_opt.model.workspace import Workspace, sample_offsets, verify_offsets
from stewart_opt.nlp.formulations.pose_constraints import WorkspaceLimits
from stewart_opt.nlp.problems.problem import Variable
from stewart_opt.nlp.solvers.solve import CONVERGED_STATUSES
from stewart_opt.nlp.workspace.solver import WorkspaceSolver

#: end-to-end multistarts, processes, signals or clusters: left out of the quick loop
pytestmark = pytest.mark.slow

PHYSICS = Physics(
    unit_m=0.1,
    mass_kg=10.0,
    com=(0.0, 0.0, 0.3),
    inertia_kgm2=((0.05, 0.0, 0.0), (0.0, 0.05, 0.0), (0.0, 0.0, 0.08)),
    wrenches=((5.0, 0.0, 0.0, 0.0, 0.0, 1.0),),
    leg_stiffness_N_per_m=2e7,
)
WORKSPACE = Workspace({"x": (-0.1, 0.1), "z": (-0.1, 0.1)}, {"roll": (-10.0, 10.0)}, verify_grid=3)
BOUNDS = {n: Variable(0.2, 3.0) for n in DESIGN_NAMES} | {"zp": Variable(0.5, 2.0)}
STARTS = [[2.0, 0.5, 1.0, 1.0, 1.2], [2.5, 0.3, 1.5, 0.4, 1.5]]
SAMPLES, VERIFY = sample_offsets(WORKSPACE), verify_offsets(WORKSPACE)


def _design(result) -> np.ndarray:
    return np.array([result.design[n] for n in DESIGN_NAMES])


def _pose_constants(offset):
    """(M_rb (6, 6), the loads (C, 6)) of the reference at an offset: they depend on the orientation
    alone, not on the design, so a search computes them once per pose."""
    rotation = reference.rotation(*offset[3:])
    arm = rotation @ np.asarray(PHYSICS.com) * PHYSICS.unit_m
    inertia = rotation @ np.asarray(PHYSICS.inertia_kgm2) @ rotation.T
    weight = np.array([0.0, 0.0, -PHYSICS.mass_kg * PHYSICS.gravity_m_s2])
    loads = [np.concatenate([weight, np.cross(arm, weight)]) + w for w in [np.zeros(6), *PHYSICS.wrenches]]
    return reference.rigid_body_mass_matrix(PHYSICS.mass_kg, arm, inertia), np.array(loads)


_CONSTANTS: dict = {}


def reference_values(design, offsets) -> tuple[np.ndarray, np.ndarray]:
    """(max |f_i| over legs and load cases (N,), first natural frequency (N,)) by the reference:
    the complex-step Jacobian, equilibrium J^T f = -load, eig(M_rb^-1 K)."""
    base, platform = reference.joints(design)
    unit = PHYSICS.unit_m
    forces, frequencies = [], []
    for offset in offsets:
        key = tuple(offset)
        if key not in _CONSTANTS:
            _CONSTANTS[key] = _pose_constants(offset)
        mass_matrix, loads = _CONSTANTS[key]
        pose = np.concatenate([(offset[:3] + [0, 0, design[4]]) * unit, offset[3:]])
        jacobian = reference.twist_jacobian_complex_step(base * unit, platform * unit, pose)
        forces.append(np.abs(np.linalg.solve(jacobian.T, -loads.T)).max())
        eigenvalues = np.linalg.eigvals(
            np.linalg.solve(mass_matrix, PHYSICS.leg_stiffness_N_per_m * jacobian.T @ jacobian)
        )
        frequencies.append(np.sqrt(np.abs(eigenvalues.real).min()) / (2 * math.pi))
    return np.array(forces), np.array(frequencies)


def test_the_fast_reference_is_the_reference():
    design = np.array(STARTS[1])
    base, platform = reference.joints(design)
    forces, frequencies = reference_values(design, SAMPLES[:3])
    for row, offset in enumerate(SAMPLES[:3]):
        f, _, _, freq = reference.physics_reference(
            base,
            platform,
            offset + [0, 0, design[4], 0, 0, 0],
            PHYSICS.unit_m,
            PHYSICS.gravity_m_s2,
            PHYSICS.mass_kg,
            PHYSICS.com,
            PHYSICS.inertia_kgm2,
            PHYSICS.wrenches,
            PHYSICS.leg_stiffness_N_per_m,
        )
        assert forces[row] == pytest.approx(np.abs(f).max(), rel=1e-12)
        assert frequencies[row] == pytest.approx(freq[0], rel=1e-12)


def _solver(cost, solver="slsqp", **limits):
    limits = WorkspaceLimits(physics=PHYSICS, physical=PhysicalLimits(**limits))
    return WorkspaceSolver(cost, WORKSPACE, variables=BOUNDS, constraints=limits, solver=solver)


@pytest.fixture(scope="module")
def optima():
    """Per cost, the verified results from both starts."""
    results = {}
    for cost in ("worst_leg_force", "lowest_natural_frequency"):
        solver = _solver(cost)
        results[cost] = [solver.solve(start, f"s{i}") for i, start in enumerate(STARTS)]
    return results


def _nelder_mead(cost, offsets, start) -> float:
    """Local Nelder-Mead from `start` on the reference cost over `offsets` (gauge: platform radius 1,
    the bounds as an extreme barrier)."""
    sign = 1.0 if cost == "worst_leg_force" else -1.0
    lower = np.array([BOUNDS[n].lower for n in DESIGN_NAMES])
    upper = np.array([BOUNDS[n].upper for n in DESIGN_NAMES])

    def f(u):
        design = np.asarray(u, dtype=float) / reference.hexagon(u[2], u[3])[0]
        if np.any(design < lower) or np.any(design > upper):
            return 1e6
        forces, frequencies = reference_values(design, offsets)
        value = forces.max() if cost == "worst_leg_force" else frequencies.min()
        return sign * value if np.isfinite(value) else 1e6

    options = {"xatol": 1e-9, "fatol": 1e-12, "maxfev": 1000, "adaptive": True}
    simplex = [start] + [start + 1e-2 * np.eye(5)[i] * max(1.0, abs(start[i])) for i in range(5)]
    result = minimize(f, start, method="Nelder-Mead", options=options | {"initial_simplex": np.array(simplex)})
    return sign * result.fun


@pytest.mark.parametrize("cost", ["worst_leg_force", "lowest_natural_frequency"])
def test_optimum_is_verified_by_the_reference_on_the_grid(optima, cost):
    for result in optima[cost]:
        assert result.status in CONVERGED_STATUSES and result.success, result
        design = _design(result)
        assert reference.hexagon(design[2], design[3])[0] == pytest.approx(1.0, rel=1e-8)
        forces, frequencies = reference_values(design, np.vstack([SAMPLES, VERIFY]))
        expected = forces.max() if cost == "worst_leg_force" else frequencies.min()
        assert result.verified_objective == pytest.approx(expected, rel=1e-9)
        assert result.nlp_objective == pytest.approx(expected, rel=1e-6)  # the NLP's own value, tol-limited
        # the record carries the physical indices over the same poses
        summary = result.to_json()["workspace"]["physics"]
        assert summary["poses"] == len(np.unique(np.vstack([SAMPLES, VERIFY]), axis=0))
        assert summary["worst_leg_force"]["value_N"] == pytest.approx(forces.max(), rel=1e-9)
        assert summary["lowest_first_frequency"]["value_hz"] == pytest.approx(frequencies.min(), rel=1e-9)


@pytest.mark.slow
@pytest.mark.parametrize("cost", ["worst_leg_force", "lowest_natural_frequency"])
def test_no_nelder_mead_result_beats_the_best_optimum(optima, cost):
    results = optima[cost]
    better = min if cost == "worst_leg_force" else max
    best = better(results, key=lambda r: r.objective)
    nelder_mead = _nelder_mead(cost, SAMPLES, _design(best))
    gap = best.objective - nelder_mead if cost == "worst_leg_force" else nelder_mead - best.objective
    assert gap <= 1e-6 * abs(best.objective), (best.objective, nelder_mead)


def test_leg_force_and_frequency_limits_hold_on_the_grid_and_are_active():
    # limits between the free optimum of the conditioning and what the physical costs reach
    force_max, frequency_min = 30.0, 200.0
    solver = _solver("worst_condition_number", leg_force_max_N=force_max, natural_frequency_min_hz=frequency_min)
    result = solver.solve(STARTS[0], "limited")
    assert result.status in CONVERGED_STATUSES and result.success, result
    forces, frequencies = reference_values(_design(result), np.vstack([SAMPLES, VERIFY]))
    assert forces.max() <= force_max * (1 + 1e-6)
    assert frequencies.min() >= frequency_min * (1 - 1e-6)
    free = WorkspaceSolver("worst_condition_number", WORKSPACE, variables=BOUNDS).solve(STARTS[0], "free")
    free_forces, free_frequencies = reference_values(_design(free), np.vstack([SAMPLES, VERIFY]))
    # the free optimum violates at least one limit, so the limited one is worse in cond and a limit is active
    assert free_forces.max() > force_max or free_frequencies.min() < frequency_min
    assert result.objective >= free.objective * (1 - 1e-9)
    active = min(abs(forces.max() / force_max - 1), abs(frequencies.min() / frequency_min - 1))
    assert active <= 1e-5, (forces.max(), frequencies.min())


def test_from_objective_inverts_the_log_forms():
    from stewart_opt.nlp.costs.workspace_costs import WORKSPACE_COST_FORMS

    assert WORKSPACE_COST_FORMS["worst_leg_force"].from_objective(math.log(42.0)) == pytest.approx(42.0)
    omega = 2 * math.pi * 150.0
    assert WORKSPACE_COST_FORMS["lowest_natural_frequency"].from_objective(-math.log(omega**2)) == pytest.approx(150.0)
    assert WORKSPACE_COST_FORMS["worst_leg_force"].from_objective(1e6) == math.inf


def test_a_start_singular_at_a_pose_is_a_result_not_a_crash():
    # two regular hexagons (a1 = a2, b1 = b2): an architecturally singular platform, J_SI^T has no inverse
    result = _solver("worst_leg_force", "ipopt", leg_force_max_N=40.0).solve([0.2, 0.2, 0.2, 0.2, 0.5], "flat")
    assert not result.success and result.status == "Invalid_Start"
    assert "singular" in result.message.lower()
    # the active rows start there (the singular poses' rows far violated) and leave it, verified
    active = _solver("worst_leg_force", leg_force_max_N=40.0).solve([0.2, 0.2, 0.2, 0.2, 0.5], "flat")
    assert active.success and active.attempts == 1


def test_relaxed_first_reaches_the_direct_optimum_and_keeps_the_start(monkeypatch):
    """With physical limits each start is solved without them first, then with them from there
    (attempts.RELAXED_FIRST): the optimum is the one the direct solve reaches, the record names
    the user's start and counts both phases' iterations."""
    from stewart_opt.nlp.workspace import attempts

    limits = {"leg_force_max_N": 30.0, "natural_frequency_min_hz": 200.0}
    # the relaxed optimum violates these limits by more than RELAXED_VIOLATION: take it anyway
    monkeypatch.setattr(attempts, "RELAXED_VIOLATION", math.inf)
    # on IPOPT: the active rows impose the limits from the start
    two_phase = _solver("worst_condition_number", "ipopt", **limits).solve(STARTS[0], "limited")
    monkeypatch.setattr(attempts, "RELAXED_FIRST", False)
    direct = _solver("worst_condition_number", "ipopt", **limits).solve(STARTS[0], "limited")
    assert two_phase.success and direct.success
    assert two_phase.objective == pytest.approx(direct.objective, rel=1e-6)
    assert two_phase.warm_start and not direct.warm_start
    assert [two_phase.start_design[n] for n in DESIGN_NAMES] == STARTS[0]
    relaxed = _solver("worst_condition_number", "ipopt").solve(STARTS[0], "free")
    assert two_phase.iterations > relaxed.iterations


def test_a_limit_on_the_costs_own_index_is_verified_not_imposed():
    """worst_leg_force with leg_force_N.max (lowest_natural_frequency with natural_frequency_hz.min)
    is a level set of the cost (attempts.OWN_LIMITS): a loose one leaves the start's optimum as it
    is, one past it is reported violated (by the reference) instead of solved."""
    for cost, limit, loose, tight in (
        ("worst_leg_force", "leg_force_max_N", 1.1, 0.95),
        ("lowest_natural_frequency", "natural_frequency_min_hz", 0.9, 1.05),
    ):
        free = _solver(cost).solve(STARTS[1], "free")
        assert free.success
        value = free.objective
        relaxed = _solver(cost, **{limit: loose * value}).solve(STARTS[1], "loose")
        assert relaxed.success and relaxed.objective == pytest.approx(value, rel=1e-6)
        past = _solver(cost, **{limit: tight * value}).solve(STARTS[1], "tight")
        assert not past.success and "cannot be met" in past.failure
        forces, frequencies = reference_values(_design(past), np.vstack([SAMPLES, VERIFY]))
        if cost == "worst_leg_force":
            assert forces.max() > tight * value
        else:
            assert frequencies.min() < tight * value
