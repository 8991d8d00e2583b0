"""The data sheet's proven bounds (certify/datasheet_bound.py) lie on the safe side of an
independent numpy computation: 10^4 random poses of a small box and a local optimisation from
the worst of them (stiffness and speed from below, resolution from above), and the proven travel
inside the sampled one with every pose on it within the limits; a bound from the float inverse
at the box's centre (no enclosure) is caught."""

import json
import math

import numpy as np
import pytest
import yaml
from scipy.optimize import minimize

from stewart_opt.certify import datasheet_bound, physics_float
from stewart_opt.certify.datasheet_bound import DatasheetBoxModel, certify_datasheet, proven_travel
from stewart_opt.certify.interval_model import design_geometry
from stewart_opt.cli import main
from stewart_opt.cli.datasheet import travel_limits
from stewart_opt.model.datasheet import axis_travel
from stewart_opt.model.design import hexagon_radius
from stewart_opt.study.config.architecture_file import run_config_with

CONFIG = "configs/datasheet_demo.yaml"
DESIGN = np.array([2.0, 0.5, 1.5, 0.5, 1.2])
STEP_M, SPEED_M_S = 1e-6, 0.05


@pytest.fixture(scope="module")
def config():
    return run_config_with(CONFIG, "physics", "{unit_m, payload, ...}", "test")


def _rotation(roll, pitch, yaw):
    cr, sr, cp, sp, cy, sy = np.cos(roll), np.sin(roll), np.cos(pitch), np.sin(pitch), np.cos(yaw), np.sin(yaw)
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return rz @ ry @ rx


def _legs(offset):
    """Leg vectors (6, 3) and the rotated platform joints (6, 3) at an offset, numpy from the joints alone."""
    geometry = design_geometry(DESIGN)
    rotation = _rotation(*offset[3:])
    joints = geometry.platform @ rotation.T
    return np.array([offset[0], offset[1], offset[2] + DESIGN[4]]) + joints - geometry.base, joints


def _jacobian(offset, unit_m):
    """J_SI (6, 6): rows [n_i, (R b_i) x n_i] with R b_i in metres."""
    vectors, joints = _legs(offset)
    units = vectors / np.linalg.norm(vectors, axis=1, keepdims=True)
    return np.hstack([units, np.cross(joints * unit_m, units)])


def _figures(offset, unit_m, k):
    """(stiffness (3,), resolution (6,), speed (6,)) at one offset, numpy."""
    J = _jacobian(offset, unit_m)
    inverse = np.linalg.inv(J)
    return k / (inverse[:3] ** 2).sum(axis=1), STEP_M * np.abs(inverse).sum(axis=1), SPEED_M_S / np.abs(J).max(axis=0)


def _box():
    radius = hexagon_radius(DESIGN[2], DESIGN[3])
    half = np.array([0.05 * radius] * 3 + [math.radians(3)] * 2 + [0.0])
    return -half, half


def _worst(low, high, unit_m, k, rng) -> np.ndarray:
    """(15,) per figure its worst side (stiffness and speed negated, so every row is a largest):
    10^4 random poses, then L-BFGS-B in the box from the worst of them."""
    poses = rng.uniform(low, high, size=(10_000, 6))

    def values(offset):
        stiffness, resolution, speed = _figures(offset, unit_m, k)
        return np.concatenate([-speed, resolution, -stiffness])

    table = np.array([values(p) for p in poses])
    worst = table.max(axis=0)
    bounds = list(zip(low, high))
    for row in range(len(worst)):
        start = poses[int(np.argmax(table[:, row]))]
        result = minimize(lambda p, row=row: -values(p)[row], start, method="L-BFGS-B", bounds=bounds)
        worst[row] = max(worst[row], -result.fun)
    return worst


def _proven(bounds, k) -> np.ndarray:
    """The proven bounds in the rows of _worst (stiffness and speed negated: each an upper bound)."""
    speed = np.array(bounds.velocity_lower(SPEED_M_S))
    resolution = np.array(bounds.resolution_upper(STEP_M))
    stiffness = np.array(bounds.stiffness_lower_N_per_m(k))
    return np.concatenate([-speed, resolution, -stiffness])


@pytest.fixture(scope="module")
def worst(config):
    low, high = _box()
    physics = config.physics
    return _worst(low, high, physics.unit_m, physics.leg_stiffness_N_per_m, np.random.default_rng(0))


@pytest.mark.parametrize("boxes", [1, 8, 400])
def test_each_proven_bound_is_on_the_safe_side_of_random_poses_and_a_local_search(config, worst, boxes):
    """The whole box at once (its remainders at their widest), a few sub-boxes, and many."""
    low, high = _box()
    bounds = certify_datasheet(DESIGN, config.physics, [(low, high)], gap=0.02, max_boxes=boxes)
    assert bounds.status in ("certified", "budget")
    proven = _proven(bounds, config.physics.leg_stiffness_N_per_m)
    assert np.all(proven >= worst), (proven, worst)
    # and not vacuous: within the gap the branch and bound reached of the found worst
    assert np.all(np.abs(proven - worst) <= (bounds.achieved_gap + 1e-9) * 2 * np.abs(worst))


def test_the_float_inverse_at_the_centre_is_not_a_bound(config, worst, monkeypatch):
    """The mutation: (J^-1)_ji taken at each box's centre, no enclosure, breaks the safe side."""

    def centre_only(B, centre_B, d_B, deviations, shares):
        inverse = np.linalg.inv(datasheet_bound.midpoints(centre_B))
        return [[datasheet_bound.arb(abs(float(v))) for v in inverse[:, j]] for j in range(6)]

    monkeypatch.setattr(DatasheetBoxModel, "_inverse_upper", staticmethod(centre_only))
    low, high = _box()
    model = DatasheetBoxModel(DESIGN, config.physics)  # the arb model, one box at a time
    bounds = certify_datasheet(DESIGN, config.physics, [(low, high)], gap=0.02, max_boxes=400, model=model)
    proven = _proven(bounds, config.physics.leg_stiffness_N_per_m)
    assert not np.all(proven[6:] >= worst[6:])


def test_the_arb_model_is_on_the_safe_side_too(config, worst):
    """The arb model (DatasheetBoxModel, one box at a time) through the same branch and bound."""
    low, high = _box()
    model = DatasheetBoxModel(DESIGN, config.physics)
    bounds = certify_datasheet(DESIGN, config.physics, [(low, high)], gap=0.02, max_boxes=200, model=model)
    assert np.all(_proven(bounds, config.physics.leg_stiffness_N_per_m) >= worst)


def test_the_float_model_with_no_spread_about_the_centre_inverse_is_not_a_bound(config, worst, monkeypatch):
    """The mutation in the numpy-interval model (physics_float): |J_SI^-1| bounded by the centre's
    float inverse alone (the enclosure's spread taken as 0) breaks the safe side."""
    monkeypatch.setattr(physics_float, "_componentwise", lambda magnitude, residual: np.zeros_like(residual))
    low, high = _box()
    bounds = certify_datasheet(DESIGN, config.physics, [(low, high)], gap=0.02, max_boxes=400)
    proven = _proven(bounds, config.physics.leg_stiffness_N_per_m)
    assert not np.all(proven[6:] >= worst[6:])


def test_a_singular_box_gives_no_number():
    """About a singular pose (yaw 90 deg, where a semi-regular platform's legs lose rank) the
    stiffness and resolution are null with status singular."""
    design = DESIGN
    config = run_config_with(CONFIG, "physics", "{unit_m, payload, ...}", "test")
    sigma = np.linalg.svd(_jacobian_of(design, math.radians(90.0)), compute_uv=False)
    assert sigma[-1] < 1e-12 * sigma[0]  # numpy: J is singular there
    low, high = np.zeros(6), np.zeros(6)
    low[5], high[5] = math.radians(80), math.radians(100)
    bounds = certify_datasheet(design, config.physics, [(low, high)], gap=0.02, max_boxes=100)
    assert bounds.status == "singular"
    assert bounds.stiffness_lower_N_per_m(1e7) == [None] * 3 and bounds.resolution_upper(STEP_M) == [None] * 6
    assert "singular at offset" in bounds.message and "yaw=" in bounds.message


def _jacobian_of(design, yaw):
    geometry = design_geometry(design)
    rotation = _rotation(0.0, 0.0, yaw)
    joints = geometry.platform @ rotation.T
    vectors = np.array([0, 0, design[4]]) + joints - geometry.base
    units = vectors / np.linalg.norm(vectors, axis=1, keepdims=True)
    return np.hstack([units, np.cross(joints, units)])


@pytest.mark.parametrize("axis", [0, 4], ids=["x", "pitch"])
def test_the_proven_travel_is_inside_the_sampled_one_and_every_pose_on_it_keeps_the_limits(config, axis):
    offsets = np.vstack([config.workspace.sample_offsets_rad(), config.workspace.verify_offsets_rad()])
    limits = travel_limits(DESIGN, config, offsets)
    sampled = axis_travel(DESIGN, axis, limits)
    proven = proven_travel(DESIGN, axis, sampled, limits, rounds=6)
    assert proven is not None
    assert sampled[0] <= proven[0] < 0 < proven[1] <= sampled[1]
    assert proven[1] - proven[0] >= 0.9 * (sampled[1] - sampled[0])
    # numpy: leg lengths in the window, joint angles within their limits, at 2001 poses of [lo', hi']
    window = np.asarray(limits.leg_window)
    base_limit, platform_limit = limits.joint_angle_deg
    for value in np.linspace(proven[0], proven[1], 2001):
        offset = np.zeros(6)
        offset[axis] = value
        vectors, _ = _legs(offset)
        lengths = np.linalg.norm(vectors, axis=1)
        assert np.all((lengths >= window[:, 0]) & (lengths <= window[:, 1]))
        units = vectors / lengths[:, None]
        normal = _rotation(*offset[3:])[:, 2]
        assert np.degrees(np.arccos(units[:, 2])).max() <= base_limit
        assert np.degrees(np.arccos(units @ normal)).max() <= platform_limit


def test_datasheet_certify_puts_each_figure_beside_its_proven_bound(capsys, tmp_path):
    config = yaml.safe_load(open(CONFIG))  # with an actuator: every figure on the sheet
    leg = {"name": "test_leg", "length_m": [0.08, 0.2], "force_N": 200, "speed_m_s": SPEED_M_S}
    config["physics"]["actuator"] = leg | {"resolution_m": STEP_M, "stiffness_N_per_m": 2.0e7}
    path = tmp_path / "config.yaml"
    path.write_text(yaml.safe_dump(config))
    design = ",".join(f"{n}={v}" for n, v in zip(("a1", "a2", "b1", "b2", "zp"), DESIGN))
    argv = ["datasheet", "--design", design, "--config", str(path), "--json", "--certify", "--max-boxes", "300"]
    assert main(argv) in (0, 8)
    sheet = json.loads(capsys.readouterr().out)
    certified = sheet["certified"]
    sides = {"stiffness_N_per_m": "lower", "velocity_m_s": "lower", "velocity_rad_s": "lower",
             "resolution_m": "upper", "resolution_rad": "upper"}  # fmt: skip
    for key, side in sides.items():
        for axis, value in sheet[key].items():
            bound = certified[key][axis]
            assert bound["worst"] == value
            assert 0 < bound[side] <= value if side == "lower" else bound[side] >= value
    for key, names in (("travel_m", "xyz"), ("travel_deg", ("roll", "pitch", "yaw"))):
        for name in names:
            lo, hi = certified[key][name]["proven"]
            assert sheet[key][name][0] <= lo <= 0 <= hi <= sheet[key][name][1]


def test_the_sheet_shows_each_proven_bound_beside_its_sampled_value():
    from stewart_opt.report.datasheet_sheet import figure_rows

    sheet = {
        "unit_m": 0.1,
        "travel_m": {"x": [-0.02, 0.03], "y": None, "z": [-0.01, 0.01]},
        "resolution_m": {"x": 2e-6, "y": 3e-6, "z": 1e-6},
        "velocity_rad_s": {"roll": 0.5, "pitch": 0.5, "yaw": 0.9},
        "certified": {
            "travel_m": {
                "x": {"sampled": [-0.02, 0.03], "proven": [-0.019, 0.03]},
                "y": {"sampled": None, "proven": None},
            },
            "resolution_m": {"x": {"worst": 2e-6, "upper": 2.5e-6}, "y": {"worst": 3e-6, "upper": None}},
            "velocity_rad_s": {"yaw": {"worst": 0.9, "lower": 0.8}},
        },
    }
    rows = {(figure.split(",")[0], axis): value for figure, axis, value, _ in figure_rows(sheet)}
    assert rows["travel", "x"] == "-20 .. 30 (proven -19 .. 30)"
    assert rows["resolution", "x"] == "2 (proven <= 2.5)" and rows["resolution", "y"] == "3 (proven <= n/a)"
    assert rows["speed about one axis", "yaw"] == f"{math.degrees(0.9):.4g} (proven >= {math.degrees(0.8):.4g})"
    assert rows["speed about one axis", "roll"] == f"{math.degrees(0.5):.4g}"


def test_the_linear_form_without_its_remainder_is_not_a_bound(config, worst, monkeypatch):
    """The mutation: the inverse's linear form at the vertices with no remainder (t = 0: dB at its
    midpoint, the second-order terms dropped) breaks the safe side."""
    real = physics_float._linear_sums

    def no_remainder(X, dB, ends, remainder):
        mid, _ = dB.mid_rad()
        return real(X, physics_float.Intervals(mid), ends, np.zeros_like(remainder))

    monkeypatch.setattr(physics_float, "_linear_sums", no_remainder)
    low, high = _box()
    bounds = certify_datasheet(DESIGN, config.physics, [(low, high)], gap=0.02, max_boxes=400)
    proven = _proven(bounds, config.physics.leg_stiffness_N_per_m)
    assert not np.all(proven[6:] >= worst[6:])
