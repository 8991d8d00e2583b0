"""Branch and bound over workspace boxes: the proven bounds against dense sampling and local search.

The reference is the independent numpy model (tests/reference.py): cond(M), sigma_min, legs and
joint angles at random poses and the box vertices, then scipy's bounded local maximisation of
cond(M) from the best of them. A bound below that reference would be a bug; so is a mutation
(a sub-box skipped, Weyl's margin dropped) that still passes.
"""

import itertools
import math

import numpy as np
import pytest
import reference
from conftest import FIG4
from scipy.optimize import minimize

from stewart_opt.certify import branch_and_bound, certify_box, certify_workspace, singular_bounds, vertex_bound
from stewart_opt.certify.interval_model import design_geometry
from stewart_opt.model.clearance import leg_clearance
from stewart_opt.model.workspace import Workspace, sample_offsets, verify_offsets
from stewart_opt.model.workspace_indices import evaluate_over_poses

DEG = math.pi / 180
CASES = [
    (FIG4["b"], [0, 0, 0, 0, 0, 0], [0, 0, 0, 0, 0, 30 * DEG]),
    (FIG4["a"], [-0.1, 0, 0, -5 * DEG, 0, 0], [0.1, 0, 0, 5 * DEG, 0, 0]),
    ([2.2, 0.4, 1.5, 0.3, 1.3], [0, 0, 0, 0, 2 * DEG, -5 * DEG], [0, 0, 0, 0, 6 * DEG, 5 * DEG]),
]
GAP = 0.05


def _reference(design, offset):
    """(cond(M), sigma_min, legs (6,), base angles (6,), platform angles (6,), clearance) at an offset."""
    base, platform = reference.joints(design)
    pose = np.asarray(offset) + [0, 0, design[4], 0, 0, 0]
    sigma = np.linalg.svd(reference.pose_M(base, platform, platform[[0, 2, 4], :2], pose), compute_uv=False)
    legs = np.linalg.norm(reference.leg_vectors(base, platform, pose), axis=1)
    base_angle, platform_angle = reference.joint_angles_deg(base, platform, pose)
    clearance = leg_clearance(base, reference.world_joints(platform, pose))
    return sigma[0] / sigma[-1], sigma[-1], legs, base_angle, platform_angle, float(clearance)


def _dense(design, low, high, count=600):
    """Reference values at the vertices and random offsets, and the local maximum of cond from the best."""
    low, high = np.array(low), np.array(high)
    vertices = np.array(list(itertools.product(*[sorted({a, b}) for a, b in zip(low, high)])))
    offsets = np.vstack([vertices, np.random.default_rng(5).uniform(low, high, size=(count, 6))])
    values = [_reference(design, offset) for offset in offsets]
    cond = np.array([v[0] for v in values])
    active = high > low

    def negative_cond(x):
        offset = low.copy()
        offset[active] = x
        return -_reference(design, offset)[0]

    best = -np.inf
    for start in offsets[np.argsort(cond)[-3:]]:
        found = minimize(negative_cond, start[active], method="L-BFGS-B", bounds=list(zip(low[active], high[active])))
        best = max(best, -found.fun)
    return {
        "cond": max(best, cond.max()),
        "sigma_min": min(v[1] for v in values),
        "legs": np.array([v[2] for v in values]),
        "base": max(v[3].max() for v in values),
        "platform": max(v[4].max() for v in values),
        "clearance": min(v[5] for v in values),
    }


@pytest.fixture(scope="module", params=["float", "arb"])
def certified(request):
    """The three cases certified with either interval model (numpy intervals, arb balls)."""
    results = []
    for index, (design, low, high) in enumerate(CASES):
        geometry = design_geometry(design)
        results.append(
            certify_box(geometry, low, high, gap=GAP, max_boxes=4000, clearance=index == 2, backend=request.param)
        )
    return results


@pytest.fixture(scope="module")
def dense():
    return [_dense(design, low, high) for design, low, high in CASES]


@pytest.mark.parametrize("case", range(len(CASES)))
def test_cond_bound_is_above_sampling_and_local_maximisation(certified, dense, case):
    result, ref = certified[case], dense[case]
    assert result.status == "certified", result.message
    assert result.cond_upper >= ref["cond"] * (1 - 1e-12)
    assert result.cond_lower <= result.cond_upper
    assert result.cond_gap <= GAP
    # the best value found is a value at a pose: no larger than the reference's maximum by more than rounding
    assert result.cond_lower <= ref["cond"] * (1 + 1e-9)
    assert result.cond_upper <= ref["cond"] * (1 + GAP) + 1e-12


@pytest.mark.parametrize("case", range(len(CASES)))
def test_leg_and_angle_bounds_contain_the_sampled_extremes(certified, dense, case):
    result, ref = certified[case], dense[case]
    legs = ref["legs"]
    assert np.all(result.leg_length[:, 0] <= legs.min(axis=0))
    assert np.all(result.leg_length[:, 1] >= legs.max(axis=0))
    assert result.stroke_ratio_upper >= np.max(legs.max(axis=0) / legs.min(axis=0))
    assert result.base_angle_deg[0] >= ref["base"] and result.platform_angle_deg[0] >= ref["platform"]
    assert result.sigma_min_lower <= ref["sigma_min"]
    assert result.sigma_min_lower >= ref["sigma_min"] * (1 - 2 * GAP)
    if result.clearance_lower is not None:
        assert 0 < result.clearance_lower <= ref["clearance"]


def test_json_record_has_the_documented_keys(certified):
    record = certified[0].to_json()
    assert set(record["cond_M"]) == {"upper", "lower", "lower_pose"}
    assert set(record["min_sigma_M"]) == {"lower", "upper"}
    assert len(record["leg_length"]) == 6 and record["stroke_ratio"]["upper"] > 1
    assert {"base", "platform"} <= set(record["joint_angle_deg"])
    assert {"gap", "boxes", "seconds", "leg_clearance"} <= set(record)


def test_backend_is_checked():
    design, low, high = CASES[0]
    with pytest.raises(ValueError, match="backend"):
        certify_box(design_geometry(design), low, high, backend="codac")


def test_cond_J_is_bounded_too():
    design, low, high = CASES[0]
    result = certify_box(design_geometry(design, length=1.0), low, high, gap=GAP, max_boxes=2000, jacobian="J")
    base, platform = reference.joints(design)
    offsets = np.linspace(low, high, 301)
    cond = [np.linalg.cond(reference.pose_J(base, platform, o + [0, 0, design[4], 0, 0, 0], 1.0)) for o in offsets]
    assert result.status == "certified" and result.cond_upper >= max(cond) * (1 - 1e-12)
    assert "cond_J" in result.to_json()


def test_yaw_80_95_is_refused_as_singular_where_samples_miss_it():
    """Fig. 4 (b) is singular at yaw 90 deg: corners and a verify grid see a finite worst cond(M)."""
    design = FIG4["b"]
    workspace = Workspace(rotation_deg={"yaw": (80, 95)}, verify_grid=3)
    sampled = evaluate_over_poses(design, np.vstack([sample_offsets(workspace), verify_offsets(workspace)]))
    assert np.all(np.isfinite(sampled.cond_M)) and sampled.worst_cond_M < 200
    result = certify_workspace(design, workspace, gap=0.01, max_boxes=3000)
    assert result.status == "singular" and result.cond_upper is None
    assert abs(math.degrees(result.singular_pose[5]) - 90) < 0.01
    assert result.to_json()["cond_M"]["upper"] is None and "singular" in result.message


def test_budget_reached_gives_the_bounds_so_far():
    design, low, high = CASES[2]
    for budget in (20, 35, 50):
        result = certify_box(design_geometry(design), low, high, gap=1e-4, max_boxes=budget)
        assert result.status == "budget" and "budget" in result.message
        assert result.cond_upper is None or result.cond_upper >= result.cond_lower
        # the budget is a maximum, and used up to the last pair of children it has room for
        assert budget - 2 < result.boxes <= budget, (budget, result.boxes)


def test_mutation_a_sub_box_skipped_is_caught(dense):
    design, low, high = CASES[0]

    def left_only(box, widths):
        return branch_and_bound.bisect_box(box, widths)[:1]

    # a gap tight enough that the first box is split (its bound alone is within 5 %)
    result = certify_box(design_geometry(design), low, high, gap=1e-3, max_boxes=2000, split=left_only)
    assert result.cond_upper is not None and result.cond_upper < dense[0]["cond"]


def test_mutation_weyl_margin_dropped_is_caught(dense, monkeypatch):
    design, low, high = CASES[2]
    monkeypatch.setattr(vertex_bound, "USE_VERTEX_BOUNDS", False)  # Weyl's bounds serve where those fail
    monkeypatch.setattr(singular_bounds, "spectral_norm_upper", lambda radius: 0.0)
    result = certify_box(design_geometry(design), low, high, gap=GAP, max_boxes=2000)
    assert result.cond_upper < dense[2]["cond"] * (1 - 1e-6)
