"""The eigenpair form of the worst-case costs: at the pairs of `eigh` the equality rows vanish and
the cost rows are the reference model's SVD values; the eigenvalue the rows define moves with the
design as finite differences of that SVD say (implicit function theorem); the optima on
workspace_demo equal the rows form's; a pair started off its extreme is caught by the exchange."""

import casadi as ca
import numpy as np
import pytest
import reference
from test_extreme_rows import COSTS, DESIGN, OFFSETS, reference_rows
from test_workspace_optima import CONFIGS, PREVIOUS, _check, _start

from stewart_opt.model.three_points import ThreePoints
from stewart_opt.nlp import eigen_pairs
from stewart_opt.nlp.eigen_pairs import eigen_pair_rows, initial_pairs
from stewart_opt.nlp.exchange import WorkspaceSolver
from stewart_opt.nlp.workspace_costs import get_workspace_cost
from stewart_opt.nlp.workspace_problem import pose_matrix
from stewart_opt.study.config import load_config


def _pairs(cost_name, offsets=OFFSETS):
    matrix = pose_matrix(ThreePoints(), "M", None)
    design = ca.SX.sym("design", 5)
    pairs = eigen_pair_rows(matrix, design, [ca.DM(o) for o in offsets], get_workspace_cost(cost_name).rows)
    functions = ca.Function("pairs", [design, pairs.variables], [pairs.rows, pairs.extremes])
    jacobians = ca.Function(
        "jacobians",
        [design, pairs.variables],
        [ca.jacobian(pairs.rows, pairs.variables), ca.jacobian(pairs.rows, design)],
    )
    start, extremes = initial_pairs(pairs, matrix.map(len(offsets)), DESIGN, np.asarray(offsets).ravel())
    return pairs, functions, jacobians, start, extremes


@pytest.mark.parametrize("cost_name", COSTS)
def test_at_the_pairs_of_eigh_the_rows_vanish_and_the_cost_rows_are_the_svd_values(cost_name):
    pairs, functions, _, start, extremes = _pairs(cost_name)
    rows, values = (np.array(v).ravel() for v in functions(DESIGN, start))
    assert np.max(np.abs(rows)) < 1e-10
    expected = reference_rows(cost_name, DESIGN)
    np.testing.assert_allclose(values, expected, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(extremes, expected, rtol=1e-10, atol=1e-12)


@pytest.mark.parametrize("cost_name", COSTS)
def test_the_eigenvalues_of_the_rows_move_as_the_svd_does(cost_name):
    # poses off the symmetry axis (simple extreme eigenvalues): d(pairs)/d(design) from the
    # equality rows, d lambda against central differences of the reference SVD
    offsets = OFFSETS[2:]
    pairs, _, jacobians, start, _ = _pairs(cost_name, offsets)
    by_pairs, by_design = (np.array(m) for m in jacobians(DESIGN, start))
    motion = -np.linalg.solve(by_pairs, by_design)  # (pair variables, 5)
    n = pairs.n
    h = 1e-6
    for k in range(len(offsets)):
        for p, (index, _) in enumerate(pairs.used):
            row = (k * len(pairs.used) + p) * (n + 1) + n  # lambda of this pose and pair
            fd = np.array(
                [
                    _reference_eigenvalue(DESIGN + h * e, offsets[k], index)
                    - _reference_eigenvalue(DESIGN - h * e, offsets[k], index)
                    for e in np.eye(5)
                ]
            ) / (2 * h)
            np.testing.assert_allclose(motion[row], fd, rtol=1e-6, atol=1e-7)


def _reference_eigenvalue(design, offset, index):
    """The eigenvalue `index` (0 smallest, -1 largest) of M^T M by the reference model's SVD."""
    base, platform = reference.joints(design)
    points = platform[[0, 2, 4], :2]
    pose = np.asarray(offset, dtype=float) + np.array([0, 0, design[4], 0, 0, 0])
    sigma = np.linalg.svd(reference.pose_M(base, platform, points, pose), compute_uv=False)
    return (sigma[0] if index == -1 else sigma[-1]) ** 2


DEMO = [key for key in PREVIOUS if key[0] == "workspace_demo"]


@pytest.fixture(scope="module")
def demo_solvers():
    config = load_config(CONFIGS / "workspace_demo.yaml")
    # interpreted functions: the test does not wait for the compiler
    return config, {
        cost: WorkspaceSolver.from_config(config, cost, form="eigen", compiled=False) for _, cost, _ in DEMO
    }


@pytest.mark.parametrize("key", DEMO, ids=lambda k: k[1])
def test_the_optimum_equals_the_rows_forms(demo_solvers, key):
    config, solvers = demo_solvers
    solver = solvers[key[1]]
    start = _start(config, key[2])
    result = solver.solve(start.design, start.name)
    assert result.attempts == 1, "the eigenpair form alone reaches it"
    _check(config, solver, result, PREVIOUS[key])


@pytest.mark.parametrize("recheck", [True, False])
def test_a_pair_started_off_its_extreme_is_caught_by_the_exchange(monkeypatch, recheck):
    # 8 samples, all in the first round's NLP, no verify grid: no pose outside the NLP can be
    # worse, so only the check of the NLP's own cost poses finds the first round's smallest pair
    # started at the second smallest eigenvalue (the NLP then bounds the wrong eigenvalue)
    config = load_config(CONFIGS / "workspace_demo.yaml")
    solver = WorkspaceSolver.from_config(config, "worst_condition_number", form="eigen", compiled=False)
    samples = solver.samples[:8]
    kwargs = dict(
        workspace=None,
        variables=config.variables,
        gauge=config.gauge,
        constraints=solver.limits,
        samples=samples,
        verify=np.zeros((0, 6)),
    )
    solver = WorkspaceSolver("worst_condition_number", form="eigen", compiled=False, **kwargs)
    rows = WorkspaceSolver("worst_condition_number", form="rows", **kwargs)
    solver.attempts = solver.attempts[:1]
    calls = []
    original = eigen_pairs.initial_pairs

    def off_extreme(pairs, matrices, design, offsets):
        start, extremes = original(pairs, matrices, design, offsets)
        if not calls:
            n, count = pairs.n, pairs.count
            a = np.asarray(matrices(design, np.asarray(offsets).reshape(count, 6).T)).reshape(n, count, n)
            values, vectors = np.linalg.eigh(np.einsum("rki,rkj->kij", a, a))
            per_pose = start.reshape(count, len(pairs.used), n + 1)
            per_pose[:, 1, :n] = vectors[:, :, 1]
            per_pose[:, 1, n] = values[:, 1]
        calls.append(1)
        return start, extremes

    monkeypatch.setattr("stewart_opt.nlp.workspace_problem.initial_pairs", off_extreme)
    if not recheck:
        exchange = solver._exchange
        monkeypatch.setattr(solver, "_exchange", lambda *arguments: exchange(*arguments[:6], False))
    start = _start(config, "wide_base")
    result = solver.solve(start.design, start.name)
    if recheck:
        expected = rows.solve(start.design, start.name)
        assert expected.success and result.success and result.exchange_rounds >= 1, result.round_statuses
        assert abs(result.objective - expected.objective) <= 1e-7 * expected.objective
    else:
        # the mutation: the wrong eigenvalue's value is below the SVD's, the result unverified
        assert not result.success and result.objective_mismatch, result.round_statuses
