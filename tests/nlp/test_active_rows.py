"""The active-rows NLP (nlp/active_nlp.py, nlp/pose_arrays.py): the extreme eigenvalues of
M^T M against the reference model's SVD and their gradients against finite differences of it
(poses with a double smallest eigenvalue included), every row's Jacobian against finite
differences of the rows (cost, leg-length, joint-angle, stroke, base-radius and gauge rows), and
mutations of the gradients that must fail these comparisons."""

import math
import threading
from pathlib import Path

import numpy as np
import pytest
import reference

from stewart_opt.model.limits import PoseLimits
from stewart_opt.model.three_points import ThreePoints
from stewart_opt.model.workspace import Workspace
from stewart_opt.nlp.active.active_nlp import RowSet
from stewart_opt.nlp.active.active_rows import ACTIVE_COSTS, INITIAL_COST_POSES, INITIAL_PER_LEG
from stewart_opt.nlp.active.pose_arrays import PoseArrays
from stewart_opt.nlp.problems.workspace_problem import pose_matrix
from stewart_opt.nlp.workspace.solver import WorkspaceSolver

DEG = math.pi / 180
DESIGN = np.array([2.0, 0.5, 1.5, 0.5, 1.2])
#: the first two keep the three-fold symmetry (neutral; z + yaw): a double smallest eigenvalue
OFFSETS = np.array(
    [
        [0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [0.0, 0.0, 0.1, 0.0, 0.0, 7 * DEG],
        [0.12, 0.0, 0.1, 0.0, 8 * DEG, 0.0],
        [-0.1, 0.12, -0.1, 8 * DEG, 0.0, 5 * DEG],
    ]
)
FREE = [0, 1, 2, 3, 4]


def reference_extremes(design, offsets=OFFSETS) -> np.ndarray:
    """(K, 2): sigma_min(M)^2 and sigma_max(M)^2 by the reference model's SVD."""
    base, platform = reference.joints(design)
    out = []
    for offset in offsets:
        pose = np.asarray(offset, dtype=float) + np.array([0, 0, design[4], 0, 0, 0])
        sigma = np.linalg.svd(reference.pose_M(base, platform, platform[[0, 2, 4], :2], pose), compute_uv=False)
        out.append([sigma[-1] ** 2, sigma[0] ** 2])
    return np.array(out)


def _pairs(design=DESIGN):
    return PoseArrays(pose_matrix(ThreePoints(), "M", None)).extremes(design, OFFSETS, FREE)


def _gradient_error(pairs=_pairs, h=1e-6) -> float:
    """The largest relative gap between the gradients of `pairs` and one-sided finite
    differences of the reference eigenvalues, forward and backward (at a double eigenvalue the
    two agree only when the cluster moves as one, as the three-fold symmetry makes it)."""
    _, gradients = pairs()
    centre = reference_extremes(DESIGN)
    worst = 0.0
    for j in FREE:
        step = h * np.eye(5)[j]
        for sign in (1.0, -1.0):
            difference = sign * (reference_extremes(DESIGN + sign * step) - centre) / h  # (K, 2)
            gap = np.abs(difference - gradients[:, :, j]) / (1.0 + np.abs(difference))
            worst = max(worst, float(gap.max()))
    return worst


def test_the_symmetric_poses_have_a_double_smallest_eigenvalue():
    # the cluster case is really exercised
    values = np.linalg.eigvalsh(np.array([_matrix(offset).T @ _matrix(offset) for offset in OFFSETS[:2]]))
    assert np.all(np.abs(values[:, 1] - values[:, 0]) < 1e-12 * values[:, -1])


def _matrix(offset):
    base, platform = reference.joints(DESIGN)
    pose = np.asarray(offset) + np.array([0, 0, DESIGN[4], 0, 0, 0])
    return reference.pose_M(base, platform, platform[[0, 2, 4], :2], pose)


def test_extreme_eigenvalues_are_the_reference_svd_values():
    values, _ = _pairs()
    np.testing.assert_allclose(values, reference_extremes(DESIGN), rtol=1e-12, atol=1e-14)


def test_extreme_gradients_match_finite_differences_clusters_included():
    assert _gradient_error() < 1e-5


@pytest.mark.parametrize("mutation", ["scaled", "swapped"])
def test_a_wrong_eigenvalue_gradient_fails_the_comparison(mutation):
    def wrong():
        values, gradients = _pairs()
        if mutation == "scaled":  # the factor 2 of d lambda = 2 (A v)^T (dA v) lost
            return values, 0.5 * gradients
        return values, gradients[:, ::-1]  # the smallest eigenvalue's gradient for the largest's

    assert _gradient_error(wrong) > 1e-3


# --- every row of the NLP ------------------------------------------------------------------------
BOX = Workspace(
    translation={"x": (-0.12, 0.12), "y": (-0.12, 0.12), "z": (-0.12, 0.12)},
    rotation_deg={"roll": (-6, 6), "pitch": (-6, 6), "yaw": (-6, 6)},
    verify_grid=2,
)
#: every pose limit the active rows carry, near enough to the start's numbers to be rows
LIMITS = PoseLimits(stroke_ratio=1.5, leg_length=(1.0, 1.6), joint_angle_deg=(40.0, 40.0), base_radius_max=2.0)


def _nlp(cost):
    solver = WorkspaceSolver(cost, BOX, constraints=LIMITS)
    active = solver._active
    problem = solver._first
    base = problem.gauged_start(DESIGN) / problem.scale
    rows = RowSet()
    values, q = active.arrays.values(base, active.samples)
    active._choose(rows, active.samples, values, q, None, initial=True)
    nlp = active.nlp(rows, base)
    x = base[active.free]
    if nlp.worst_case:
        x = np.append(x, 0.7)
    return nlp, x


def _row_errors(nlp, x, h=1e-6) -> tuple[float, float, float]:
    """The largest gaps between the NLP's objective gradient, rows Jacobian and gauge Jacobian
    and central finite differences of its objective, rows and gauge row."""
    evaluated = nlp.evaluate(x)
    gradient, jacobian = evaluated["grad"].copy(), evaluated["jac"].copy()
    gauge = nlp.gauge_jacobian(x) if nlp.gauge is not None else np.zeros((1, len(x)))
    fd_gradient, fd_jacobian, fd_gauge = np.zeros_like(gradient), np.zeros_like(jacobian), np.zeros_like(gauge)
    for j in range(len(x)):
        up, down = x.copy(), x.copy()
        up[j] += h
        down[j] -= h
        # evaluate keeps one cache (and its arrays) for the last point: copied at once
        f_up, g_up = nlp.evaluate(up)["f"], nlp.evaluate(up)["g"].copy()
        f_down, g_down = nlp.evaluate(down)["f"], nlp.evaluate(down)["g"].copy()
        fd_gradient[j] = (f_up - f_down) / (2 * h)
        fd_jacobian[:, j] = (g_up - g_down) / (2 * h)
        if nlp.gauge is not None:
            fd_gauge[:, j] = (nlp.gauge_row(up) - nlp.gauge_row(down)) / (2 * h)
    scale = 1.0 + np.abs(fd_jacobian)
    return (
        float(np.max(np.abs(gradient - fd_gradient) / (1.0 + np.abs(fd_gradient)))),
        float(np.max(np.abs(jacobian - fd_jacobian) / scale)),
        float(np.max(np.abs(gauge - fd_gauge))),
    )


@pytest.mark.parametrize("cost", ACTIVE_COSTS)
def test_every_row_has_its_exact_jacobian(cost):
    nlp, x = _nlp(cost)
    # the rows of every kind are there: cost rows (worst case), legs' lengths (columns 0-5),
    # joint angles (6-17), stroke pairs, the base radius, the gauge
    columns = set(nlp.single_column.tolist())
    assert nlp.n_cost == (INITIAL_COST_POSES if nlp.worst_case else 0) and len(nlp.pairs) == 6 * INITIAL_PER_LEG**2
    assert nlp.radius
    assert columns & set(range(6)) and columns & set(range(6, 12)) and columns & set(range(12, 18))
    assert nlp.gauge is not None
    errors = _row_errors(nlp, x)
    assert max(errors) < 1e-6, errors


@pytest.mark.parametrize("cost", ACTIVE_COSTS)
def test_a_wrong_gradient_fails_the_row_check(cost, monkeypatch):
    real = PoseArrays.gradients_of_extremes

    def wrong(self, *args):  # the factor 2 of d lambda = 2 (A v)^T (dA v) lost
        return 0.5 * real(self, *args)

    monkeypatch.setattr(PoseArrays, "gradients_of_extremes", wrong)
    nlp, x = _nlp(cost)
    assert max(_row_errors(nlp, x)) > 1e-3


def test_two_threads_each_get_their_own_numbers():
    # the kernels' buffers are per thread: shared, two threads read each other's poses
    from stewart_opt.nlp.active.pose_arrays import PoseBatch

    arrays = PoseArrays(pose_matrix(ThreePoints(), "M", None))
    rng = np.random.default_rng(0)
    batches = [PoseBatch(rng.uniform(-0.1, 0.1, (8, 6))) for _ in range(2)]
    expected = [arrays.geometry(DESIGN, batch)[0] for batch in batches]
    wrong = []

    def work(index):
        for _ in range(400):
            if not np.array_equal(arrays.geometry(DESIGN, batches[index])[0], expected[index]):
                wrong.append(index)
                return

    threads = [threading.Thread(target=work, args=(i,)) for i in range(2)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert not wrong


class _SingularAtTwoPoses:
    """The real eigenpairs, but lambda_min 0 at the first cost pose and -1e-18 at the second."""

    def __init__(self, real):
        self.real = real

    def extreme_values(self, design, batch):
        values, ends = self.real.extreme_values(design, batch)
        values = values.copy()
        values[0, 0], values[1, 0] = 0.0, -1e-18
        return values, ends

    def gradients_of_extremes(self, *args):
        return self.real.gradients_of_extremes(*args)

    def geometry_values(self, design, batch):
        return self.real.geometry_values(design, batch)

    def geometry(self, design, poses):
        return self.real.geometry(design, poses)


@pytest.mark.parametrize("cost", ACTIVE_COSTS)
def test_a_singular_pose_gives_a_violated_row_without_gradient(cost):
    nlp, x = _nlp(cost)
    nlp.arrays = _SingularAtTwoPoses(nlp.arrays)
    values = nlp.evaluate(x)
    assert np.isfinite(values["f"]) and np.all(np.isfinite(values["grad"])) and np.all(np.isfinite(values["jac"]))
    if nlp.worst_case:
        assert np.all(values["g"][:2] == -1e3)
        assert np.all(values["jac"][:2, : len(nlp.free)] == 0.0)
    else:  # their share of the mean of 1 / cond is 0, the others' as before
        assert np.max(np.abs(values["grad"])) < 10.0


def test_the_round_limit_never_ends_the_exchange_before_a_pool_check():
    # rounds found on the samples alone do not count toward the limit
    from stewart_opt.bench.neutral import bench_starts
    from stewart_opt.nlp.solvers.slsqp import SUCCEEDED
    from stewart_opt.study.config.run_config import load_config

    config = load_config(str(Path(__file__).parents[2] / "configs" / "workspace_designer.yaml"))
    solver = WorkspaceSolver.from_config(config, "worst_condition_number")
    problem = solver._first
    checked = 0
    for start in bench_starts(8, 0):
        run = solver._active.solve(problem.gauged_start(start) / problem.scale, max_rounds=1)
        if run.status == SUCCEEDED:
            assert run.pool_checks >= 1, start
            checked += 1
    assert checked >= 5
