"""The second-order bound of each leg pair's distance over a box (clearance_bound.pair_lower_second_order).

References are independent of the code under test: the legs from tests/reference.py (plain
numpy joints and rotations), the exact segment distance of model/clearance.py at the box's
vertices and 2000 random poses, then scipy's bounded local minimisation of each pair's distance
from its closest samples. A bound above a reference distance is a bug (dropping the quadratic
term or the mean value drop from the bound makes the first test fail).
"""

import itertools
import math

import numpy as np
import pytest
import reference
from scipy.optimize import minimize

from stewart_opt.certify import certify_workspace, clearance_bound
from stewart_opt.certify.clearance_bound import LEG_PAIRS, pair_lower_second_order
from stewart_opt.certify.float_model import FloatIntervalModel
from stewart_opt.certify.interval_model import design_geometry
from stewart_opt.certify.singular_bounds import deviation_ends
from stewart_opt.model.clearance import segment_distance
from stewart_opt.model.workspace import Workspace

DEG = math.pi / 180
OPTIMUM = [3.1701, 0.2, 1.6234, 0.2, 2.0016]
#: (design, low, high): corner boxes of the demo's five-axis box (closest points at the joint
#: pairs), and boxes at yaw 50..70 deg where legs 1, 3, 5 pass each other inside (closest points
#: inside both legs), over translations and rotations.
CASES = [
    (OPTIMUM, [-0.2, -0.2, -0.2, -10 * DEG, -10 * DEG, 0], [-0.1, -0.1, -0.1, -5 * DEG, -5 * DEG, 0]),
    (OPTIMUM, [-0.2, -0.2, -0.2, -10 * DEG, -10 * DEG, 0], [0.0, 0.0, 0.0, 0.0, 0.0, 0]),
    (OPTIMUM, [-0.02, -0.02, -0.02, -1 * DEG, -1 * DEG, 60 * DEG], [0.02, 0.02, 0.02, 1 * DEG, 1 * DEG, 62 * DEG]),
    ([2.2, 0.4, 1.5, 0.3, 1.3], [-0.05, 0, -0.05, 0, -2 * DEG, 48 * DEG], [0.05, 0, 0.05, 0, 2 * DEG, 52 * DEG]),
    ([2.2, 0.4, 1.5, 0.3, 1.3], [-0.01, -0.01, 0, 0, 0, 50 * DEG], [0.01, 0.01, 0, 0, 0, 50.5 * DEG]),
]
#: A near 3-3 design in millimetres (joint pairs 20 mm apart on base and platform, as the best
#: worst_condition_number design of configs/datasheet_h840.yaml): neighbouring legs leave a joint
#: pair nearly parallel, their closest points one at a joint, the other inside the leg. Boxes of an
#: eighth and a 32nd of that sheet's travel at its corners and its centre.
NEAR_33 = [20.0, 254.44, 20.0, 162.34, 300.0]
TRAVEL_LOW = np.array([-50.0, -50.0, -25.0, -15 * DEG, -15 * DEG, -30 * DEG])
TRAVEL = np.array([100.0, 100.0, 50.0, 30 * DEG, 30 * DEG, 60 * DEG])
NEAR_33_CASES = [
    (NEAR_33, TRAVEL_LOW, TRAVEL_LOW + TRAVEL / 32),
    (NEAR_33, TRAVEL_LOW + TRAVEL * 31 / 32, TRAVEL_LOW + TRAVEL),
    (NEAR_33, TRAVEL_LOW + TRAVEL * 15 / 32, TRAVEL_LOW + TRAVEL * 16 / 32),
    (NEAR_33, TRAVEL_LOW, TRAVEL_LOW + TRAVEL / 8),
]
CASES = CASES + NEAR_33_CASES


def _pair_distances(design, offset) -> np.ndarray:
    base, platform = reference.joints(design)
    joints = reference.world_joints(platform, np.asarray(offset, float) + [0, 0, design[4], 0, 0, 0])
    first, second = (list(index) for index in zip(*LEG_PAIRS))
    return segment_distance(base[first], joints[first], base[second], joints[second])


def _sampled_least(design, low, high) -> np.ndarray:
    """Per pair the least distance found: vertices, 2000 random poses, local minimisation."""
    low, high = np.asarray(low, float), np.asarray(high, float)
    vertices = np.array(list(itertools.product(*[sorted({a, b}) for a, b in zip(low, high)])))
    poses = np.vstack([vertices, np.random.default_rng(3).uniform(low, high, size=(2000, 6))])
    distances = np.array([_pair_distances(design, p) for p in poses])
    least = distances.min(axis=0)
    active = high > low
    for pair in range(len(LEG_PAIRS)):
        start = poses[np.argmin(distances[:, pair])]

        def distance(x, pair=pair):
            offset = low.copy()
            offset[active] = x
            return _pair_distances(design, offset)[pair]

        found = minimize(distance, start[active], method="L-BFGS-B", bounds=list(zip(low[active], high[active])))
        least[pair] = min(least[pair], found.fun)
    return least


def _bounds(design, low, high) -> np.ndarray:
    geometry = design_geometry(design)
    box = FloatIntervalModel(geometry).over(np.asarray(low, float), np.asarray(high, float))
    reach = np.abs(deviation_ends(box.deviations)).max(axis=1)
    return pair_lower_second_order(geometry.base, geometry.platform, box.centre.vectors, box.vectors, box.moves, reach)


@pytest.fixture(scope="module")
def sampled():
    return [_sampled_least(*case) for case in CASES]


def test_each_pair_bound_is_below_the_least_distance_found(sampled):
    for case, least in zip(CASES, sampled):
        assert np.all(_bounds(*case) <= least * (1 + 1e-12)), case


def test_the_bound_is_sharp_where_closest_points_are_inside_or_at_the_joints(sampled):
    """Legs 1, 3, 5 passing each other inside (pairs (1, 3), (1, 5), (3, 5)) within 2 % of the
    least distance found on the two small boxes at yaw 50..62 deg; the clearance (a joint pair's
    distance there) within 0.5 % on the demo's corner boxes."""
    inside = [LEG_PAIRS.index(pair) for pair in ((1, 3), (1, 5), (3, 5))]
    for index in (2, 4):
        bound, least = _bounds(*CASES[index]), sampled[index]
        assert np.all(bound[inside] >= 0.98 * least[inside]), (index, bound / least)
    for index in (0, 1):
        assert _bounds(*CASES[index]).min() >= 0.995 * sampled[index].min(), index


def test_leg_clearance_certified_on_the_demo_box_to_1_percent():
    """The demo's five-axis box with the clearance: 1 % reached (the first-order bound alone ended at
    94 % after 20000 boxes), and the bound below the least clearance of 10^4 sampled poses."""
    workspace = Workspace(
        translation={axis: (-0.2, 0.2) for axis in ("x", "y", "z")},
        rotation_deg={"roll": (-10, 10), "pitch": (-10, 10)},
    )
    result = certify_workspace(OPTIMUM, workspace, gap=0.01, max_boxes=5000, clearance=True)
    assert result.status == "certified"
    poses = np.random.default_rng(9).uniform(*workspace.axis_ranges().T, size=(10_000, 6))
    least = min(_pair_distances(OPTIMUM, p).min() for p in poses)
    assert result.clearance_lower <= least * (1 + 1e-12)
    assert result.clearance_lower >= 0.99 * result.clearance_found


@pytest.fixture(scope="module")
def near_33_sampled(sampled):
    return sampled[len(CASES) - len(NEAR_33_CASES) :]


def test_near_parallel_legs_from_a_joint_pair_are_bounded_to_second_order(near_33_sampled, monkeypatch):
    """On the near 3-3 design's 32nd boxes the clearance bound is within 1 % of the least distance
    found (measured: 0.76, 0.47 % at the corners; at the centre the joint pairs' 20 mm, exact);
    without the one-free-parameter forms it is below half of it at the corners."""
    for case, least in zip(NEAR_33_CASES[:3], near_33_sampled):
        assert _bounds(*case).min() >= 0.99 * least.min(), case
    monkeypatch.setattr(clearance_bound, "_one_free", lambda *args: -np.inf)
    for case, least in zip(NEAR_33_CASES[:2], near_33_sampled):
        assert _bounds(*case).min() < 0.5 * least.min(), case


def test_mutation_the_free_parameters_quadratic_dropped_is_caught(near_33_sampled, monkeypatch):
    """Without its - g^2 / (4 |v|^2) term the one-free form passes a pair's least distance found."""

    def dropped(least, g_free, q_free, slope, steps):
        return (least + clearance_bound.Intervals((slope * steps).lo)).lo

    monkeypatch.setattr(clearance_bound, "_one_free", dropped)
    assert any(np.any(_bounds(*case) > least) for case, least in zip(NEAR_33_CASES, near_33_sampled))


def test_a_poses_clearance_bound_is_its_distance_to_rounding():
    """clearance_lower_many at poses (no box): at most, and within 1e-9 of, the least pair distance."""
    geometry = design_geometry(NEAR_33)
    model = FloatIntervalModel(geometry)
    poses = np.random.default_rng(8).uniform(TRAVEL_LOW, TRAVEL_LOW + TRAVEL, size=(20, 6))
    points = [model.at(p) for p in poses]
    lows, highs = np.stack([p.vectors.lo for p in points]), np.stack([p.vectors.hi for p in points])
    centre = clearance_bound.Intervals(lows, highs)
    bounds = clearance_bound.clearance_lower_many(geometry.base, geometry.platform, centre, None, None, None,
                                                  np.zeros((len(poses), 6)))  # fmt: skip
    exact = np.array([_pair_distances(NEAR_33, p).min() for p in poses])
    assert np.all(bounds <= exact) and np.all(bounds >= exact * (1 - 1e-9))
