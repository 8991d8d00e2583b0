"""Second-order cluster bounds on the extreme singular values, at a doubled sigma_min.

The design below is three-fold symmetric, so at the neutral pose its two least singular values
of M are equal (checked with numpy's SVD). The references are independent: the numpy model of
tests/reference.py for M(p), numpy's SVD and eigenvalues, scipy's bounded local maximisation.
Each term of the bound is checked against what it claims to cover, so dropping the remainder of
the linearisation or the quadratic residual term makes a check fail.
"""

import itertools
import math

import numpy as np
import pytest
import reference
from scipy.optimize import minimize

from stewart_opt.certify import certify_box, cluster_bound, singular_bounds, vertex_bound
from stewart_opt.certify.interval_model import IntervalModel, design_geometry

DEG = math.pi / 180
SYMMETRIC = [3.17, 0.2, 1.62, 0.2, 2.0]
#: Boxes about the neutral pose (where sigma_min is doubled) and off it, over 3 to 6 axes.
BOXES = [
    ([-0.02, 0, 0, -1 * DEG, -1 * DEG, 0], [0.02, 0, 0, 1 * DEG, 1 * DEG, 0]),
    ([0, 0, -0.03, 0, 0, -2 * DEG], [0, 0, 0.03, 0, 0, 2 * DEG]),
    ([-0.015, -0.015, -0.015, -1 * DEG, -1 * DEG, -1 * DEG], [0.015, 0.015, 0.015, 1 * DEG, 1 * DEG, 1 * DEG]),
    ([0.05, -0.02, 0.02, 2 * DEG, -4 * DEG, 0], [0.09, 0.02, 0.06, 4 * DEG, -1 * DEG, 0]),
]


def _M(offset) -> np.ndarray:
    base, platform = reference.joints(SYMMETRIC)
    pose = np.asarray(offset, dtype=float) + [0, 0, SYMMETRIC[4], 0, 0, 0]
    return reference.pose_M(base, platform, platform[[0, 2, 4], :2], pose)


def _poses(low, high, count=150, seed=3) -> np.ndarray:
    low, high = np.asarray(low), np.asarray(high)
    vertices = np.array(list(itertools.product(*[sorted({a, b}) for a, b in zip(low, high)])))
    return np.vstack([vertices, np.random.default_rng(seed).uniform(low, high, size=(count, 6))])


@pytest.fixture(scope="module")
def boxes():
    """Per box: (low, high, the interval model's values over it, the cluster inputs)."""
    model = IntervalModel(design_geometry(SYMMETRIC))
    out = []
    for low, high in BOXES:
        values = model.over(low, high)
        inputs = singular_bounds.cluster_inputs(values.M, values.centre.M, values.dM, values.deviations)
        out.append((np.array(low), np.array(high), values, inputs))
    return out


def test_the_design_has_a_doubled_sigma_min_at_the_neutral_pose(boxes):
    sigma = np.linalg.svd(_M(np.zeros(6)), compute_uv=False)
    assert abs(sigma[-1] - sigma[-2]) <= 1e-9 * sigma[-1] and sigma[-3] - sigma[-2] > 0.1
    _, _, _, inputs = boxes[0]
    assert cluster_bound.choose_cluster(inputs.low, inputs.high, "bottom")[0] == 2


def _local_max_cond(low, high, starts) -> float:
    active = high > low

    def negative(x):
        offset = low.copy()
        offset[active] = x
        sigma = np.linalg.svd(_M(offset), compute_uv=False)
        return -sigma[0] / sigma[-1]

    bounds = list(zip(low[active], high[active]))
    return max(-minimize(negative, s[active], method="L-BFGS-B", bounds=bounds).fun for s in starts)


@pytest.mark.parametrize("case", range(len(BOXES)))
def test_cluster_bounds_hold_against_sampling_and_local_maximisation(boxes, case):
    low, high, _, inputs = boxes[case]
    sigma_max, sigma_min, cond = cluster_bound.cluster_bounds(inputs)
    assert sigma_max is not None and sigma_min is not None and cond is not None
    poses = _poses(low, high)
    sigma = np.array([np.linalg.svd(_M(p), compute_uv=False) for p in poses])
    conds = sigma[:, 0] / sigma[:, -1]
    worst = max(conds.max(), _local_max_cond(low, high, poses[np.argsort(conds)[-2:]]))
    assert sigma_min <= sigma[:, -1].min() and sigma_max >= sigma[:, 0].max()
    assert cond >= worst
    # second order: the bound is close on these small boxes
    assert cond <= worst * 1.05


def _linear_model_misfit(values, inputs, model, poses) -> float:
    """Largest ||A(p) - (mid + sum_a slopes_a d_a)||_2 over the poses, A(p) = sym(U_k^T M(p) V_k)."""
    U, V = inputs.U[:, model.indices], inputs.V[:, model.indices]
    active = [k for k in range(6) if np.ptp(poses[:, k]) > 0]
    worst = 0.0
    for p in poses:
        X = U.T @ _M(p) @ V
        A = 0.5 * (X + X.T)
        d = (p - values.centre_offset)[active]
        linear = model.mid + np.einsum("a,aij->ij", d, model.slopes)
        worst = max(worst, float(np.linalg.norm(A - linear, 2)))
    return worst


def _eigen_misfit(inputs, model, poses) -> float:
    """Largest |sigma_j(M(p)) - lambda_j(A(p))| over the cluster's values and the poses, less the
    share of Q's rounding (alpha)."""
    U, V = inputs.U[:, model.indices], inputs.V[:, model.indices]
    worst = 0.0
    for p in poses:
        M = _M(p)
        X = U.T @ M @ V
        eig = np.sort(np.linalg.eigvalsh(0.5 * (X + X.T)))
        sigma = np.sort(np.linalg.svd(M, compute_uv=False)[model.indices])
        slack = np.abs(eig) * model.alpha / (1 - model.alpha)
        worst = max(worst, float(np.max(np.abs(sigma - eig) - slack)))
    return worst


@pytest.mark.parametrize("side", ["bottom", "top"])
def test_remainder_and_quadratic_term_cover_what_they_claim(boxes, side):
    for low, high, values, inputs in boxes:
        model = inputs.model(side)
        poses = _poses(low, high, count=60)
        assert _linear_model_misfit(values, inputs, model, poses) <= model.remainder + 1e-12
        assert _eigen_misfit(inputs, model, poses) <= model.quadratic + 1e-12


def test_mutation_remainder_dropped_is_caught(boxes, monkeypatch):
    monkeypatch.setattr(cluster_bound, "remainder_norm", lambda rho: 0.0)
    low, high, values, inputs = boxes[2]
    model = inputs.model("bottom")
    assert model.remainder == 0.0
    assert _linear_model_misfit(values, inputs, model, _poses(low, high, count=60)) > 1e-9


def test_mutation_quadratic_term_dropped_is_caught(boxes, monkeypatch):
    monkeypatch.setattr(cluster_bound, "quadratic_residual", lambda residual, eta: 0.0)
    low, high, _, inputs = boxes[2]
    model = inputs.model("top")
    assert model.quadratic == 0.0
    assert _eigen_misfit(inputs, model, _poses(low, high, count=60)) > 1e-9


@pytest.mark.parametrize("vertex_bounds", [False, True])
def test_one_percent_gap_converges_within_a_box_budget(monkeypatch, vertex_bounds):
    """Three axes about the doubled sigma_min: 1 % within 1000 boxes, with the cluster bounds (the
    vertex bounds off) and with the vertex bounds (Weyl and the first-order forms alone stay near
    10 % there after 1000)."""
    monkeypatch.setattr(vertex_bound, "USE_VERTEX_BOUNDS", vertex_bounds)
    low, high = np.array([-0.1, 0, 0, -5 * DEG, -5 * DEG, 0]), np.array([0.1, 0, 0, 5 * DEG, 5 * DEG, 0])
    result = certify_box(design_geometry(SYMMETRIC), low, high, gap=0.01, max_boxes=1000)
    assert result.status == "certified", result.message
    poses = _poses(low, high, count=300)
    sigma = np.array([np.linalg.svd(_M(p), compute_uv=False) for p in poses])
    conds = sigma[:, 0] / sigma[:, -1]
    worst = max(conds.max(), _local_max_cond(low, high, poses[np.argsort(conds)[-2:]]))
    assert worst * (1 - 1e-12) <= result.cond_upper <= worst * 1.01
    assert result.sigma_min_lower <= sigma[:, -1].min()


def test_without_the_cluster_bounds_the_same_budget_falls_short(monkeypatch):
    """Weyl's bounds and the first-order forms alone, same box and budget: the gap stays well above 1 %."""
    monkeypatch.setattr(singular_bounds, "USE_CLUSTER_BOUNDS", False)
    monkeypatch.setattr(vertex_bound, "USE_VERTEX_BOUNDS", False)
    low, high = np.array([-0.1, 0, 0, -5 * DEG, -5 * DEG, 0]), np.array([0.1, 0, 0, 5 * DEG, 5 * DEG, 0])
    result = certify_box(design_geometry(SYMMETRIC), low, high, gap=0.01, max_boxes=1000)
    assert result.status == "budget" and result.cond_gap > 0.05
