"""Proven bounds of the physical indices over pose boxes (certify/physics_bound.py) against dense sampling.

The reference is the independent numpy model (tests/reference.physics_reference: equilibrium with
the complex-step Jacobian, eig(M_rb^-1 K)) at the box vertices and random poses. A force bound
below the largest sampled |f_i|, or a frequency bound above the least sampled first frequency,
would be a bug; so is a mutation (the box margins dropped) that still passes.
"""

import itertools
import json
import math

import numpy as np
import pytest
import reference
import yaml

from stewart_opt.certify import physics_float
from stewart_opt.certify.physics_bound import certify_physics_box
from stewart_opt.cli import main
from stewart_opt.model.physics import Physics
from stewart_opt.study.config.run_config import parse_config
from stewart_opt.study.records.certification import certify_record

DEG = math.pi / 180
DEMO = Physics(
    unit_m=0.1,
    mass_kg=40.0,
    com=(0.0, 0.0, 0.3),
    inertia_kgm2=((0.4, 0, 0), (0, 0.4, 0), (0, 0, 0.6)),
    wrenches=((0, 60, -100, 2, 0, 0),),
    leg_stiffness_N_per_m=2e7,
)
TILTED = Physics(
    unit_m=0.25,
    gravity_m_s2=9.81,
    mass_kg=12.0,
    com=(0.1, -0.05, 0.4),
    inertia_kgm2=((0.3, 0.02, -0.01), (0.02, 0.25, 0.03), (-0.01, 0.03, 0.4)),
    wrenches=((20, 0, 0, 0, 0, 3), (0, -15, 40, 1, -2, 0)),
    leg_stiffness_N_per_m=5e6,
)
CASES = [
    ([2.6457, 0.2, 1.6234, 0.2, 1.2238], DEMO, [-0.02, 0, -0.02, -2 * DEG, 0, 0], [0.02, 0, 0.02, 2 * DEG, 0, 0]),
    ([2.2, 0.4, 1.5, 0.3, 1.3], TILTED, [0, -0.05, 0, 0, 0, -4 * DEG], [0, 0.05, 0, 0, 4 * DEG, 4 * DEG]),
]
GAP = 0.04
#: the physics block and the small box of the run-record and CLI tests
PHYSICS = reference.PHYSICS_BLOCK
WORKSPACE = {
    "translation": {"x": [-0.02, 0.02], "z": [-0.02, 0.02]},
    "rotation_deg": {"roll": [-2, 2]},
    "samples": "corners",
    "verify": {"grid": 3},
}


def _reference(design, physics, offset):
    """(largest |f_i| over the load cases, first natural frequency) at an offset by the reference model."""
    base, platform = reference.joints(design)
    pose = np.asarray(offset) + [0, 0, design[4], 0, 0, 0]
    forces, _, _, frequencies = reference.physics_of(base, platform, pose, physics)
    return float(np.max(np.abs(forces))), float(frequencies[0])


def _dense(design, physics, low, high, count=400):
    low, high = np.array(low), np.array(high)
    vertices = np.array(list(itertools.product(*[sorted({a, b}) for a, b in zip(low, high)])))
    offsets = np.vstack([vertices, np.random.default_rng(11).uniform(low, high, size=(count, 6))])
    values = np.array([_reference(design, physics, offset) for offset in offsets])
    return {"force": values[:, 0].max(), "frequency": values[:, 1].min()}


@pytest.fixture(scope="module")
def dense():
    return [_dense(*case) for case in CASES]


@pytest.fixture(scope="module")
def certified():
    return [certify_physics_box(d, physics, low, high, gap=GAP, max_boxes=800) for d, physics, low, high in CASES]


@pytest.mark.parametrize("case", range(len(CASES)))
def test_bounds_contain_the_sampled_extremes(certified, dense, case):
    result, sampled = certified[case], dense[case]
    assert result.leg_force_upper_N >= sampled["force"] * (1 - 1e-12)
    assert result.frequency_lower_hz <= sampled["frequency"] * (1 + 1e-12)
    # the found extremes are attained values, so the samples cannot beat them by more than the gap
    assert result.leg_force_found_N <= result.leg_force_upper_N
    assert result.frequency_found_hz >= result.frequency_lower_hz


@pytest.mark.parametrize("case", range(len(CASES)))
def test_bounds_reach_the_gap_and_are_not_trivial(certified, dense, case):
    result, sampled = certified[case], dense[case]
    assert result.status == "certified", result.message
    assert result.leg_force_upper_N <= sampled["force"] * (1 + GAP) + 1e-9
    assert result.frequency_lower_hz >= sampled["frequency"] * (1 - GAP) - 1e-9


def test_mutation_box_margins_dropped_is_caught(dense, monkeypatch):
    """Bounding each box by its centre's values alone (every margin dropped) must fall short of the samples."""
    original = physics_float.FloatPhysicsModel.over_many

    def centre_only(self, lows, highs, frequency_target=None):
        centres = 0.5 * (np.asarray(lows) + np.asarray(highs))
        force, frequency, _, _ = original(self, centres, centres, frequency_target)
        return force, frequency, centres, np.where(np.asarray(highs) > np.asarray(lows), 1.0, 0.0)

    monkeypatch.setattr(physics_float.FloatPhysicsModel, "over_many", centre_only)
    design, physics, low, high = CASES[0]
    result = certify_physics_box(design, physics, low, high, gap=GAP, max_boxes=200)
    sampled = dense[0]
    assert result.leg_force_upper_N < sampled["force"] * (1 - 1e-6) or result.frequency_lower_hz > sampled[
        "frequency"
    ] * (1 + 1e-6)


def _config(force_max, frequency_min):
    design_box = {name: {"lower": 0.2, "upper": 4.0} for name in ("a1", "a2", "b1", "b2", "zp")}
    return parse_config(
        {
            "name": "physics_certify",
            "variables": design_box,
            "physics": PHYSICS,
            "workspace": WORKSPACE,
            "constraints": {"leg_force_N": {"max": force_max}, "natural_frequency_hz": {"min": frequency_min}},
            "costs": ["worst_condition_number"],
            "initial_guesses": [{"name": "s", "a1": 2.0, "a2": 0.5, "b1": 1.5, "b2": 0.5, "zp": 1.2}],
            "certify": {"gap": GAP, "max_boxes": 800},
        }
    )


def test_run_record_proves_loose_limits_and_refuses_violated_ones(dense):
    design = dict(zip(("a1", "a2", "b1", "b2", "zp"), CASES[0][0]))
    sampled = dense[0]
    loose = certify_record(_config(sampled["force"] * 1.1, sampled["frequency"] * 0.9), design)
    certified = loose["certified"]
    assert certified["leg_force_N"]["upper"] >= sampled["force"] * (1 - 1e-12)
    assert certified["natural_frequency_hz"]["lower"] <= sampled["frequency"] * (1 + 1e-12)
    assert loose["certified_feasible"] is True
    assert loose["certified_constraint_excess"]["leg_force_N"] <= 0
    # a force limit below a sampled force cannot be proven
    tight = certify_record(_config(sampled["force"] * 0.99, sampled["frequency"] * 0.9), design)
    assert tight["certified_feasible"] is False
    assert tight["certified_constraint_excess"]["leg_force_N"] > 0


def test_evaluate_certify_json_has_the_physical_bounds(tmp_path, capsys, dense):
    path = tmp_path / "workspace.yaml"
    document = {
        "physics": PHYSICS,
        "workspace": WORKSPACE,
    }
    path.write_text(yaml.safe_dump(document))
    design = ",".join(f"{n}={v}" for n, v in zip(("a1", "a2", "b1", "b2", "zp"), CASES[0][0]))
    code = main(["evaluate", "--design", design, "--workspace", str(path), "--certify", "--gap", "0.02", "--json"])
    out, err = capsys.readouterr()
    assert code == 0, err
    certified = json.loads(out)["certified"]
    assert certified["leg_force_N"]["upper"] >= dense[0]["force"] * (1 - 1e-12)
    assert certified["natural_frequency_hz"]["lower"] <= dense[0]["frequency"] * (1 + 1e-12)
    assert certified["physics_certification"]["status"] in ("certified", "budget")
