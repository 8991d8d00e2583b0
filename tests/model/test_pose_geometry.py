"""The one per-pose geometry Function against plain numpy (tests/reference.py: R = Rz Ry Rx from
docs/conventions.md), and every user of it (verification, SX rows, MX rows, active rows) against
the same independent numbers."""

import math

import casadi as ca
import numpy as np
import pytest
import reference

from stewart_opt.model.limits import PoseLimits
from stewart_opt.model.pose_geometry import cos_limit, pose_geometry, semi_regular_pose_geometry
from stewart_opt.model.workspace_indices import (
    architecture_points,
    evaluate_architecture_over_poses,
    evaluate_mapped,
    evaluate_over_poses,
)
from stewart_opt.nlp.formulations.pose_constraints import constraint_rows, numeric_geometry
from stewart_opt.nlp.formulations.pose_rows import geometry_derivatives, mx_constraint_rows

DESIGN = np.array([2.3, 0.4, 1.1, 0.6, 1.3])


def _poses(rng, count, translation=0.4, angle_deg=35.0):
    poses = rng.uniform(-1, 1, size=(count, 6))
    poses[:, :3] *= translation
    poses[:, 3:] *= math.radians(angle_deg)
    return poses


def _expected(base, platform, pose):
    """(joints (6, 3), normal (3,), squares (6,), base angle, platform angle (6,) in degrees), by numpy."""
    rotation = reference.rotation(*pose[3:])
    joints = pose[:3] + platform @ rotation.T
    legs = joints - base
    lengths = np.linalg.norm(legs, axis=1)
    normal = rotation @ np.array([0.0, 0.0, 1.0])
    base_deg = np.degrees(np.arccos(legs @ np.array([0.0, 0.0, 1.0]) / lengths))
    return joints, normal, lengths**2, base_deg, np.degrees(np.arccos(legs @ normal / lengths))


def test_the_function_matches_numpy_for_a_general_architecture(rng):
    base, platform = rng.normal(size=(6, 3)), rng.normal(size=(6, 3))
    poses = _poses(rng, 25) + [0.0, 0.0, 2.5, 0.0, 0.0, 0.0]
    out = evaluate_mapped(pose_geometry(), {"base": base, "platform": platform, "pose": poses}, len(poses))
    for k, pose in enumerate(poses):
        joints, normal, squares, base_deg, platform_deg = _expected(base, platform, pose)
        assert np.allclose(out["joints"][k], joints, rtol=0, atol=1e-13)
        assert np.allclose(out["normal"][k, :, 0], normal, rtol=0, atol=1e-15)
        assert np.allclose(out["squares"][k, :, 0], squares, rtol=1e-13)
        assert np.allclose(np.degrees(np.arccos(out["base_cos"][k, :, 0])), base_deg, rtol=0, atol=1e-9)
        assert np.allclose(np.degrees(np.arccos(out["platform_cos"][k, :, 0])), platform_deg, rtol=0, atol=1e-9)


def test_a_tilted_leg_by_hand():
    """One leg along (1, 0, 1) from the base origin, the platform rolled by 45 deg about x: 45 deg
    from e_z at the base; R e_z = (0, -sin 45, cos 45), so cos = 1/2 at the platform."""
    base = np.zeros((6, 3))
    platform = np.tile([1.0, 0.0, 0.0], (6, 1))
    out = pose_geometry()(base=base, platform=platform, pose=[0.0, 0.0, 1.0, math.pi / 4, 0.0, 0.0])
    assert np.allclose(np.array(out["squares"]).ravel(), 2.0)
    assert np.allclose(np.array(out["base_cos"]).ravel(), math.sqrt(0.5))
    assert np.allclose(np.array(out["platform_cos"]).ravel(), 0.5)


def test_a_semi_regular_design_numbers_in_numbers_out(rng):
    base_ref, platform_ref = reference.joints(DESIGN)
    for offset in _poses(rng, 5):
        base, out = semi_regular_pose_geometry(DESIGN, offset)
        joints, normal, squares, base_deg, platform_deg = _expected(
            base_ref, platform_ref, offset + [0, 0, DESIGN[4], 0, 0, 0]
        )
        assert np.allclose(np.array(base), base_ref, atol=1e-13)
        assert np.allclose(np.array(out["joints"]), joints, atol=1e-13)
        assert np.allclose(np.degrees(np.arccos(np.array(out["platform_cos"]).ravel())), platform_deg, atol=1e-9)


def test_cos_limit():
    assert cos_limit(None) is None
    assert cos_limit(60.0) == pytest.approx(0.5, abs=1e-15)
    assert cos_limit(180.0) == -1.0
    limits = PoseLimits(joint_angle_deg=(60.0, None))
    assert limits.base_cos == pytest.approx(0.5) and limits.platform_cos is None


def test_every_form_gives_the_numpy_numbers(rng):
    """The verification's angles, pose_constraints' SX rows, pose_rows' MX rows and the active rows'
    compiled numbers (geometry_derivatives) all equal the numpy ones at the same offsets."""
    offsets = _poses(rng, 4)
    base_ref, platform_ref = reference.joints(DESIGN)
    expected = [_expected(base_ref, platform_ref, o + [0, 0, DESIGN[4], 0, 0, 0]) for o in offsets]
    squares = np.concatenate([e[2] for e in expected])
    base_cos = np.cos(np.radians(np.concatenate([e[3] for e in expected])))
    platform_cos = np.cos(np.radians(np.concatenate([e[4] for e in expected])))

    indices = evaluate_over_poses(DESIGN, offsets)
    assert np.allclose(indices.base_angle_deg.ravel(), np.concatenate([e[3] for e in expected]), atol=1e-9)
    assert np.allclose(indices.platform_angle_deg.ravel(), np.concatenate([e[4] for e in expected]), atol=1e-9)

    limits = PoseLimits(leg_length=(0.1, 9.0), joint_angle_deg=(80.0, 70.0))
    design, symbols = ca.SX.sym("design", 5), ca.SX.sym("offsets", 6, len(offsets))
    sx = constraint_rows(limits, design, symbols, 1.0)
    g = np.array(ca.Function("g", [design, symbols], [sx.g])(DESIGN, offsets.T)).ravel()
    assert np.allclose(g, np.concatenate([squares, base_cos, platform_cos]), rtol=1e-12)
    assert np.allclose(sx.lbg[len(squares) :], np.repeat([cos_limit(80.0), cos_limit(70.0)], len(squares)))

    design_mx, offsets_mx = ca.MX.sym("design", 5), ca.MX.sym("offsets", 6 * len(offsets))
    mx = mx_constraint_rows(limits, design_mx, offsets_mx, len(offsets), 1.0, "pose_geometry_test")
    g = np.array(ca.Function("g", [design_mx, offsets_mx], [mx.g])(DESIGN, offsets.ravel())).ravel()
    assert np.allclose(g, np.concatenate([squares, base_cos, platform_cos]), rtol=1e-12)

    q = np.array([np.array(geometry_derivatives(0)(DESIGN, o)).ravel() for o in offsets])
    assert np.allclose(q[:, 6:12].ravel(), base_cos, rtol=1e-12)
    assert np.allclose(q[:, 12:].ravel(), platform_cos, rtol=1e-12)

    base, joints = numeric_geometry(DESIGN, offsets)
    assert np.allclose(base, base_ref, atol=1e-13)
    assert np.allclose(joints, np.array([e[0] for e in expected]), atol=1e-13)


def test_a_leg_of_zero_length_has_angle_zero():
    """A platform joint on its base joint at the pose has no direction: its angles are 0, not nan
    (the verification's maxima stay defined)."""
    platform = np.array([[1.0, 0.0, 0.0], [0.5, 0.8, 0.0], [-0.5, 0.8, 0.0], [-1.0, 0.0, 0.0], [-0.5, -0.8, 0.0]])
    platform = np.vstack([platform, [0.5, -0.8, 0.0]])
    base = 1.5 * platform
    base[0] = platform[0] + [0.0, 0.0, 1.0]  # leg 1 meets its base joint at the pose below
    result = evaluate_architecture_over_poses(base, platform, architecture_points(platform), [[0, 0, 1.0, 0, 0, 0]])
    assert result.base_angle_deg[0, 0] == 0.0 and result.platform_angle_deg[0, 0] == 0.0
    assert np.all(np.isfinite(result.base_angle_deg)) and math.isfinite(result.max_platform_angle_deg)


def test_angles_near_a_vertical_leg_are_accurate_to_rounding():
    """The verification's angles near 0 deg: base joints under the platform joints, the platform
    at height h shifted by t tilts every leg by atan(t / h) (closed form); arccos of the cosine
    would err by up to sqrt(eps) rad there."""
    angles = np.radians([0.0, 50.0, 120.0, 170.0, 240.0, 290.0])
    platform = np.c_[np.cos(angles), np.sin(angles), np.zeros(6)]
    base = platform.copy()  # vertical legs at pose z = h
    for shift in (1e-9, 1e-6, 1e-3):
        pose = [[shift, 0.0, 1.5, 0.0, 0.0, 0.0]]
        result = evaluate_architecture_over_poses(base, platform, architecture_points(platform), pose)
        exact = math.degrees(math.atan(shift / 1.5))
        # the leg vectors themselves carry eps |joint| of rounding: 1e-14 deg; arccos errs 1e-6 deg
        assert np.allclose(result.base_angle_deg, exact, rtol=0.0, atol=1e-12), (shift, result.base_angle_deg)
        assert np.allclose(result.platform_angle_deg, exact, rtol=0.0, atol=1e-12)
