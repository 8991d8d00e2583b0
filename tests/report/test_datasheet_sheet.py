"""The data sheet of a design in millimetres: every figure against tests/reference.py's independent
numpy model at the same poses (travel by its own bisection along each axis), the sheet's units
(mm, um, urad, mm/s, deg/s, N/um, kg, Hz) and its figure's axes."""

import math
import re

import numpy as np
import pytest
import reference
from matplotlib.figure import Figure

from stewart_opt.model.actuator import Actuator
from stewart_opt.model.datasheet import TravelLimits, datasheet, leg_window
from stewart_opt.model.physics import Physics
from stewart_opt.model.workspace import Workspace
from stewart_opt.report.datasheet_sheet import html_page, markdown, views_figure
from stewart_opt.report.plot import draw_top_view

MM = 1e-3
DESIGN = np.array([150.0, 40.0, 150.0, 50.0, 120.0])  # mm
PHYSICS = Physics(
    unit_m=MM,
    mass_kg=30.0,
    com=(0.0, 0.0, 50.0),
    inertia_kgm2=((0.1, 0.0, 0.0), (0.0, 0.1, 0.0), (0.0, 0.0, 0.15)),
    wrenches=((0.0, 20.0, -40.0, 1.0, 0.0, 0.0),),  # a load case: the capacity is the weight's alone
    leg_stiffness_N_per_m=1e7,
)
ACTUATOR = Actuator((0.115, 0.160), force_N=250.0, speed_m_s=0.05, resolution_m=1e-6, stiffness_N_per_m=1e7)
JOINT_LIMITS = (33.0, 36.0)
WORKSPACE = Workspace(
    translation={"x": (-10.0, 10.0), "y": (-10.0, 10.0), "z": (-5.0, 5.0)},
    rotation_deg={"roll": (-3.0, 3.0), "pitch": (-3.0, 3.0), "yaw": (-5.0, 5.0)},
    verify_grid=3,
)
OFFSETS = np.vstack([WORKSPACE.sample_offsets_rad(), WORKSPACE.verify_offsets_rad()])
BASE, PLATFORM = reference.joints(DESIGN)
RADIUS = reference.hexagon(DESIGN[2], DESIGN[3])[0]


def _pose(offset):
    return np.asarray(offset, dtype=float) + [0, 0, DESIGN[4], 0, 0, 0]


def _ok(offset, window, joint_limits) -> bool:
    """Every leg within its window and every joint angle within its limit (reference model)."""
    pose = _pose(offset)
    lengths = np.linalg.norm(reference.leg_vectors(BASE, PLATFORM, pose), axis=1)
    base_angle, platform_angle = reference.joint_angles_deg(BASE, PLATFORM, pose)
    return bool(
        np.all(lengths >= window[:, 0])
        and np.all(lengths <= window[:, 1])
        and np.all(base_angle <= joint_limits[0])
        and np.all(platform_angle <= joint_limits[1])
    )


def _reference_travel(axis: int, window, joint_limits) -> tuple[float, float]:
    """Bisection along one axis from the neutral pose: a fine walk outward to the first pose
    that breaks a limit, then halving that step down to 1e-9 radii (radians)."""
    ends = []
    reach, tolerance = (4 * RADIUS, 1e-9 * RADIUS) if axis < 3 else (math.pi, 1e-9)
    for sign in (-1.0, 1.0):
        inside, step = 0.0, reach / 1000
        while abs(inside) < reach and _ok(_along(axis, inside + sign * step), window, joint_limits):
            inside += sign * step
        outside = inside + sign * step
        while abs(outside - inside) > tolerance:
            middle = (inside + outside) / 2
            inside, outside = (middle, outside) if _ok(_along(axis, middle), window, joint_limits) else (inside, middle)
        ends.append(inside)
    return ends[0], ends[1]


def _along(axis, value):
    offset = np.zeros(6)
    offset[axis] = value
    return offset


@pytest.fixture(scope="module")
def reference_poses():
    """J_SI (N, 6, 6), the leg forces of the weight alone (N, 6), K (N, 6, 6), frequencies (N, 6)."""
    jacobians, forces, stiffness, frequencies = [], [], [], []
    for offset in OFFSETS:
        pose = _pose(offset)
        si_pose = np.concatenate([pose[:3] * MM, pose[3:]])
        jacobians.append(reference.twist_jacobian_complex_step(BASE * MM, PLATFORM * MM, si_pose))
        f, k, _, frequency = reference.physics_of(BASE, PLATFORM, pose, PHYSICS)
        forces.append(f[0])
        stiffness.append(k)
        frequencies.append(frequency)
    return np.array(jacobians), np.array(forces), np.array(stiffness), np.array(frequencies)


@pytest.fixture(scope="module")
def sheet():
    window = leg_window(ACTUATOR.leg_length_limits(MM))
    return datasheet(DESIGN, OFFSETS, PHYSICS, ACTUATOR, TravelLimits(window, JOINT_LIMITS))


def test_travel_is_the_reference_bisection_along_each_axis(sheet):
    window = np.tile(np.array(ACTUATOR.length_m) / MM, (6, 1))
    for axis, name in enumerate(("x", "y", "z", "roll", "pitch", "yaw")):
        low, high = _reference_travel(axis, window, JOINT_LIMITS)
        if axis < 3:
            got = np.array(sheet["travel_m"][name]) / MM
            assert got == pytest.approx([low, high], abs=2e-6 * RADIUS), name
        else:
            got = np.radians(sheet["travel_deg"][name])
            assert got == pytest.approx([low, high], abs=2e-6), name
        assert got[0] < 0 < got[1]


def test_load_stiffness_frequency_resolution_speed_are_the_reference_ones(sheet, reference_poses):
    jacobians, forces, stiffness, frequencies = reference_poses
    # the weight alone at the payload's com: forces scale with the mass
    assert sheet["load_capacity_kg"] == pytest.approx(250.0 * 30.0 / np.max(np.abs(forces)), rel=1e-9)
    compliance = np.linalg.inv(stiffness)
    least = np.min(1.0 / np.diagonal(compliance, axis1=1, axis2=2), axis=0)
    assert [sheet["stiffness_N_per_m"][a] for a in "xyz"] == pytest.approx(least[:3], rel=1e-9)
    assert sheet["first_frequency_hz"] == pytest.approx(np.min(frequencies[:, 0]), rel=1e-7)
    errors = 1e-6 * np.max(np.abs(np.linalg.inv(jacobians)).sum(axis=2), axis=0)
    assert [sheet["resolution_m"][a] for a in "xyz"] == pytest.approx(errors[:3], rel=1e-9)
    assert [sheet["resolution_rad"][a] for a in ("roll", "pitch", "yaw")] == pytest.approx(errors[3:], rel=1e-9)
    speeds = 0.05 / np.max(np.abs(jacobians), axis=(0, 1))
    assert [sheet["velocity_m_s"][a] for a in "xyz"] == pytest.approx(speeds[:3], rel=1e-9)
    assert [sheet["velocity_rad_s"][a] for a in ("roll", "pitch", "yaw")] == pytest.approx(speeds[3:], rel=1e-9)
    assert sheet["absent"] == {} and sheet["poses"] == len(OFFSETS)


def test_without_an_actuator_its_figures_are_absent_and_named():
    window = leg_window((115.0, 160.0))
    sheet = datasheet(DESIGN, OFFSETS, PHYSICS, None, TravelLimits(window, JOINT_LIMITS))
    needs = {"load_capacity_kg", "resolution_m", "resolution_rad", "velocity_m_s", "velocity_rad_s"}
    assert set(sheet["absent"]) == needs and not needs & set(sheet)
    assert "force_N" in sheet["absent"]["load_capacity_kg"] and "speed_m_s" in sheet["absent"]["velocity_m_s"]
    assert {"travel_m", "travel_deg", "stiffness_N_per_m", "first_frequency_hz"} <= set(sheet)
    text = markdown(sheet | {"design": dict(zip(("a1", "a2", "b1", "b2", "zp"), DESIGN))}, "sheet")
    assert "Not on this sheet" in text and "needs the actuator's force_N" in text


def test_stroke_ratio_window_keeps_each_leg_ratio_over_the_workspace():
    leg_range = np.array([[100.0, 150.0]] * 6)
    window = leg_window(None, 1.8, leg_range)
    assert window[0].tolist() == pytest.approx([150.0 / 1.8, 180.0])


def _row(text: str, figure: str, axis: str) -> tuple[float, str]:
    match = re.search(rf"\| {re.escape(figure)}[^|]* \| {axis} \| ([^|]+) \| ([^|]+) \|", text)
    assert match, (figure, axis)
    return match.group(1).strip(), match.group(2).strip()


def test_markdown_and_html_show_the_data_sheet_units(sheet):
    full = sheet | {"design": dict(zip(("a1", "a2", "b1", "b2", "zp"), DESIGN.tolist()))}
    text = markdown(full, "sheet", "views.png")
    value, unit = _row(text, "stiffness", "z")
    assert unit == "N/um" and float(value) == pytest.approx(sheet["stiffness_N_per_m"]["z"] * 1e-6, rel=1e-3)
    value, unit = _row(text, "resolution", "yaw")
    assert unit == "urad" and float(value) == pytest.approx(sheet["resolution_rad"]["yaw"] * 1e6, rel=1e-3)
    value, unit = _row(text, "speed about", "roll")
    assert unit == "deg/s" and float(value) == pytest.approx(math.degrees(sheet["velocity_rad_s"]["roll"]), rel=1e-3)
    value, unit = _row(text, "travel", "x")
    low, high = (float(v) for v in value.split(".."))
    assert unit == "mm" and [low, high] == pytest.approx(np.array(sheet["travel_m"]["x"]) * 1e3, rel=1e-3)
    assert "platform radius 104.1 mm" in text and "![dimensioned top and side view](views.png)" in text
    page = html_page(full, "sheet")
    # one file: the views inlined, nothing fetched
    assert page.count('src="data:image/png;base64,') == 1 and "http" not in page.replace("<!DOCTYPE html>", "")
    assert "N/um" in page and "urad" in page and "deg/s" in page


def test_views_have_their_unit_on_the_axes_and_a_scale_bar():
    figure = views_figure({"design": dict(zip(("a1", "a2", "b1", "b2", "zp"), DESIGN)), "unit_m": MM})
    top, side = figure.axes
    assert (top.get_xlabel(), top.get_ylabel()) == ("x (mm)", "y (mm)")
    assert (side.get_xlabel(), side.get_ylabel()) == ("x (mm)", "z (mm)")
    labels = {t.get_text() for ax in (top, side) for t in ax.texts}
    assert "20 mm" in labels  # the scale bar: 1, 2 or 5 x 10^k, at most 0.4 of the reach (104 and 120 mm)
    assert "zp 120 mm" in labels and f"R platform {RADIUS:.4g} mm" in labels
    # a view without a unit says so
    ax = Figure().subplots()
    draw_top_view(ax, DESIGN / 100)
    assert ax.get_xlabel() == "x (design units)"
    # ticks in mm for a design in units of 0.1 m: the plot's 1.0 reads 100
    ax = Figure().subplots()
    draw_top_view(ax, DESIGN / 100, unit_m=0.1)
    assert ax.xaxis.get_major_formatter()(1.0, 0) == "100"
