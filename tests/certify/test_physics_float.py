"""Float-interval bounds of the physical indices over batches of boxes (certify/physics_float.py).

Each bound is checked at >= 10^4 poses per design: every box's vertices and random poses by the
independent reference model (tests/reference.physics_of: equilibrium with the complex-step
Jacobian, eig(M_rb^-1 K)), many more random poses by the toolbox's vectorised model, and a local
search (L-BFGS-B from the worst of them) for the largest |f_i| and the least first frequency,
its end re-evaluated by the reference. A force bound below a value found, or a frequency bound
above one, is a bug; so is a mutation (a dropped remainder) that still passes.
"""

import itertools
import math
from dataclasses import replace

import numpy as np
import pytest
import reference
from scipy.optimize import minimize

from stewart_opt.certify import physics_float
from stewart_opt.certify.datasheet_bound import _found as datasheet_quantities
from stewart_opt.certify.physics_bound import PhysicsBoxModel
from stewart_opt.certify.physics_float import FloatPhysicsModel
from stewart_opt.model.datasheet import jacobians_SI
from stewart_opt.model.physics import Physics
from stewart_opt.model.workspace_physics import physics_over_poses

DEG = math.pi / 180
DEMO = Physics(
    unit_m=0.1, mass_kg=40.0, com=(0.0, 0.0, 0.3), inertia_kgm2=((0.4, 0, 0), (0, 0.4, 0), (0, 0, 0.6)),
    wrenches=((0, 60, -100, 2, 0, 0),), leg_stiffness_N_per_m=2e7,
)  # fmt: skip
TILTED = Physics(
    unit_m=0.25, gravity_m_s2=9.81, mass_kg=12.0, com=(0.1, -0.05, 0.4),
    inertia_kgm2=((0.3, 0.02, -0.01), (0.02, 0.25, 0.03), (-0.01, 0.03, 0.4)),
    wrenches=((20, 0, 0, 0, 0, 3), (0, -15, 40, 1, -2, 0)), leg_stiffness_N_per_m=5e6,
)  # fmt: skip
#: configs/datasheet_h840.yaml's payload (millimetres) and a near 3-3 design of its kind
H840 = Physics(
    unit_m=0.001, mass_kg=30.0, com=(0.0, 0.0, 50.0), inertia_kgm2=((0.1, 0, 0), (0, 0.1, 0), (0, 0, 0.15)),
    leg_stiffness_N_per_m=1e7,
)  # fmt: skip
#: (design, physics, workspace half-ranges (6,): length, radians)
CASES = {
    "demo": ([2.6457, 0.2, 1.6234, 0.2, 1.2238], DEMO, [0.1, 0.1, 0.1, 5 * DEG, 5 * DEG, 5 * DEG]),
    "tilted": ([2.2, 0.4, 1.5, 0.3, 1.3], TILTED, [0.05, 0.05, 0.05, 4 * DEG, 4 * DEG, 4 * DEG]),
    "h840": ([20.0, 254.44, 20.0, 162.34, 300.0], H840, [50, 50, 25, 15 * DEG, 15 * DEG, 30 * DEG]),
}
BOXES = 16
SAMPLES = 10_000


def _boxes(half: np.ndarray, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """BOXES boxes (lows, highs) inside [-half, half], widths 1/64 .. 1/4 of the range, some at a corner."""
    rng = np.random.default_rng(seed)
    widths = 2 * half * rng.choice([1 / 64, 1 / 32, 1 / 16, 1 / 8], size=(BOXES, 1))
    lows = rng.uniform(-half, half - widths)
    lows[: BOXES // 2] = np.where(rng.random((BOXES // 2, 6)) < 0.5, -half, half - widths[: BOXES // 2])
    return lows, lows + widths


def _reference(design, physics, offset) -> tuple[float, float]:
    base, platform = reference.joints(design)
    forces, _, _, frequencies = reference.physics_of(
        base, platform, np.asarray(offset) + [0, 0, design[4], 0, 0, 0], physics
    )
    return float(np.max(np.abs(forces))), float(frequencies[0])


def _searched(design, physics, low, high, starts) -> list[np.ndarray]:
    """Ends of bounded L-BFGS-B searches for the largest |f_i| and the least frequency from `starts`."""
    ends = []
    for sign, field in ((-1.0, "pose_max_force"), (1.0, "first_frequency")):

        def value(p, sign=sign, field=field):
            return sign * float(getattr(physics_over_poses(design, p[None], physics), field)[0])

        for start in starts:
            ends.append(
                minimize(value, start, method="L-BFGS-B", bounds=list(zip(low, high)), options={"maxiter": 60}).x
            )
    return ends


@pytest.fixture(scope="module", params=sorted(CASES))
def case(request):
    design, physics, half = CASES[request.param]
    half = np.asarray(half, dtype=float)
    lows, highs = _boxes(half, seed=len(request.param))
    force, frequency, _, _ = FloatPhysicsModel(design, physics).over_many(lows, highs)
    return request.param, np.asarray(design, dtype=float), physics, lows, highs, force, frequency


def test_the_bounds_hold_at_sampled_and_searched_poses(case):
    name, design, physics, lows, highs, force, frequency = case
    rng = np.random.default_rng(3)
    per_box = SAMPLES // BOXES
    for b, (low, high) in enumerate(zip(lows, highs)):
        poses = rng.uniform(low, high, size=(per_box, 6))
        over = physics_over_poses(design, poses, physics)
        assert np.all(over.pose_max_force <= force[b] * (1 + 1e-12)), (name, b)
        assert np.all(over.first_frequency >= frequency[b] * (1 - 1e-12)), (name, b)
        vertices = np.array(list(itertools.product(*zip(low, high))))
        worst = poses[np.argsort(-over.pose_max_force)[:1]], poses[np.argsort(over.first_frequency)[:1]]
        checked = (
            list(vertices[::8])
            + list(rng.uniform(low, high, size=(6, 6)))
            + _searched(design, physics, low, high, np.vstack(worst))
        )
        for pose in checked:
            f, q = _reference(design, physics, pose)
            assert f <= force[b] * (1 + 1e-12), (name, b, pose)
            assert q >= frequency[b] * (1 - 1e-12), (name, b, pose)


def test_the_data_sheet_quantities_hold_at_sampled_poses(case):
    """figures_over_many's 15 upper bounds (max |J_SI,ij|, sum |(J_SI^-1)_ji|, sum (J_SI^-1)_ji^2)
    against J_SI and its inverse by numpy at the vertices and 600 random poses of each box."""
    name, design, physics, lows, highs, _, _ = case
    upper, _, _ = FloatPhysicsModel(design, physics).figures_over_many(lows, highs)
    rng = np.random.default_rng(7)
    for b, (low, high) in enumerate(zip(lows, highs)):
        poses = np.vstack([np.array(list(itertools.product(*zip(low, high)))), rng.uniform(low, high, size=(600, 6))])
        values, singular = datasheet_quantities(jacobians_SI(design, poses, physics))
        assert not singular.any()
        assert np.all(values <= upper[b] * (1 + 1e-12)), (name, b)


def test_the_bounds_are_finite_and_near_the_samples_on_small_boxes(case):
    """On the 1/64 and 1/32 boxes both bounds are proven and within 5 % of the sampled extremes."""
    name, design, physics, lows, highs, force, frequency = case
    widths = (highs - lows) / (highs - lows).max(axis=1, keepdims=True)
    small = np.flatnonzero(np.max((highs - lows) / (2 * np.asarray(CASES[name][2])), axis=1) <= 1 / 32 + 1e-12)
    assert len(small) > 0 and widths.shape == lows.shape
    for b in small:
        poses = np.random.default_rng(b).uniform(lows[b], highs[b], size=(2000, 6))
        over = physics_over_poses(design, poses, physics)
        assert np.isfinite(force[b]) and force[b] <= 1.05 * over.pose_max_force.max(), (name, b)
        assert frequency[b] >= 0.95 * over.first_frequency.min(), (name, b)


def test_the_float_bounds_are_no_looser_than_the_arb_model_on_small_boxes():
    """On the H-840 design's small corner boxes (where the data sheet's extremes are) the float
    bounds are at least as tight as physics_bound.PhysicsBoxModel's (arb, one box at a time)."""
    design, physics, half = CASES["h840"]
    half = np.asarray(half)
    lows = np.array([-half, [half[0] - half[0] / 16, -half[1], half[2] - half[2] / 16, -half[3], -half[4], -half[5]]])
    highs = lows + 2 * half / 32
    force, frequency, _, _ = FloatPhysicsModel(design, physics).over_many(lows, highs)
    arb_model = PhysicsBoxModel(design, physics)
    for b in range(len(lows)):
        arb_force, arb_frequency, _, _ = arb_model.over(lows[b], highs[b])
        assert force[b] <= arb_force * (1 + 1e-9)
        assert frequency[b] >= arb_frequency * (1 - 1e-9)


def _violated(design, physics, lows, highs, force, frequency) -> bool:
    """Whether a sampled pose of some box lies past its bounds."""
    rng = np.random.default_rng(5)
    for b, (low, high) in enumerate(zip(lows, highs)):
        poses = np.vstack([np.array(list(itertools.product(*zip(low, high)))), rng.uniform(low, high, size=(500, 6))])
        over = physics_over_poses(design, poses, physics)
        if over.pose_max_force.max() > force[b] * (1 + 1e-9) or over.first_frequency.min() < frequency[b] * (1 - 1e-9):
            return True
    return False


@pytest.mark.parametrize("mutation", ["jacobian_spread", "rotation_spread"])
def test_mutation_a_dropped_box_spread_is_caught(mutation, monkeypatch):
    """Bounding each box with J (and dJ = 0) at its centre, or with the payload's rotation at its
    centre (loads and mass matrix), gives bounds that sampled poses break."""
    design, physics, half = CASES["h840"]
    half = np.asarray(half, dtype=float)
    lows, highs = _boxes(half, seed=11)
    if mutation == "jacobian_spread":
        real = physics_float.FloatIntervalModel.over_many

        def centre_jacobian(self, lows, highs, centred_derivatives=True):
            out = real(self, lows, highs, centred_derivatives)
            return [replace(b, J=b.centre.J, dJ=(b.dJ[0], np.zeros_like(b.dJ[1])), taylor_J=None) for b in out]

        monkeypatch.setattr(physics_float.FloatIntervalModel, "over_many", centre_jacobian)
    else:
        real = physics_float.rotations_over

        def centre_rotation(angle_balls):
            R, dR = real([[ball.mid() for ball in row] for row in angle_balls])
            return R, physics_float.Intervals(dR.lo * 0.0, dR.hi * 0.0)

        monkeypatch.setattr(physics_float, "rotations_over", centre_rotation)
    force, frequency, _, _ = FloatPhysicsModel(design, physics).over_many(lows, highs)
    assert _violated(design, physics, lows, highs, force, frequency)


def test_a_box_where_a_leg_can_reach_zero_length_gets_no_number():
    """Over a box where a leg's length interval reaches 0 (J undefined there) every data-sheet
    bound is inf, never nan (a nan leaf would have made the sheet's speed nan)."""
    design = [0.5797602216731974, 0.1558995487094829, 2.930166542221947, 0.6342499522008738, 0.9706435414657849]
    physics = Physics(unit_m=0.1, mass_kg=10.0, com=(0.0, 0.0, 0.2), leg_stiffness_N_per_m=1e7)
    high = np.array([0.3, 0.3, 0.3, 15 * DEG, 15 * DEG, 60 * DEG])
    model = FloatPhysicsModel(design, physics)
    with np.errstate(invalid="ignore"):  # the interval model's own inf * 0 over that box
        upper, _, _ = model.figures_over_many(-high[None], high[None])
        force, frequency, _, _ = model.over_many(-high[None], high[None])
    assert not np.isnan(upper).any()
    assert np.isinf(upper).all()
    assert np.isinf(force[0]) and frequency[0] == 0.0


def _direct_mass_matrix(physics, angles) -> np.ndarray:
    """M_d (6, 6) for twists in design units, composed directly: [[m I, -m [r]x], [m [r]x, R I R^T / u^2
    + m [r]x^T [r]x]], r = R c, R from tests/reference.py."""
    R = reference.rotation(*angles)
    r = R @ np.asarray(physics.com, dtype=float)
    skew = np.array([[0, -r[2], r[1]], [r[2], 0, -r[0]], [-r[1], r[0], 0]])
    m = physics.mass_kg
    rotational = R @ np.asarray(physics.inertia_kgm2, dtype=float) @ R.T / physics.unit_m**2 + m * skew.T @ skew
    return np.block([[m * np.eye(3), -m * skew], [m * skew, rotational]])


@pytest.mark.parametrize("name", ["tilted", "h840"])
def test_the_mass_matrix_enclosures_hold_and_stay_narrow(name):
    """Over a 32nd of each case's rotations at a corner: M_d's enclosure holds the direct form at 300
    sampled rotations, its derivatives' the central differences; and the derivatives' enclosure is
    narrow (rotating the isotropic part too, as a direct composition in intervals does, made its
    radius 75 % of the derivative on the H-840 payload's box; now under 15 %)."""
    from stewart_opt.certify.arb import interval

    design, physics, half = CASES[name]
    low = -np.asarray(half[3:], dtype=float)
    high = low + 2 * np.asarray(half[3:], dtype=float) / 32
    model = FloatPhysicsModel(design, physics)
    R, dR = physics_float.rotations_over([[interval(lo, hi) for lo, hi in zip(low, high)]])
    M, dM = model._mass_matrix(R), model._mass_matrix(R, dR)
    rng = np.random.default_rng(2)
    scale = np.abs(_direct_mass_matrix(physics, low)).max()
    step = 1e-6
    for angles in rng.uniform(low + step, high - step, size=(300, 3)):
        direct = _direct_mass_matrix(physics, angles)
        assert np.all(M.lo[0] <= direct + 1e-12 * scale) and np.all(direct <= M.hi[0] + 1e-12 * scale)
        for k in range(3):
            shift = np.eye(3)[k] * step
            slope = (_direct_mass_matrix(physics, angles + shift) - _direct_mass_matrix(physics, angles - shift)) / (
                2 * step
            )
            assert np.all(dM.lo[0, k] <= slope + 1e-6 * scale) and np.all(slope <= dM.hi[0, k] + 1e-6 * scale)
    mid, rad = dM.mid_rad()
    if name == "h840":
        assert rad.max() <= 0.15 * np.abs(mid).max()


def _linearised_only(monkeypatch):
    """The frequency from _frequency_linearised alone: the congruent bound made unproven (0)."""
    real = FloatPhysicsModel._frequency_congruent

    def unproven(self, *args):
        frequency, *rest = real(self, *args)
        return (np.zeros_like(frequency), *rest)

    monkeypatch.setattr(FloatPhysicsModel, "_frequency_congruent", unproven)


def _corner_boxes(half, fractions):
    """Boxes of the given fractions of each range at the lowest corner and at (high, low, high, low, high, low)."""
    lows, highs = [], []
    for fraction in fractions:
        width = 2 * half * fraction
        for corner in (-half, np.where(np.arange(6) % 2 == 0, half - width, -half)):
            lows.append(corner)
            highs.append(corner + width)
    return np.array(lows), np.array(highs)


@pytest.mark.parametrize("name", ["demo", "h840"])
def test_the_linearised_frequency_bound_holds_and_is_sharp_on_small_boxes(name, monkeypatch):
    """Alone (the congruent bound unproven): below the least frequency of 3000 sampled poses and of
    the vertices on boxes of 1/64 .. 1/16 of the ranges at two corners, and within 0.8 % of it on the
    64ths (measured on the H-840 design: 0.4 %; the congruent bound: 1.0 %)."""
    design, physics, half = CASES[name]
    half = np.asarray(half, dtype=float)
    lows, highs = _corner_boxes(half, [1 / 64, 1 / 32, 1 / 16])
    _linearised_only(monkeypatch)
    _, frequency, _, _ = FloatPhysicsModel(design, physics).over_many(lows, highs)
    rng = np.random.default_rng(4)
    for b, (low, high) in enumerate(zip(lows, highs)):
        poses = np.vstack([np.array(list(itertools.product(*zip(low, high)))), rng.uniform(low, high, size=(3000, 6))])
        least = physics_over_poses(design, poses, physics).first_frequency.min()
        assert frequency[b] <= least * (1 + 1e-12), (name, b)
        if b < 2:
            assert frequency[b] >= 0.992 * least, (name, b, frequency[b] / least)


def _congruence_excess(design, physics, lows, highs, samples=400) -> float:
    """The largest lambda_max(T N T) / its bound at sampled poses of each box: N = Z^T M_d Z by the
    direct composition (_direct_mass_matrix), T = I - Delta_l / 2 from the model's own Z, Delta_c, D."""
    model = FloatPhysicsModel(design, physics)
    captured = {}
    real = FloatPhysicsModel._frequency_linearised

    def capture(self, e, Z, usable, centre_N, moved, target):
        captured.update(e=e, Z=Z, centre_N=centre_N, moved=moved)
        return real(self, e, Z, usable, centre_N, moved, target)

    FloatPhysicsModel._frequency_linearised = capture
    try:
        model.over_many(lows, highs)
    finally:
        FloatPhysicsModel._frequency_linearised = real
    e, Z = captured["e"], captured["Z"]
    delta_c, D, _, largest, inside = model._linear_congruence(captured["centre_N"], captured["moved"], e.steps, e.ends)
    assert inside.all()
    rng = np.random.default_rng(6)
    worst = 0.0
    for b, (low, high) in enumerate(zip(lows, highs)):
        for pose in rng.uniform(low, high, size=(samples, 6)):
            N = Z[b].T @ _direct_mass_matrix(physics, pose[3:]) @ Z[b]
            d = (pose - e.centres[b])[e.active]
            T = np.eye(6) - 0.5 * (delta_c[b] + np.tensordot(d, D[b], axes=1))
            worst = max(worst, np.linalg.eigvalsh(T @ N @ T)[-1] / largest[b])
    return worst


def test_the_linearised_congruence_bound_holds_and_its_remainder_is_needed(monkeypatch):
    """lambda_max(T N T) <= the bound at 400 sampled poses of each H-840 corner box (a 16th and an
    eighth of the ranges); with the remainder E dropped (the bound 1) sampled poses pass it."""
    design, physics, half = CASES["h840"]
    lows, highs = _corner_boxes(np.asarray(half, dtype=float), [1 / 16, 1 / 8])
    assert _congruence_excess(design, physics, lows, highs) <= 1.0
    monkeypatch.setattr(physics_float, "spectral_norm_upper_many", lambda R: np.zeros(R.shape[0]))
    assert _congruence_excess(design, physics, lows, highs) > 1.0
