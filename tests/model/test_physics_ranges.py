"""The physics at the edges of what the config admits, against a 60-digit computation (mpmath) of
the direct SI forms; what it refuses, refused with the key and the range; singular poses as results."""

import itertools
import warnings

import mpmath as mp
import numpy as np
import pytest
import reference

from stewart_opt.model.physics import evaluate_design_physics
from stewart_opt.model.workspace_physics import physics_over_poses
from stewart_opt.study.config import physics_config as pc
from stewart_opt.study.errors import ConfigError

FIG4B = [2.0, 0.7321, 1.7321, 0.0, 1.0]
#: A general pose of the Fig. 4 (b) design (no symmetry left).
POSE = [0.05, -0.03, 1.02, 0.1, -0.05, 0.3]
WRENCH = [0.0, 60.0, -100.0, 2.0, 0.0, 0.0]
#: The Fig. 4 (b) design's singular yaw (README) and the float nearest the one a probe met.
NEAR_SINGULAR_YAW = np.radians(89.99999940395357)


def mp_physics(design, pose, physics, digits=60):
    """(leg forces (C, 6) N, translational stiffness (3,) N/m, frequencies (6,) Hz), computed with
    `digits` digits from J_SI = [n_i, (R b_i) x n_i] (metres), K = k J_SI^T J_SI and
    M_rb = [[m I, -m [r]x], [m [r]x, R I_c R^T + m [r]x^T [r]x]] (the forms of the model's
    docstring, not its scaled ones): forces from J_SI^T f = -load, 1 / (K^-1)_ii, and
    sqrt(eig(L^-1 K L^-T)) / (2 pi) with M_rb = L L^T."""
    base, platform = reference.joints(design)
    with mp.workdps(digits):
        u = mp.mpf(physics.unit_m)
        roll, pitch, yaw = (mp.mpf(float(v)) for v in pose[3:])
        rx = mp.matrix([[1, 0, 0], [0, mp.cos(roll), -mp.sin(roll)], [0, mp.sin(roll), mp.cos(roll)]])
        ry = mp.matrix([[mp.cos(pitch), 0, mp.sin(pitch)], [0, 1, 0], [-mp.sin(pitch), 0, mp.cos(pitch)]])
        rz = mp.matrix([[mp.cos(yaw), -mp.sin(yaw), 0], [mp.sin(yaw), mp.cos(yaw), 0], [0, 0, 1]])
        rotation = rz * ry * rx
        position = mp.matrix([mp.mpf(float(v)) * u for v in pose[:3]])
        rows = []
        for i in range(6):
            a = mp.matrix([mp.mpf(float(v)) * u for v in base[i]])
            b = rotation * mp.matrix([mp.mpf(float(v)) * u for v in platform[i]])
            leg = position + b - a
            n = leg / mp.norm(leg)
            rows.append([n[0], n[1], n[2], *_cross(b, n)])
        jacobian = mp.matrix(rows)
        m = mp.mpf(physics.mass_kg)
        arm = rotation * mp.matrix([mp.mpf(float(v)) * u for v in physics.com])
        weight = mp.matrix([0, 0, -m * mp.mpf(physics.gravity_m_s2)])
        forces = []
        for extra in physics.load_cases:
            load = mp.matrix([*weight, *_cross(arm, weight)]) + mp.matrix([mp.mpf(float(v)) for v in extra])
            forces.append([float(v) for v in mp.lu_solve(jacobian.T, -load)])
        stiffness = mp.mpf(physics.leg_stiffness_N_per_m) * jacobian.T * jacobian
        compliance = mp.inverse(stiffness)
        skew = mp.matrix([[0, -arm[2], arm[1]], [arm[2], 0, -arm[0]], [-arm[1], arm[0], 0]])
        inertia = mp.matrix([[mp.mpf(float(v)) for v in row] for row in physics.inertia_kgm2])
        rotational = rotation * inertia * rotation.T + m * (skew.T * skew)
        mass = mp.zeros(6, 6)
        for i, j in itertools.product(range(3), range(3)):
            mass[i, j] = m if i == j else 0
            mass[i, 3 + j], mass[3 + i, j] = -m * skew[i, j], m * skew[i, j]
            mass[3 + i, 3 + j] = rotational[i, j]
        inverse = mp.inverse(mp.cholesky(mass))
        reduced = inverse * stiffness * inverse.T
        eigenvalues = mp.eigsy((reduced + reduced.T) / 2, eigvals_only=True)
        frequencies = sorted(float(mp.sqrt(e) / (2 * mp.pi)) for e in eigenvalues)
        translational = [float(1 / compliance[i, i]) for i in range(3)]
    return np.array(forces), np.array(translational), np.array(frequencies)


def _cross(a, b):
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def _block(unit=0.1, mass=40.0, com=(0.0, 0.0, 0.3), gyration=(1.0, 1.0, 1.2), stiffness=2e7, gravity=9.81):
    """A physics block whose principal radii of gyration are `gyration` design units."""
    moments = [mass * (g * unit) ** 2 for g in gyration]
    return {
        "unit_m": unit,
        "gravity_m_s2": gravity,
        "payload": {"mass_kg": mass, "com": list(com), "inertia_kgm2": moments},
        "wrenches": [WRENCH],
        "leg_stiffness_N_per_m": stiffness,
    }


def _relative(actual, expected) -> float:
    return float(np.max(np.abs(np.asarray(actual) - expected) / np.abs(expected)))


# the ranges docs/configuration.md states
UNITS = (1e-6, 1e3)
MASSES = (1e-6, 1e7)
COM_LIMIT = 100.0
EDGE_COMS = [(0.0, 0.0, 0.0), (COM_LIMIT, 0.0, 0.0), (0.0, 0.0, COM_LIMIT), (-COM_LIMIT,) * 3]
# a thin rod (two least radii at the floor, the third within the triangle inequality), a heavy disc
LOW, HIGH = 1e-3, 1e3
EDGE_GYRATIONS = [(LOW, LOW, LOW * 1.4), (HIGH / 1.4, HIGH / 1.4, HIGH)]


@pytest.mark.parametrize("unit, mass", list(itertools.product(UNITS, MASSES)))
@pytest.mark.parametrize("com", EDGE_COMS)
@pytest.mark.parametrize("gyration", EDGE_GYRATIONS)
def test_every_index_agrees_with_60_digits_at_the_edges_of_the_admitted_ranges(unit, mass, com, gyration):
    physics = pc.parse_physics(_block(unit, mass, com, gyration), "edge.yaml")  # admitted
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        result = evaluate_design_physics(FIG4B, POSE, physics)
    forces, translational, frequencies = mp_physics(FIG4B, POSE, physics)
    assert not result.singular
    assert _relative(result.leg_forces_N, forces) < 1e-12
    assert _relative(result.translational_stiffness_N_per_m, translational) < 1e-12
    # the worst case measured: 6e-10 (com 100 design units, radius of gyration 1e-3)
    assert _relative(result.natural_frequencies_hz, frequencies) < 1e-8


@pytest.mark.parametrize("stiffness", (1.0, 1e12))
@pytest.mark.parametrize("gravity", (0.0, 1e3))
def test_stiffness_and_gravity_edges_agree_with_60_digits(stiffness, gravity):
    physics = pc.parse_physics(_block(stiffness=stiffness, gravity=gravity), "edge.yaml")
    result = evaluate_design_physics(FIG4B, POSE, physics)
    forces, translational, frequencies = mp_physics(FIG4B, POSE, physics)
    assert _relative(result.leg_forces_N[1:], forces[1:]) < 1e-12  # case 0 is zero without gravity
    assert _relative(result.translational_stiffness_N_per_m, translational) < 1e-12
    assert _relative(result.natural_frequencies_hz, frequencies) < 1e-10


@pytest.mark.parametrize(
    "change, key",
    [
        ({"payload": {"mass_kg": 40, "inertia_kgm2": [1e-20, 1e-20, 1e-20]}}, "physics.payload.inertia_kgm2"),
        ({"payload": {"mass_kg": 40, "inertia_kgm2": [1e-300, 1e-300, 1e-300]}}, "physics.payload.inertia_kgm2"),
        ({"payload": {"mass_kg": 40, "inertia_kgm2": [5e-324, 5e-324, 1e-323]}}, "physics.payload.inertia_kgm2"),
        ({"payload": {"mass_kg": 40, "inertia_kgm2": [1e9, 1e9, 1e9]}}, "physics.payload.inertia_kgm2"),
        ({"payload": {"mass_kg": 40, "com": [0, 0, 1e8], "inertia_kgm2": [0.4, 0.4, 0.6]}}, "physics.payload.com[2]"),
        ({"payload": {"mass_kg": 40, "com": [1e11, 0, 0], "inertia_kgm2": [0.4, 0.4, 0.6]}}, "physics.payload.com[0]"),
        ({"payload": {"mass_kg": 1e-20, "com": [0, 0, 1e4], "inertia_kgm2": [1e-16] * 3}}, "physics.payload.mass_kg"),
        ({"unit_m": 1e9}, "physics.unit_m"),
        ({"unit_m": 1e-12}, "physics.unit_m"),
        ({"leg_stiffness_N_per_m": 1e-3}, "physics.leg_stiffness_N_per_m"),
        ({"gravity_m_s2": 1e5}, "physics.gravity_m_s2"),
    ],
)
def test_values_outside_the_ranges_are_refused_naming_the_key_and_the_range(change, key):
    block = _block() | change
    with pytest.raises(ConfigError) as error:
        pc.parse_physics(block, "bad.yaml")
    message = str(error.value)
    assert error.value.key == key and message.startswith(f"bad.yaml: {key}: expected ")
    assert " in [" in message and "\n" not in message


def test_a_3x2_inertia_is_refused_in_plain_words():
    block = _block() | {"payload": {"mass_kg": 40, "inertia_kgm2": [[0.4, 0], [0, 0.4], [0, 0]]}}
    with pytest.raises(ConfigError) as error:
        pc.parse_physics(block, "bad.yaml")
    assert "expected expected" not in str(error.value) and "of a symmetric 3x3 inertia" in str(error.value)


def test_a_payload_six_legs_cannot_hold_is_refused_at_config_time():
    physics = pc.parse_physics(_block(mass=400.0), "heavy.yaml")
    with pytest.raises(ConfigError) as error:
        pc.parse_physics_limits({"leg_force_N": {"max": 180}}, physics, "heavy.yaml")
    # |weight + wrench| = |(0, 60, -100 - 3924)| = 4024.45 N > 6 x 180 N
    assert error.value.key == "constraints.leg_force_N.max"
    assert "cannot be held" in str(error.value) and "4024.45 N" in str(error.value)
    assert pc.parse_physics_limits({"leg_force_N": {"max": 700}}, physics, "heavy.yaml").leg_force_max_N == 700


def test_the_singular_pose_is_a_result_without_warnings():
    physics = pc.parse_physics(_block(), "demo.yaml")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        exact = evaluate_design_physics(FIG4B, [0, 0, 1, 0, 0, np.pi / 2], physics)
        near = evaluate_design_physics(FIG4B, [0, 0, 1, 0, 0, NEAR_SINGULAR_YAW], physics)
    assert exact.singular and np.all(np.isinf(exact.leg_forces_N))
    assert exact.natural_frequencies_hz[0] == 0 and np.all(exact.natural_frequencies_hz[1:] > 1)
    assert exact.translational_stiffness_N_per_m[2] == 0  # the free motion lifts the platform
    # 6e-9 rad from it: J is regular to 4.5e-9 of its scale; forces of 1e10 N, still the right ones
    assert not near.singular
    forces, translational, frequencies = mp_physics(FIG4B, [0, 0, 1, 0, 0, NEAR_SINGULAR_YAW], physics)
    assert _relative(near.leg_forces_N, forces) < 1e-6
    assert _relative(near.translational_stiffness_N_per_m, translational) < 1e-6
    assert _relative(near.natural_frequencies_hz, frequencies) < 1e-6


def test_over_poses_through_the_singular_yaw_counts_it():
    physics = pc.parse_physics(_block(), "demo.yaml")
    offsets = np.zeros((7, 6))
    offsets[:, 5] = np.radians([80, 85, 89, 90, 91, 95, 89.99999940395357])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        over = physics_over_poses(FIG4B, offsets, physics)
    assert over.singular.tolist() == [False, False, False, True, False, False, False]
    assert over.lowest_first_frequency()["singular"] and over.lowest_first_frequency()["value_hz"] == 0
    assert over.to_json()["worst_leg_force"]["value_N"] is None and over.to_json()["singular_poses"] == 1


def test_certified_physics_over_the_singular_yaw_box_names_the_pose():
    pytest.importorskip("flint")
    from stewart_opt.certify.physics_bound import certify_physics_box

    physics = pc.parse_physics(_block(), "demo.yaml")
    low, high = np.zeros(6), np.zeros(6)
    low[5], high[5] = np.radians([80, 95])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        bounds = certify_physics_box(FIG4B, physics, low, high, max_boxes=2000)
    assert bounds.status == "singular" and bounds.leg_force_upper_N is None and bounds.frequency_lower_hz == 0
    assert np.degrees(bounds.singular_pose[5]) == pytest.approx(90, abs=1e-6)
    record = bounds.to_json()
    assert record["singular_offset"]["yaw"] == pytest.approx(90, abs=1e-6) and "singular" in record["message"]
    assert record["leg_force_N"]["found"] is None  # inf, JSON-safe


def test_a_frequency_cost_mismatch_names_the_physics_model_not_an_svd(monkeypatch):
    """A physical cost is verified by the physics model: a disagreement says so (here the model's
    frequencies are halved behind the solver's back, so the NLP's value cannot match them)."""
    from dataclasses import replace

    from stewart_opt.model.workspace import Workspace
    from stewart_opt.nlp.costs import physics_costs
    from stewart_opt.nlp.formulations.pose_constraints import WorkspaceLimits
    from stewart_opt.nlp.workspace.solver import WorkspaceSolver

    def halved(design, offsets, physics):
        over = physics_over_poses(design, offsets, physics)
        return replace(over, frequencies_hz=over.frequencies_hz / 2)

    monkeypatch.setattr(physics_costs, "physics_over_poses", halved)
    physics = pc.parse_physics(_block(), "demo.yaml")
    workspace = Workspace({"z": (-0.1, 0.1)}, {}, verify_grid=2)
    limits = WorkspaceLimits(physics=physics)
    result = WorkspaceSolver("lowest_natural_frequency", workspace, constraints=limits).solve(FIG4B, "fig4b")
    assert not result.success
    assert result.failure.startswith("the physics model's value ") and "SVD" not in result.failure


def test_an_architecturally_singular_hexapod_has_a_zero_mode_per_free_motion():
    """Vertical legs (base = platform, a unit hexagon): x, y and yaw are free, so three modes have
    no stiffness; z and roll / pitch ring at sqrt(6 k / m) and sqrt(3 k u^2 / I) / (2 pi)."""
    from stewart_opt.model.physics import evaluate_physics

    angles = np.radians(np.arange(6) * 60.0)
    joints = np.column_stack([np.cos(angles), np.sin(angles), np.zeros(6)])
    block = _block(com=(0.0, 0.0, 0.0))
    physics = pc.parse_physics(block, "vertical.yaml")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        result = evaluate_physics(joints, joints, [0, 0, 1, 0, 0, 0], physics)
    k, m, u = physics.leg_stiffness_N_per_m, physics.mass_kg, physics.unit_m
    inertia = np.diag(physics.inertia_kgm2)
    expected = np.sqrt([6 * k / m, 3 * k * u**2 / inertia[0], 3 * k * u**2 / inertia[1]]) / (2 * np.pi)
    assert result.singular and result.natural_frequencies_hz[:3].tolist() == [0.0, 0.0, 0.0]
    assert np.allclose(np.sort(result.natural_frequencies_hz[3:]), np.sort(expected), rtol=1e-12)
    assert result.translational_stiffness_N_per_m[:2].tolist() == [0.0, 0.0]
    assert result.translational_stiffness_N_per_m[2] == pytest.approx(6 * k, rel=1e-12)
