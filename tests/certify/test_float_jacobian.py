"""J in the numpy interval model (float_model.py) and cond(J) certified on it.

References are independent of the code under test: J(p) from tests/reference.py (rows
[n_i, (R b_i x n_i) / L] in plain numpy), its central differences of first and second order,
numpy's condition number at 10^4 random poses and the box's vertices, and scipy's bounded local
maximisation from the worst of them.
"""

import itertools
import math

import numpy as np
import pytest
import reference
from scipy.optimize import minimize

from stewart_opt.certify import certify_box
from stewart_opt.certify.float_model import FloatIntervalModel
from stewart_opt.certify.interval_model import design_geometry

DEG = math.pi / 180
OPTIMUM = [3.1701, 0.2, 1.6234, 0.2, 2.0016]
LENGTH = 1.0
#: the +-0.1 R / +-5 deg six-axis box, a corner sub-box of the +-0.2 R / +-10 deg one, and a
#: rotation-only box of another design
SIX = np.array([0.1, 0.1, 0.1, 5 * DEG, 5 * DEG, 5 * DEG])
CASES = [
    (OPTIMUM, -SIX, SIX),
    (OPTIMUM, [-0.2, 0.15, 0.15, 7.5 * DEG, 7.5 * DEG, -10 * DEG], [-0.15, 0.2, 0.2, 10 * DEG, 10 * DEG, -7.5 * DEG]),
    ([2.2, 0.4, 1.5, 0.3, 1.3], [0, 0, 0, -4 * DEG, 2 * DEG, -5 * DEG], [0, 0, 0, 4 * DEG, 6 * DEG, 5 * DEG]),
]


def _J(design, offset) -> np.ndarray:
    base, platform = reference.joints(design)
    return reference.pose_J(base, platform, np.asarray(offset, float) + [0, 0, design[4], 0, 0, 0], LENGTH)


def _outside(value, mid_rad, slack) -> int:
    mid, rad = mid_rad
    return int(np.sum(np.abs(value - mid) > rad + slack))


@pytest.mark.parametrize("case", range(len(CASES)))
def test_enclosures_of_J_dJ_and_its_second_derivatives_hold(case):
    design, low, high = CASES[case]
    low, high = np.asarray(low, float), np.asarray(high, float)
    box = FloatIntervalModel(design_geometry(design, length=LENGTH)).over(low, high)
    active = np.flatnonzero(high > low)
    h1, h2 = 1e-6, 1e-4
    rng = np.random.default_rng(case)
    broken = 0
    for p in rng.uniform(low, high, size=(120, 6)):
        broken += _outside(_J(design, p), box.J, 1e-12)
        for a, k in enumerate(active):
            e = np.zeros(6)
            e[k] = h1
            broken += _outside((_J(design, p + e) - _J(design, p - e)) / (2 * h1), (box.dJ[0][a], box.dJ[1][a]), 1e-7)
    for p in rng.uniform(low, high, size=(20, 6)):
        for (a, k), (b, j) in itertools.product(enumerate(active), repeat=2):
            ek, ej = np.zeros(6), np.zeros(6)
            ek[k], ej[j] = h2, h2
            second = (
                _J(design, p + ek + ej) - _J(design, p + ek - ej) - _J(design, p - ek + ej) + _J(design, p - ek - ej)
            ) / (4 * h2 * h2)
            broken += int(np.sum(np.abs(second) > box.taylor_J[2][a, b] + 1e-5))
    centre = box.centre_offset
    for a, k in enumerate(active):
        e = np.zeros(6)
        e[k] = h1
        derivative = (_J(design, centre + e) - _J(design, centre - e)) / (2 * h1)
        broken += _outside(derivative, (box.taylor_J[0][a], box.taylor_J[1][a]), 1e-7)
    assert broken == 0


def _sampled_worst_cond(design, low, high, count=10_000) -> float:
    low, high = np.asarray(low, float), np.asarray(high, float)
    vertices = np.array(list(itertools.product(*[sorted({a, b}) for a, b in zip(low, high)])))
    poses = np.vstack([vertices, np.random.default_rng(5).uniform(low, high, size=(count, 6))])
    cond = np.array([np.linalg.cond(_J(design, p)) for p in poses])
    active = high > low

    def negative(x):
        offset = low.copy()
        offset[active] = x
        return -np.linalg.cond(_J(design, offset))

    worst = cond.max()
    for start in poses[np.argsort(cond)[-3:]]:
        found = minimize(negative, start[active], method="L-BFGS-B", bounds=list(zip(low[active], high[active])))
        worst = max(worst, -found.fun)
    return worst


@pytest.mark.parametrize("case", [0, 2])
def test_cond_J_certified_on_the_float_model_holds_at_samples_and_local_maxima(case):
    design, low, high = CASES[case]
    result = certify_box(design_geometry(design, length=LENGTH), low, high, gap=0.01, jacobian="J", backend="float")
    worst = _sampled_worst_cond(design, low, high)
    assert result.status == "certified" and result.cond_gap <= 0.01
    assert result.cond_upper >= worst * (1 - 1e-12)
    assert result.cond_lower <= worst * (1 + 1e-9)  # the value found is a pose's value


def test_a_cross_term_dropped_from_dJ_is_caught(monkeypatch):
    """The enclosure test above fails when dJ forgets how R b_i moves (dj x n)."""
    from stewart_opt.certify import float_model

    def missing(units, joints, d_units, d_joints, length):
        return float_model._rows(d_units, float_model._cross(joints[:, None], d_units), length)

    monkeypatch.setattr(float_model, "_J_derivatives", missing)
    with pytest.raises(AssertionError):
        test_enclosures_of_J_dJ_and_its_second_derivatives_hold(0)
