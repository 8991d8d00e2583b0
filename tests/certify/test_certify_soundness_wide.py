"""The whole six-axis +-0.2 R / +-10 deg box certified to 1 % (Taylor remainder, batched rounds),
against 10^4 random poses, the box's 64 vertices and scipy's local maximisation of cond(M) and
minimisation of sigma_min(M) from the worst samples, all in the independent numpy model of
tests/reference.py: nothing sampled or found may lie past a proven bound."""

import itertools
import math

import numpy as np
import pytest
import reference
from scipy.optimize import minimize

from stewart_opt.bench.certify import SIX_AXES
from stewart_opt.certify import certify_workspace

OPTIMUM = [3.1701, 0.2, 1.6234, 0.2, 2.0016]


@pytest.fixture(scope="module")
def certified():
    return certify_workspace(OPTIMUM, SIX_AXES, gap=0.01)


@pytest.fixture(scope="module")
def sampled():
    low, high = SIX_AXES.axis_ranges().T
    base, platform = reference.joints(OPTIMUM)
    vertices = np.array(list(itertools.product(*zip(low, high))))
    poses = np.vstack([vertices, np.random.default_rng(17).uniform(low, high, size=(10_000, 6))])

    def values(offset):
        pose = np.asarray(offset) + [0, 0, OPTIMUM[4], 0, 0, 0]
        sigma = np.linalg.svd(reference.pose_M(base, platform, platform[[0, 2, 4], :2], pose), compute_uv=False)
        legs = np.linalg.norm(reference.leg_vectors(base, platform, pose), axis=1)
        angles = reference.joint_angles_deg(base, platform, pose)
        return sigma, legs, angles

    rows = [values(p) for p in poses]
    sigma = np.array([r[0] for r in rows])
    result = {
        "cond": sigma[:, 0] / sigma[:, -1],
        "sigma_min": sigma[:, -1],
        "legs": np.array([r[1] for r in rows]),
        "base_angle": np.array([np.max(r[2][0]) for r in rows]),
        "platform_angle": np.array([np.max(r[2][1]) for r in rows]),
    }
    bounds = list(zip(low, high))
    for name, sign in (("cond", -1.0), ("sigma_min", 1.0)):
        order = np.argsort(sign * result[name])[:3]
        for start in poses[order]:

            def objective(x, name=name, sign=sign):
                s = values(x)[0]
                return sign * (s[0] / s[-1] if name == "cond" else s[-1])

            found = minimize(objective, start, method="L-BFGS-B", bounds=bounds)
            result[name] = np.append(result[name], sign * found.fun)
    return result


def test_cond_and_sigma_min_bounds_hold(certified, sampled):
    assert certified.status == "certified" and certified.cond_gap <= 0.01
    assert certified.cond_upper >= sampled["cond"].max() * (1 - 1e-12)
    assert certified.sigma_min_lower <= sampled["sigma_min"].min() * (1 + 1e-12)


def test_leg_and_joint_angle_bounds_hold(certified, sampled):
    legs = sampled["legs"]
    assert np.all(certified.leg_length[:, 0] <= legs.min(axis=0) * (1 + 1e-12))
    assert np.all(certified.leg_length[:, 1] >= legs.max(axis=0) * (1 - 1e-12))
    assert certified.base_angle_deg[0] >= sampled["base_angle"].max() - 1e-9
    assert certified.platform_angle_deg[0] >= sampled["platform_angle"].max() - 1e-9
    stroke = max(hi / lo for lo, hi in zip(legs.min(axis=0), legs.max(axis=0)))
    assert certified.stroke_ratio_upper >= stroke * (1 - 1e-12)
    assert math.isfinite(certified.stroke_ratio_upper)
