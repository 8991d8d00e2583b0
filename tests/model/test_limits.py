"""The one set of limit classes: the config's YAML form, what counts as set, and the NLP's units."""

from __future__ import annotations

import pytest

from stewart_opt.model.limits import PhysicalLimits, PoseLimits
from stewart_opt.nlp.active.active_nlp import Limits
from stewart_opt.nlp.formulations.pose_constraints import WorkspaceLimits
from stewart_opt.study.config.physics_config import PHYSICS_CONSTRAINT_KEYS
from stewart_opt.study.config.workspace_config import parse_constraints

POSE = PoseLimits(1.6, (0.5, 2.5), (60.0, None), 3.0, 0.0)


def test_the_yaml_form_is_the_config_keys_and_reads_back():
    expected = {
        "stroke_ratio": 1.6,
        "leg_length": {"min": 0.5, "max": 2.5},
        "joint_angle_deg": {"base": 60.0},
        "base_radius": {"max": 3.0},
        "leg_clearance": 0.0,
    }
    assert POSE.to_config() == expected
    assert parse_constraints(expected, "limits.yaml") == POSE
    physical = PhysicalLimits(150.0, 40.0)
    assert physical.to_config() == {"leg_force_N": {"max": 150.0}, "natural_frequency_hz": {"min": 40.0}}
    assert tuple(physical.to_config()) == PHYSICS_CONSTRAINT_KEYS


def test_a_clearance_of_zero_is_set_but_needs_no_rows():
    assert not PoseLimits().active()
    assert PoseLimits(leg_clearance=0.0).active()
    assert not PoseLimits(leg_clearance=0.0).per_pose
    assert not PoseLimits(base_radius_max=2.0).per_pose
    assert PoseLimits(joint_angle_deg=(None, 80.0)).per_pose


def test_physical_limits_need_the_physics_for_rows():
    physical = PhysicalLimits(leg_force_max_N=100.0)
    assert physical.active() and physical.per_pose
    assert not WorkspaceLimits(PoseLimits(), None, physical).per_pose
    assert not WorkspaceLimits(PoseLimits(base_radius_max=1.0)).per_pose
    assert WorkspaceLimits(PoseLimits(base_radius_max=1.0)).active()


def test_the_nlp_units_are_computed_from_the_one_class():
    # scale 2: lengths halved then squared; cos 60 deg = 1/2, cos 90 deg = 0
    pose = PoseLimits(1.5, (1.0, 2.0), (60.0, 90.0), 3.0)
    limits = Limits.of(WorkspaceLimits(pose, None, PhysicalLimits(100.0, 10.0)), 2.0)
    assert limits.leg_squared == pytest.approx((0.25, 1.0), rel=1e-15)
    assert limits.stroke_squared == pytest.approx(2.25, rel=1e-15)
    assert limits.base_radius_squared == pytest.approx(2.25, rel=1e-15)
    assert limits.base_cos == pytest.approx(0.5, rel=1e-15)
    assert limits.platform_cos == pytest.approx(0.0, abs=1e-15)
    # without the physics the physical limits impose nothing
    assert limits.force_max is None and limits.mu_min is None


def test_any_object_with_the_names_is_read_as_pose_limits():
    class Given:
        stroke_ratio = 2.0
        leg_clearance = 0.1

    limits = WorkspaceLimits.of(Given())
    assert limits.pose == PoseLimits(stroke_ratio=2.0, leg_clearance=0.1)
    assert WorkspaceLimits.of(limits) is limits
    assert WorkspaceLimits.of(None) == WorkspaceLimits()
