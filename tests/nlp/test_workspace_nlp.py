"""Workspace NLPs: SVD values against the reference model, derivative-free comparison,
constraints on a denser grid, infeasible constraint sets, the J versions."""

import itertools
import math

import numpy as np
import pytest
import reference
from scipy.optimize import minimize

from stewart_opt.model.design import DESIGN_NAMES
from stewart_opt.model.limits import PoseLimits
from stewart_opt.model.workspace import Workspace
from stewart_opt.nlp.problems.problem import Variable
from stewart_opt.nlp.solvers.solve import CONVERGED_STATUSES
from stewart_opt.nlp.workspace.solver import WorkspaceSolver

DEG = math.pi / 180
#: A small box: translations of 0.15 platform radii, tilts of 8 deg (corners: 17 poses).
BOX = Workspace(
    translation={"x": (-0.15, 0.15), "y": (-0.15, 0.15), "z": (-0.15, 0.15)},
    rotation_deg={"roll": (-8, 8)},
    verify_grid=3,
)
#: Task poses for the derivative-free comparison (offsets, radians).
TASK = np.array(
    [
        [0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [0.15, 0.0, 0.1, 0.0, 8 * DEG, 0.0],
        [-0.1, 0.12, -0.1, 8 * DEG, 0.0, 5 * DEG],
        [0.0, -0.15, 0.0, -6 * DEG, -6 * DEG, 0.0],
    ]
)
STARTS = ([2.0, 0.5, 1.5, 0.5, 1.2], [2.5, 0.4, 1.6, 0.3, 1.5], [1.8, 0.6, 1.4, 0.6, 1.0])
BOUNDS = {
    "a1": Variable(0.5, 4.0),
    "a2": Variable(0.2, 4.0),
    "b1": Variable(0.5, 4.0),
    "b2": Variable(0.2, 4.0),
    "zp": Variable(0.5, 4.0),
}
LIMITS = PoseLimits(stroke_ratio=1.6, joint_angle_deg=(50.0, 60.0), base_radius_max=1.8)


def _offset(record: dict) -> np.ndarray:
    return np.array([record[a] for a in ("x", "y", "z")] + [record[a] * DEG for a in ("roll", "pitch", "yaw")])


def reference_values(design, offsets, jacobian="M", length=None):
    """(cond (N,), sigma_min (N,)) of M (or J) by the reference model's SVD."""
    base, platform = reference.joints(design)
    points = platform[[0, 2, 4], :2]
    cond, sigma_min = [], []
    for offset in np.atleast_2d(offsets):
        pose = np.asarray(offset, dtype=float) + np.array([0, 0, design[4], 0, 0, 0])
        if jacobian == "J":
            matrix = reference.pose_J(base, platform, pose, length)
        else:
            matrix = reference.pose_M(base, platform, points, pose)
        sigma = np.linalg.svd(matrix, compute_uv=False)
        cond.append(sigma[0] / sigma[-1])
        sigma_min.append(sigma[-1])
    return np.array(cond), np.array(sigma_min)


REFERENCE_COSTS = {
    "worst_condition_number": lambda cond, sigma: cond.max(),
    "worst_min_singular_value": lambda cond, sigma: sigma.min(),
    "conditioning_index": lambda cond, sigma: np.mean(1 / cond),
}


def _design(result) -> np.ndarray:
    return np.array([result.design[n] for n in DESIGN_NAMES])


@pytest.fixture(scope="module")
def box_solvers():
    return {cost: WorkspaceSolver(cost, BOX) for cost in REFERENCE_COSTS}


@pytest.mark.parametrize("cost", list(REFERENCE_COSTS))
def test_objective_is_the_reference_svd_cost_over_the_samples(box_solvers, cost):
    solver = box_solvers[cost]
    result = solver.solve(STARTS[0], "s0")
    assert result.status in CONVERGED_STATUSES and result.success, result
    design = _design(result)
    added = [_offset(p) for p in result.exchange_poses]
    poses = np.vstack([solver.samples] + ([np.array(added)] if added and cost != "conditioning_index" else []))
    expected = REFERENCE_COSTS[cost](*reference_values(design, poses))
    assert result.objective == pytest.approx(expected, rel=1e-8)
    assert result.to_json()["objective"] == pytest.approx(expected, rel=1e-8)
    # the NLP's own value agrees (the reformulation is exact), to IPOPT's tolerance
    assert result.nlp_objective == pytest.approx(expected, rel=1e-6)
    # verified over samples and verify grid: never better than over the samples alone
    everything = np.unique(np.round(np.vstack([solver.samples, solver.verify]), 12), axis=0)  # each pose once
    verified = REFERENCE_COSTS[cost](*reference_values(design, everything))
    assert result.verified_objective == pytest.approx(verified, rel=1e-8)
    if cost == "worst_condition_number":
        assert result.verified_objective <= result.objective * (1 + 1e-6)


def test_record_keeps_the_solve_keys_and_adds_the_workspace_ones(box_solvers):
    record = box_solvers["worst_condition_number"].solve(STARTS[1], "s1").to_json()
    for key in ("cost", "start", "status", "success", "iterations", "wall_time_s", "design", "objective", "cond_M"):
        assert key in record
    for key in ("verified_objective", "worst_pose", "exchange_rounds", "constraint_violation", "verify_time_s"):
        assert key in record
    assert set(record["worst_pose"]) == {"x", "y", "z", "roll", "pitch", "yaw"}
    solver = box_solvers["worst_condition_number"]
    added = [_offset(p) for p in record["exchange_poses"]]
    everything = np.vstack([solver.samples, solver.verify] + ([np.array(added)] if added else []))
    assert record["workspace"]["poses"] == len(np.unique(np.round(everything, 12), axis=0))
    assert record["constraint_violation"] == 0.0


def _reference_violation(design, offsets, limits: PoseLimits) -> float:
    """Largest relative violation of the limits over the offsets, by the reference model."""
    base, platform = reference.joints(design)
    lengths, base_angles, platform_angles = [], [], []
    for offset in offsets:
        pose = offset + np.array([0, 0, design[4], 0, 0, 0])
        lengths.append(np.linalg.norm(reference.leg_vectors(base, platform, pose), axis=1))
        a, b = reference.joint_angles_deg(base, platform, pose)
        base_angles.append(a)
        platform_angles.append(b)
    lengths = np.array(lengths)
    worst = [(lengths.max(axis=0) / lengths.min(axis=0)).max() / limits.stroke_ratio - 1]
    worst.append(math.cos(math.radians(limits.base_angle)) - np.cos(np.radians(base_angles)).min())
    worst.append(math.cos(math.radians(limits.platform_angle)) - np.cos(np.radians(platform_angles)).min())
    worst.append(reference.hexagon(design[0], design[1])[0] / limits.base_radius_max - 1)
    return max(worst)


def _dense_grid(workspace: Workspace, levels: int) -> np.ndarray:
    axes = [np.linspace(low, high, levels) if low < high else [low] for low, high in workspace.axis_ranges()]
    return np.array(list(itertools.product(*axes)))


@pytest.fixture(scope="module")
def constrained_results():
    out = {}
    for cost in REFERENCE_COSTS:
        solver = WorkspaceSolver(cost, BOX, variables=BOUNDS, constraints=LIMITS)
        out[cost] = [solver.solve(start, f"s{i}") for i, start in enumerate(STARTS)]
    return out


@pytest.mark.slow
@pytest.mark.parametrize("cost", list(REFERENCE_COSTS))
def test_successful_results_satisfy_their_constraints_on_a_denser_grid(constrained_results, cost):
    results = constrained_results[cost]
    assert sum(r.status in CONVERGED_STATUSES for r in results) >= 2, [r.status for r in results]
    dense = _dense_grid(BOX, 5)  # verify grid has 3 levels
    for result in results:
        if result.success:
            assert result.constraint_violation <= 1e-6
            assert _reference_violation(_design(result), dense, LIMITS) <= 1e-6
            assert result.design["a2"] >= 0.2 - 1e-12 and result.design["b2"] >= 0.2 - 1e-12


def test_an_infeasible_constraint_set_is_a_result_not_a_crash():
    # legs cannot stay within a 1 % stroke over the task poses' 0.2 in z when zp <= 1
    bounds = BOUNDS | {"zp": Variable(0.5, 1.0), "a1": Variable(0.5, 1.5)}
    solver = WorkspaceSolver(
        "worst_condition_number",
        samples=TASK,
        variables=bounds,
        constraints=PoseLimits(stroke_ratio=1.01),
        ipopt_options={"max_iter": 150},
        max_rounds=1,
    )
    result = solver.solve(STARTS[2], "infeasible")
    record = result.to_json()
    assert not result.success and record["success"] is False
    assert record["status"] not in CONVERGED_STATUSES
    assert record["constraint_violation"] is not None and record["constraint_violation"] > 1e-6
    assert record["failure"] and record["status"] in record["failure"]


def test_every_unsuccessful_workspace_solve_says_why():
    solver = WorkspaceSolver(
        "worst_min_singular_value", samples=TASK, ipopt_options={"max_iter": 2}, max_rounds=0, solver="ipopt"
    )
    record = solver.solve(STARTS[0], "two iterations").to_json()
    assert record["success"] is False and record["status"] == "Maximum_Iterations_Exceeded"
    assert record["failure"] == "IPOPT did not converge (Maximum_Iterations_Exceeded)"


def test_an_slsqp_failure_says_why_and_ipopt_takes_over(monkeypatch):
    import stewart_opt.nlp.solvers.slsqp as slsqp

    monkeypatch.setattr(slsqp, "DEFAULT_SLSQP", slsqp.DEFAULT_SLSQP | {"maxiter": 2})
    solver = WorkspaceSolver("worst_min_singular_value", samples=TASK, max_rounds=0)
    assert solver.attempts[0] == ("active", "slsqp") and all(a[1] != "slsqp" for a in solver.attempts[1:])
    for attempt in (solver.attempts[0], ("rows", "slsqp")):  # the active rows and the rows form
        record = solver._solve_attempt(STARTS[0], "two iterations", attempt).to_json()
        assert record["success"] is False and record["status"].startswith("SLSQP_Failed_9"), attempt
        assert record["failure"] == f"SLSQP did not converge ({record['status']})"
    result = solver.solve(STARTS[0], "two iterations")  # the IPOPT attempts follow
    assert result.success and result.status == "Solve_Succeeded" and result.attempts >= 2, result


def test_the_j_version_is_the_svd_cost_of_j():
    solver = WorkspaceSolver("worst_condition_number", samples=TASK, jacobian="J", length=1.0)
    result = solver.solve(STARTS[0], "j")
    assert result.status in CONVERGED_STATUSES, result
    cond, _ = reference_values(_design(result), TASK, jacobian="J", length=1.0)
    assert result.objective == pytest.approx(cond.max(), rel=1e-8)
    assert result.nlp_objective == pytest.approx(cond.max(), rel=1e-6)


def _nelder_mead_best(cost, offsets, limits: PoseLimits | None, starts) -> float:
    """Best value of Nelder-Mead on the reference SVD cost (gauge: platform radius 1, the
    bounds and constraints as an extreme barrier)."""
    sign = 1.0 if cost == "worst_condition_number" else -1.0
    lower = np.array([BOUNDS[n].lower for n in DESIGN_NAMES])
    upper = np.array([BOUNDS[n].upper for n in DESIGN_NAMES])

    def f(u):
        design = np.array(u, dtype=float)
        radius = reference.hexagon(design[2], design[3])[0]
        if radius <= 1e-9:
            return 1e6
        design = design / radius
        if np.any(design < lower) or np.any(design > upper):
            return 1e6
        if limits is not None and _reference_violation(design, offsets, limits) > 0:
            return 1e6
        value = REFERENCE_COSTS[cost](*reference_values(design, offsets))
        return sign * value if np.isfinite(value) else 1e6

    best = math.inf
    options = {"xatol": 1e-10, "fatol": 1e-13, "maxiter": 3000, "maxfev": 5000, "adaptive": True}
    for start in starts:
        result = minimize(f, start, method="Nelder-Mead", options=options)
        result = minimize(f, result.x, method="Nelder-Mead", options=options)
        best = min(best, result.fun)
    return sign * best


@pytest.mark.slow
@pytest.mark.parametrize("limits", [None, LIMITS], ids=["unconstrained", "constrained"])
@pytest.mark.parametrize("cost", ["worst_condition_number", "worst_min_singular_value"])
def test_no_derivative_free_result_beats_ipopt(cost, limits):
    solver = WorkspaceSolver(cost, samples=TASK, variables=BOUNDS, constraints=limits)
    results = [solver.solve(start, f"s{i}") for i, start in enumerate(STARTS)]
    values = [r.objective for r in results if r.status in CONVERGED_STATUSES and r.success]
    assert values, [r.status for r in results]
    ipopt_best = min(values) if cost == "worst_condition_number" else max(values)
    starts = [np.array(s) / reference.hexagon(s[2], s[3])[0] for s in STARTS[:2]]
    nelder_mead = _nelder_mead_best(cost, TASK, limits, starts)
    gap = (ipopt_best - nelder_mead) if cost == "worst_condition_number" else (nelder_mead - ipopt_best)
    assert gap <= 1e-6 * abs(ipopt_best), (ipopt_best, nelder_mead)


def test_leg_clearance_is_an_exact_constraint():
    # without it the optimum collapses joint pairs (clearance 0); with it the legs stay d apart
    bounds = BOUNDS | {"a2": Variable(0.0, 4.0), "b2": Variable(0.0, 4.0)}
    gap = 0.25
    solver = WorkspaceSolver(
        "worst_condition_number", samples=TASK, variables=bounds, constraints=PoseLimits(leg_clearance=gap)
    )
    result = solver.solve(STARTS[0], "clear")
    assert result.status in CONVERGED_STATUSES and result.success, result
    design = _design(result)
    base, platform = reference.joints(design)
    distances = []
    for offset in TASK:
        joints = reference.world_joints(platform, offset + np.array([0, 0, design[4], 0, 0, 0]))
        for i, j in itertools.combinations(range(6), 2):
            distances.append(reference.segment_distance_sampled(base[i], joints[i], base[j], joints[j], count=401))
    # the sampled distance is an upper bound of the exact one, itself >= gap
    assert min(distances) >= gap * (1 - 1e-6)
    assert min(distances) <= gap * 1.01  # the constraint is active


def test_a_diverged_objective_maps_to_inf_not_an_overflow():
    # the NLP objective is log cond^2 (or -log sigma^2): a diverged iterate can be far past exp's range
    from stewart_opt.nlp.costs.workspace_costs import WORKSPACE_COST_FORMS

    assert WORKSPACE_COST_FORMS["worst_condition_number"].from_objective(1e6) == math.inf
    assert WORKSPACE_COST_FORMS["worst_min_singular_value"].from_objective(-1e6) == math.inf
    assert math.isclose(WORKSPACE_COST_FORMS["worst_condition_number"].from_objective(2 * math.log(3.0)), 3.0)


@pytest.mark.parametrize("cost", ["worst_condition_number", "worst_min_singular_value"])
def test_the_first_round_holds_the_samples_worst_at_the_start(box_solvers, cost):
    solver = box_solvers[cost]
    start = np.array([2.0, 0.5, 1.0, 1.0, 1.2])  # platform circumradius 1: the gauge leaves it
    assert reference.hexagon(start[2], start[3])[0] == pytest.approx(1.0)
    cond, sigma_min = reference_values(start, solver.samples)
    badness = cond if cost == "worst_condition_number" else -sigma_min
    count = len(solver._first.offsets)
    assert 0 < count < len(solver.samples)  # the first NLP is smaller than the sample set
    expected = solver.samples[np.sort(np.argsort(-badness)[:count])]
    cost_set, _ = solver._initial_sets(start)
    np.testing.assert_array_equal(cost_set, expected)
