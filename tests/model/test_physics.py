"""SI statics and dynamics (model/physics.py) against tests/reference.py and closed forms."""

import math

import numpy as np
import pytest
import reference

from stewart_opt.model.physics import Physics, evaluate_design_physics, evaluate_physics, general_physics

G = 9.81


def _random_inertia(rng) -> np.ndarray:
    """A physically realisable inertia (3, 3): principal moments obeying the triangle inequality, turned."""
    moments = rng.uniform(0.02, 0.1, 3)
    moments[2] = min(moments[2], moments[0] + moments[1])
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    return q @ np.diag(moments) @ q.T


def _random_case(rng):
    base, platform, _ = reference.general_architecture()
    base = base * rng.uniform(0.8, 1.2, (6, 1))
    platform = platform * rng.uniform(0.8, 1.2, (6, 1))
    pose = np.array([*rng.uniform(-0.2, 0.2, 2), rng.uniform(1.2, 1.8), *np.radians(rng.uniform(-15, 15, 3))])
    physics = Physics(
        unit_m=rng.uniform(0.05, 2.0),
        gravity_m_s2=rng.uniform(1.0, 10.0),
        mass_kg=rng.uniform(0.5, 50.0),
        com=tuple(rng.uniform(-0.3, 0.3, 3)),
        inertia_kgm2=tuple(map(tuple, _random_inertia(rng))),
        wrenches=tuple(tuple(rng.uniform(-20, 20, 6)) for _ in range(int(rng.integers(0, 3)))),
        leg_stiffness_N_per_m=rng.uniform(1e5, 1e8),
    )
    return base, platform, pose, physics


def _close(actual, expected, rtol=1e-9):
    scale = np.max(np.abs(expected))
    assert np.max(np.abs(np.asarray(actual) - expected)) <= rtol * scale, (actual, expected)


def test_random_poses_designs_payloads_and_load_cases_match_the_reference(rng):
    for _ in range(12):
        base, platform, pose, physics = _random_case(rng)
        result = evaluate_physics(base, platform, pose, physics)
        forces, stiffness, mass_matrix, frequencies = reference.physics_of(base, platform, pose, physics)
        assert result.leg_forces_N.shape == (1 + len(physics.wrenches), 6)
        _close(result.leg_forces_N, forces)
        _close(result.stiffness_SI, stiffness)
        _close(result.mass_matrix, mass_matrix)
        _close(result.natural_frequencies_hz, frequencies)
        assert np.all(np.diff(result.natural_frequencies_hz) >= 0)
        # the CasADi Function's own symbolic solve (what the NLP uses) agrees too
        function = general_physics()
        for case, wrench in enumerate(physics.load_cases):
            out = function(base=base, platform=platform, pose=pose, wrench=wrench, **physics.parameters())
            _close(np.array(out["leg_forces"]).ravel(), forces[case])
        # compliance along x, y, z from an independent inverse
        compliance = np.linalg.inv(stiffness)
        _close(result.translational_stiffness_N_per_m, 1.0 / np.diag(compliance)[:3])


@pytest.mark.parametrize(
    "design", [[3.464, 0.0, 1.732, 0.0, 1.732], [2.0, 0.7321, 1.7321, 0.0, 1.0], [2.6, 0.4, 1.1, 0.7, 1.4]]
)
def test_symmetric_design_payload_on_the_axis_shares_the_weight_equally(design):
    # Three-fold symmetry with mirror pairs makes all six legs equivalent at the neutral pose and
    # the weight on the axis has no moment about the centre: sum f n_z = m g with equal f.
    physics = Physics(unit_m=0.1, mass_kg=10.0, com=(0.0, 0.0, 0.3), leg_stiffness_N_per_m=2e7)
    pose = [0, 0, design[4], 0, 0, 0]
    result = evaluate_design_physics(design, pose, physics)
    base, platform = reference.joints(design)
    legs = reference.leg_vectors(base, platform, pose)
    n_z = legs[:, 2] / np.linalg.norm(legs, axis=1)
    assert np.allclose(result.leg_forces_N[0], 10.0 * G / (6 * n_z), rtol=1e-12)
    assert np.all(result.leg_forces_N[0] > 0)  # a weight on top compresses the legs


@pytest.mark.parametrize("edge,unit", [(1.0, 0.1), (0.4, 1.0), (3.0, 0.02)])
def test_cubic_configuration_stiffness_and_frequencies(edge, unit):
    base, platform, height = reference.cubic_configuration(edge)
    k, m, moments = 3e6, 4.0, (0.011, 0.013, 0.02)
    physics = Physics(
        unit_m=unit,
        mass_kg=m,
        com=(0.0, 0.0, 0.0),
        inertia_kgm2=tuple(map(tuple, np.diag(moments))),
        leg_stiffness_N_per_m=k,
    )
    result = evaluate_physics(base, platform, [0, 0, height, 0, 0, 0], physics)
    d = edge * unit  # cube edge in metres
    expected = k * np.diag([2, 2, 2, d**2 / 2, d**2 / 2, 2 * d**2])
    assert np.allclose(result.stiffness_SI, expected, rtol=0, atol=1e-10 * expected.max())
    # K and M_rb diagonal: each mode is one axis, omega^2 = K_ii / M_ii
    omega2 = np.diag(expected) / np.array([m, m, m, *moments])
    assert np.allclose(result.natural_frequencies_hz, np.sort(np.sqrt(omega2)) / (2 * math.pi), rtol=1e-10)
    assert np.allclose(result.translational_stiffness_N_per_m, 2 * k, rtol=1e-10)


def test_singular_pose_reports_infinite_forces_not_a_crash():
    design = [2.0, 0.5, 1.0, 0.5, 1.0]
    # the platform in the base plane is singular: every leg horizontal, no vertical support
    result = evaluate_design_physics(design, [0, 0, 0, 0, 0, 0], Physics())
    assert np.isfinite(result.stiffness_SI).all()
    assert np.all(np.isinf(result.leg_forces_N))
    assert result.singular
    # infinite compliance along z, which the null space (z, roll, pitch) reaches; x and y are held
    assert result.translational_stiffness_N_per_m[2] == 0
    assert np.all(result.translational_stiffness_N_per_m[:2] > 0)
    assert result.natural_frequencies_hz[0] == 0
    assert np.isfinite(evaluate_design_physics(design, [0, 0, 1, 0, 0, 0], Physics()).leg_forces_N).all()


def test_over_poses_matches_the_reference_and_names_the_worst(rng):
    from stewart_opt.model.workspace_physics import physics_over_poses

    design = np.array([2.3, 0.6, 1.1, 0.4, 1.3])
    physics = Physics(
        unit_m=0.2,
        mass_kg=7.0,
        com=(0.05, -0.02, 0.3),
        inertia_kgm2=tuple(map(tuple, _random_inertia(rng))),
        wrenches=((5.0, 0.0, 0.0, 0.0, 0.0, 1.0), (0.0, -8.0, 3.0, 0.5, 0.0, 0.0)),
        leg_stiffness_N_per_m=2e7,
    )
    offsets = np.column_stack([rng.uniform(-0.2, 0.2, (30, 3)), np.radians(rng.uniform(-10, 10, (30, 3)))])
    result = physics_over_poses(design, offsets, physics)
    base, platform = reference.joints(design)
    largest, first = [], []
    for row, offset in enumerate(offsets):
        pose = offset + [0, 0, design[4], 0, 0, 0]
        forces, stiffness, _, frequencies = reference.physics_of(base, platform, pose, physics)
        _close(result.leg_forces_N[row], forces)
        _close(result.frequencies_hz[row], frequencies)
        _close(result.translational_stiffness_N_per_m[row], 1.0 / np.diag(np.linalg.inv(stiffness))[:3])
        largest.append(np.abs(forces).max())
        first.append(frequencies[0])
    worst = result.worst_leg_force()
    assert worst["value_N"] == pytest.approx(max(largest), rel=1e-9)
    row = int(np.argmax(largest))
    assert worst["offset"]["x"] == pytest.approx(offsets[row, 0])
    assert result.lowest_first_frequency()["value_hz"] == pytest.approx(min(first), rel=1e-9)
