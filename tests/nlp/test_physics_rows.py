"""The physical rows on the active poses: leg forces and the first frequency with their exact
gradients (nlp/physics_arrays.py) against the independent reference (tests/reference.py: the
complex-step Jacobian, equilibrium, eig(M_rb^-1 K)) and central differences; the active NLP's
rows against differences; the active-rows optima against IPOPT's slack form; the elastic
phase's naming of a limit that cannot be met."""

import math

import numpy as np
import pytest
import reference
from scipy.linalg import eigh

from stewart_opt.model.design import DESIGN_NAMES
from stewart_opt.model.limits import PhysicalLimits, PoseLimits
from stewart_opt.model.physics import Physics
from stewart_opt.model.workspace import Workspace, sample_offsets, verify_offsets
from stewart_opt.nlp.active.active_nlp import RowSet
from stewart_opt.nlp.active.physics_arrays import PhysicsArrays
from stewart_opt.nlp.formulations.pose_constraints import WorkspaceLimits
from stewart_opt.nlp.problems.problem import Variable
from stewart_opt.nlp.workspace.solver import WorkspaceSolver

PHYSICS = Physics(
    unit_m=0.1,
    mass_kg=40.0,
    com=(0.02, -0.01, 0.3),
    inertia_kgm2=((0.4, 0.01, 0.0), (0.01, 0.45, 0.0), (0.0, 0.0, 0.6)),
    wrenches=((0.0, 60.0, -100.0, 2.0, 0.0, 0.0),),
    leg_stiffness_N_per_m=2e7,
)
#: on the axis, equal moments about x and y: the neutral pose has two equal first frequencies
SYMMETRIC = Physics(
    unit_m=0.1, mass_kg=30.0, com=(0.0, 0.0, 0.5), inertia_kgm2=((0.1, 0, 0), (0, 0.1, 0), (0, 0, 0.15)),
    leg_stiffness_N_per_m=1e7,
)  # fmt: skip
DESIGN = np.array([2.6, 0.35, 1.6, 0.25, 1.3])
RNG = np.random.default_rng(7)
OFFSETS = np.column_stack([RNG.uniform(-0.15, 0.15, (12, 3)), np.radians(RNG.uniform(-12, 12, (12, 3)))])
ALL = list(range(5))


def _reference(physics: Physics, design, offset):
    """(forces (C, 6) N, first frequency Hz) by the reference, and its K, M_rb (SI)."""
    base, platform = reference.joints(design)
    forces, stiffness, mass, frequencies = reference.physics_reference(
        base, platform, offset + [0, 0, design[4], 0, 0, 0], physics.unit_m, physics.gravity_m_s2,
        physics.mass_kg, physics.com, physics.inertia_kgm2, physics.wrenches, physics.leg_stiffness_N_per_m,
    )  # fmt: skip
    return forces, frequencies[0], stiffness, mass


@pytest.mark.parametrize("scale", [1.0, 1.7])
def test_forces_and_first_frequency_equal_the_reference(scale):
    """In any NLP unit (`scale` design units each) the forces are the reference's and the first
    frequency is the least root of the generalised eigenproblem K v = lambda M_rb v."""
    arrays = PhysicsArrays(PHYSICS, scale)
    offsets = OFFSETS.copy()
    offsets[:, :3] /= scale
    numbers = arrays.values(DESIGN / scale, offsets)
    for row, offset in enumerate(OFFSETS):
        forces, first, stiffness, mass = _reference(PHYSICS, DESIGN, offset)
        np.testing.assert_allclose(numbers.forces[row], forces, rtol=1e-9, atol=1e-9 * np.abs(forces).max())
        assert arrays.frequency(numbers.mu[row]) == pytest.approx(first, rel=1e-9)
        generalised = math.sqrt(eigh(stiffness, mass, eigvals_only=True)[0]) / (2 * math.pi)
        assert arrays.frequency(numbers.mu[row]) == pytest.approx(generalised, rel=1e-9)


def _differences(arrays, design, offsets, step=1e-6):
    """Central differences (K, C, 6, 5) of the forces and (K, 5) of mu in each design column."""
    forces, mu = [], []
    for column in range(5):
        delta = np.zeros(5)
        delta[column] = step
        plus, minus = arrays.values(design + delta, offsets), arrays.values(design - delta, offsets)
        forces.append((plus.forces - minus.forces) / (2 * step))
        mu.append((plus.mu - minus.mu) / (2 * step))
    return np.stack(forces, axis=-1), np.stack(mu, axis=-1)


def test_gradients_equal_central_differences():
    arrays = PhysicsArrays(PHYSICS, 1.3)
    design = DESIGN / 1.3
    numbers = arrays.numbers(design, OFFSETS, ALL)
    forces, mu = _differences(arrays, design, OFFSETS)
    np.testing.assert_allclose(numbers.dforces, forces, rtol=1e-6, atol=1e-6 * np.abs(forces).max())
    np.testing.assert_allclose(numbers.dmu, mu, rtol=1e-6, atol=1e-6 * np.abs(mu).max())
    # the free columns are the gradient's columns
    free = arrays.numbers(design, OFFSETS, [1, 4])
    np.testing.assert_array_equal(free.dforces, numbers.dforces[..., [1, 4]])
    np.testing.assert_array_equal(free.dmu, numbers.dmu[:, [1, 4]])


def test_equal_first_frequencies_have_the_gradient_of_each():
    """At the neutral pose of a payload on the axis the first two frequencies are equal (the
    three-fold symmetry), and stay equal for every change of the semi-regular design: the
    gradient of the one member computed is the gradient of both."""
    arrays = PhysicsArrays(SYMMETRIC)
    neutral = np.zeros((1, 6))
    _, first, stiffness, mass = _reference(SYMMETRIC, DESIGN, neutral[0])
    roots = eigh(stiffness, mass, eigvals_only=True)
    assert roots[1] == pytest.approx(roots[0], rel=1e-9)  # a cluster
    numbers = arrays.numbers(DESIGN, neutral, ALL)
    assert arrays.frequency(numbers.mu[0]) == pytest.approx(first, rel=1e-9)
    _, mu = _differences(arrays, DESIGN, neutral)
    np.testing.assert_allclose(numbers.dmu, mu, rtol=1e-6, atol=1e-7 * np.abs(mu).max())
    for column in range(5):  # the second root moves as the first
        delta = np.zeros(5)
        delta[column] = 1e-4
        _, _, stiffness, mass = _reference(SYMMETRIC, DESIGN + delta, neutral[0])
        moved = eigh(stiffness, mass, eigvals_only=True)
        assert moved[1] == pytest.approx(moved[0], rel=1e-8)


BOX = Workspace({"x": (-0.1, 0.1), "y": (-0.1, 0.1), "z": (-0.1, 0.1)}, {"roll": (-5.0, 5.0), "pitch": (-5.0, 5.0)})
BOUNDS = {n: Variable(0.2, 4.0) for n in DESIGN_NAMES} | {"zp": Variable(0.5, 3.0)}
LIMITS = {"leg_force_max_N": 180.0, "natural_frequency_min_hz": 110.0}
POSE_LIMITS = PoseLimits(stroke_ratio=1.5, joint_angle_deg=(60.0, 60.0), base_radius_max=2.0)
STARTS = [[2.0, 0.5, 1.5, 0.5, 1.2], [2.5, 0.4, 1.6, 0.3, 1.5], [1.8, 0.6, 1.4, 0.6, 1.0]]


def _solver(cost, solver="slsqp", **limits):
    physical = PhysicalLimits(**(LIMITS | limits))
    constraints = WorkspaceLimits(POSE_LIMITS, PHYSICS, physical)
    return WorkspaceSolver(cost, BOX, variables=BOUNDS, constraints=constraints, solver=solver)


def _first_round(cost):
    """(the ActiveRowsSolver, the RowSet of its first round, the scaled start design) from STARTS[0]."""
    solver = _solver(cost)
    active, problem = solver._active, solver._first
    base = problem.gauged_start(np.array(STARTS[0])) / problem.scale
    rows = RowSet()
    values, q, physical = active._numbers(base, active.samples)
    active._choose(rows, active.samples, values, q, None, initial=True, physical=physical)
    return active, rows, base


@pytest.mark.parametrize("cost", ["worst_condition_number", "worst_leg_force", "lowest_natural_frequency"])
def test_every_physical_row_has_its_exact_jacobian(cost):
    """The active NLP's rows (the physical cost's and the limits', with the kinematic ones) at
    the first round's poses against central differences of the rows themselves."""
    active, rows, base = _first_round(cost)
    # a physical cost's own limit is not a row (attempts.OWN_LIMITS): the other one is
    assert bool(len(rows.force)) == (cost != "worst_leg_force")
    assert bool(len(rows.frequency)) == (cost != "lowest_natural_frequency")
    nlp = active.nlp(rows, base)
    x = np.append(base[active.free], 0.3)
    jacobian = nlp.evaluate(x)["jac"].copy()
    numeric = np.zeros_like(jacobian)
    for column in range(len(x)):
        delta = np.zeros(len(x))
        delta[column] = 1e-6
        numeric[:, column] = (nlp.evaluate(x + delta)["g"] - nlp.evaluate(x - delta)["g"]) / 2e-6
    np.testing.assert_allclose(jacobian, numeric, rtol=1e-5, atol=1e-6 * np.abs(numeric).max())


@pytest.fixture(scope="module")
def optima():
    """Per physical cost, the active rows' and IPOPT's verified results from each start."""
    costs = ("worst_leg_force", "lowest_natural_frequency")
    both = [(_solver(c), _solver(c, "ipopt")) for c in costs]
    return {
        c: [(a.solve(s, f"s{i}"), b.solve(s, f"s{i}")) for i, s in enumerate(STARTS)] for c, (a, b) in zip(costs, both)
    }


@pytest.mark.slow
def test_active_optima_are_ipopts_and_the_references(optima):
    """Every start: the active rows' optimum verified (the reference agrees over the samples and
    the verify grid: no active pose was left out) and equal to the best of IPOPT's slack form to
    1e-6 (IPOPT ends elsewhere from some starts: a worse local optimum, or no convergence)."""
    offsets = np.vstack([sample_offsets(BOX), verify_offsets(BOX)])
    for cost, results in optima.items():
        reached = [ipopt.objective for _, ipopt in results if ipopt.success]
        best = min(reached) if cost == "worst_leg_force" else max(reached)
        for active, _ in results:
            assert active.success and active.attempts == 1 and active.status == "SLSQP_Succeeded"
            assert active.objective == pytest.approx(best, rel=1e-6)
            design = np.array([active.design[n] for n in DESIGN_NAMES])
            values = [_reference(PHYSICS, design, offset) for offset in offsets[:: max(1, len(offsets) // 40)]]
            if cost == "worst_leg_force":
                worst = max(np.abs(f).max() for f, *_ in values)
                assert worst <= active.verified_objective * (1 + 1e-9)
            else:
                worst = min(first for _, first, *_ in values)
                assert worst >= active.verified_objective * (1 - 1e-9)
            assert active.verified_objective == pytest.approx(active.objective, rel=1e-6)


@pytest.mark.slow
def test_a_limit_that_cannot_hold_is_named_with_its_reach(optima):
    """A force limit below the least worst |f_i| reachable: every cost's start ends at once with a
    failure naming leg_force_N and that least value (within 1 % of worst_leg_force's optimum);
    the frequency limit, which cannot hold under that force limit either, is named with its
    reach below it."""
    least = min(active.objective for active, _ in optima["worst_leg_force"])
    for cost in ("worst_condition_number", "worst_leg_force", "lowest_natural_frequency"):
        result = _solver(cost, leg_force_max_N=0.96 * least).solve(STARTS[1], "tight")
        assert not result.success and result.status == "Limits_Cannot_Hold" and result.attempts == 1
        assert result.failure.startswith(f"leg_force_N max {0.96 * least:g} N cannot be met")
        value = float(result.failure.split(" is ")[1].split(" N")[0])
        assert value == pytest.approx(least, rel=0.01)
        frequency = result.failure.split("; natural_frequency_hz min 110 Hz cannot be met: ")[1]
        assert float(frequency.split(" is ")[1].split(" Hz")[0]) < 110


def test_the_exchange_brings_in_the_limits_active_poses():
    """Sampled at the neutral pose alone, the limits' active poses (both limits bind at this
    cost's optimum: without them it has 189 N and 104 Hz) are all on the verify grid: the
    exchange adds them, and the optimum is the one over every pose."""
    constraints = WorkspaceLimits(POSE_LIMITS, PHYSICS, PhysicalLimits(**LIMITS))
    grid = np.vstack([sample_offsets(BOX), verify_offsets(BOX)])
    sparse = WorkspaceSolver(
        "worst_condition_number", variables=BOUNDS, constraints=constraints, samples=np.zeros((1, 6)), verify=grid
    )
    result = sparse.solve(STARTS[0], "neutral only")
    assert result.success and result.attempts == 1 and result.status == "SLSQP_Succeeded"
    assert len(result.exchange_poses) >= 2
    full = _solver("worst_condition_number").solve(STARTS[0], "every pose")
    assert full.success and result.verified_objective == pytest.approx(full.objective, rel=1e-6)
    design = np.array([result.design[n] for n in DESIGN_NAMES])
    values = [_reference(PHYSICS, design, offset) for offset in grid]
    assert max(np.abs(f).max() for f, *_ in values) == pytest.approx(LIMITS["leg_force_max_N"], rel=1e-6)
    assert min(first for _, first, *_ in values) == pytest.approx(LIMITS["natural_frequency_min_hz"], rel=1e-6)


def test_the_summary_names_a_limit_once_per_cost():
    """Starts that reach one value at mirrored poses: one summary line, each record its pose."""
    from stewart_opt.study.analysis.summary import summarise

    text = "leg_force_N max 150 N cannot be met: the least worst |f_i| under the other limits is 165.7 N"
    records = [
        {"cost": "worst_leg_force", "success": False, "status": "Limits_Cannot_Hold", "objective": None,
         "failure": f"{text} (pose x {x}, y -50, z -25, roll -15, pitch 15, yaw -30, leg {leg})"}
        for x, leg in ((50, 2), (-50, 4), (50, 2))
    ]  # fmt: skip
    (summary,) = summarise(records, ["worst_leg_force"])
    assert summary.failures == {text: 3}


def test_a_start_that_fails_is_solved_again_from_the_elastic_design():
    """On the H-840 sheet, a start near two regular hexagons (a1 ~ a2, b1 ~ b2: an architectural
    singularity): SLSQP on the active rows stops there; the elastic phase's design meets every
    limit and the same attempt from it is the optimum of the sheet's own starts, verified, with
    no IPOPT attempt."""
    from pathlib import Path

    from stewart_opt.study.config.run_config import load_config

    config = load_config(Path(__file__).resolve().parents[2] / "configs" / "datasheet_h840.yaml")
    solver = WorkspaceSolver.from_config(config, "worst_condition_number")
    start = np.array([176.184162, 152.07131, 155.591847, 174.810605, 120.000207])
    first, _ = solver._active_attempt(start, "near", solver._first.gauged_start(start))
    assert not first.success and first.status.startswith("SLSQP_Failed")
    result = solver.solve(start, "near")
    assert result.success and result.attempts == 1 and result.status == "SLSQP_Succeeded"
    optima = [solver.solve(s.design, s.name) for s in config.starts]
    assert result.objective == pytest.approx(min(r.objective for r in optima if r.success), rel=1e-6)


@pytest.mark.parametrize("cost", ["worst_condition_number", "worst_leg_force", "lowest_natural_frequency"])
def test_a_line_search_point_costs_values_alone(cost, monkeypatch):
    """SLSQP asks for the rows alone at its line search's points: no gradient kernel runs there;
    the derivatives asked for later at the same point run once and equal a full evaluation's."""
    from stewart_opt.nlp.active.pose_arrays import PoseArrays

    active, rows, base = _first_round(cost)
    calls = []
    kernels = ((PhysicsArrays, "derivatives"), (PoseArrays, "gradients_of_extremes"), (PoseArrays, "geometry"))
    for owner, name in kernels:
        real = getattr(owner, name)
        monkeypatch.setattr(owner, name, lambda self, *a, real=real, name=name: calls.append(name) or real(self, *a))
    nlp = active.nlp(rows, base)
    x = np.append(base[active.free], 0.3)
    constraints = nlp.constraints()[0]
    g = constraints["fun"](x).copy()
    assert calls == [] and (nlp.evaluations, nlp.derivative_evaluations) == (1, 0)
    jacobian = constraints["jac"](x).copy()
    assert len(calls) == len(set(calls)) >= 2 and (nlp.evaluations, nlp.derivative_evaluations) == (1, 1)
    fresh = active.nlp(rows, base).evaluate(x)
    np.testing.assert_array_equal(g, fresh["g"])
    np.testing.assert_array_equal(jacobian, fresh["jac"])


def test_a_solve_records_the_jacobians_it_computed(monkeypatch):
    """The record's evaluation counts are the points whose rows (g) and whose Jacobians (jac_g)
    were computed, counted at M's eigenpairs and at their gradients: fewer Jacobians than
    points from this start, whose line search tried points it did not step to."""
    from stewart_opt.nlp.active.pose_arrays import PoseArrays

    calls = {"extreme_values": 0, "gradients_of_extremes": 0}
    for name in calls:
        real = getattr(PoseArrays, name)

        def counted(self, *args, real=real, name=name):
            calls[name] += 1
            return real(self, *args)

        monkeypatch.setattr(PoseArrays, name, counted)
    counts = _solver("worst_condition_number").solve(STARTS[0], "s0").evaluations
    assert counts["f"] == counts["g"] == calls["extreme_values"]
    assert counts["grad_f"] == counts["jac_g"] == calls["gradients_of_extremes"]
    assert 0 < counts["jac_g"] < counts["g"]


def test_the_force_rows_hold_exactly_where_the_force_is_within_its_limit():
    """phi_F(f) = log(1 + (f / F)^2): the limit row log 2 - phi_F(f) >= 0 exactly where |f| <= F,
    the epigraph's value back to |f| by force_from_epigraph, the slope at most 1 / F (at |f| = F)
    and about 2 / |f| far above F; against the closed forms and central differences."""
    from stewart_opt.nlp.active.physics_rows import _log_slope, force_epigraph, force_from_epigraph

    limit = 250.0
    for force in (-limit * (1 + 1e-9), limit * (1 + 1e-9)):
        assert math.log(2.0) - force_epigraph(force, limit) < 0
    for force in (-limit, -limit * (1 - 1e-9), 0.0, 0.3 * limit, limit * (1 - 1e-9)):
        assert math.log(2.0) - force_epigraph(force, limit) >= 0
    forces = np.concatenate([np.linspace(-3e4, 3e4, 2001), [1e-300, -5e-324, limit]])
    for force in forces:
        assert force_from_epigraph(float(force_epigraph(force, limit)), limit) == pytest.approx(
            abs(force), rel=1e-12, abs=1e-9
        )
    slopes = _log_slope(forces, limit)
    assert np.max(np.abs(slopes)) <= 1 / limit * (1 + 1e-12)
    step = 1e-3
    numeric = (force_epigraph(forces + step, limit) - force_epigraph(forces - step, limit)) / (2 * step)
    np.testing.assert_allclose(slopes, numeric, rtol=1e-6, atol=1e-12)
    assert _log_slope(1e4 * limit, limit) == pytest.approx(2 / (1e4 * limit), rel=1e-6)


def test_a_frequency_costs_first_round_takes_the_nearly_tied_samples():
    """The first round of lowest_natural_frequency holds every sample whose first frequency is
    within INITIAL_FREQUENCY_SHARE of the lowest at the start (with the 4 worst), by the
    frequencies of model/workspace_physics.py at the samples."""
    from stewart_opt.model.workspace_physics import physics_over_poses
    from stewart_opt.nlp.active import active_rows

    active, rows, base = _first_round("lowest_natural_frequency")
    scale = _solver("lowest_natural_frequency")._first.scale
    samples = sample_offsets(BOX)
    frequencies = physics_over_poses(base * scale, samples, PHYSICS).first_frequency  # the design's lengths
    near = frequencies <= frequencies.min() * (1 + active_rows.INITIAL_FREQUENCY_SHARE)
    assert near.sum() > active_rows.INITIAL_COST_POSES  # the rule adds poses here
    chosen = rows.cost.copy()
    chosen[:, :3] *= scale  # the NLP's unit back to the design's
    for offset in samples[near]:
        assert np.any(np.all(np.abs(chosen - offset) < 1e-9, axis=1)), offset
