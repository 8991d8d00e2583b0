"""Per-axis travel, a pivot, the actuator (physics.actuator) and its catalogue (actuators).

Expected poses come from scipy's rotations (R = Rz(yaw) Ry(pitch) Rx(roll) is scipy's extrinsic
"xyz"), not from model/workspace.py; the catalogue's choice from a loop over single-actuator
configs, each parsed and run on its own."""

import copy
import json

import numpy as np
import pytest
from cli_driver import cli_many
from scipy.spatial.transform import Rotation

from stewart_opt.certify.branch_and_bound import workspace_roots
from stewart_opt.model.workspace import Workspace, about_pivot, sample_offsets, verify_offsets
from stewart_opt.model.workspace_indices import evaluate_over_poses
from stewart_opt.study.analysis.summary import summarise
from stewart_opt.study.config.run_config import parse_config
from stewart_opt.study.errors import ConfigError
from stewart_opt.study.execution.catalogue import run_catalogue
from stewart_opt.study.execution.multistart import run

PIVOT = (10.0, -20.0, 50.0)
TRAVEL = {"x": [-50, 50], "z": [-20, 30], "roll": [-15, 15], "yaw": [-30, 20]}
#: the documented points of a segment among the samples and on the verify grid
SAMPLES_PER_SEGMENT, VERIFY_PER_SEGMENT = 5, 101
DESIGN = [150.0, 40.0, 150.0, 50.0, 120.0]


def _centre_offsets(rows_deg: np.ndarray, pivot) -> np.ndarray:
    """Offsets of the platform centre for rotations about `pivot` (platform frame): the pivot's
    point, centre + R p, must stay where the translation alone puts it, t + p."""
    rows = np.array(rows_deg, dtype=float)
    rotations = Rotation.from_euler("xyz", rows[:, 3:], degrees=True)
    rows[:, :3] = rows[:, :3] + np.asarray(pivot) - rotations.apply(pivot)
    return rows


def _segment_rows(points: int) -> np.ndarray:
    columns = {"x": 0, "y": 1, "z": 2, "roll": 3, "pitch": 4, "yaw": 5}
    rows = [np.zeros(6)]
    for axis, (low, high) in TRAVEL.items():
        for value in np.linspace(low, high, points):
            row = np.zeros(6)
            row[columns[axis]] = value
            rows.append(row)
    return np.unique(np.array(rows), axis=0)


def _sorted(rows: np.ndarray) -> np.ndarray:
    return rows[np.lexsort(np.round(rows, 9).T[::-1])]


def test_a_point_at_the_pivot_stays_put_under_a_pure_rotation():
    angles = np.array([[15.0, 0, 0], [0, -10.0, 0], [0, 0, 30.0], [5.0, -7.0, 12.0]])
    offsets = about_pivot(np.hstack([np.zeros((4, 3)), angles]), PIVOT, degrees=True)
    # the pivot's place in the base frame relative to the neutral centre: centre offset + R p
    moved = offsets[:, :3] + Rotation.from_euler("xyz", angles, degrees=True).apply(PIVOT)
    np.testing.assert_allclose(moved, np.tile(PIVOT, (4, 1)), atol=1e-12)
    # and the centre did move (the pivot is not the centre)
    assert np.all(np.linalg.norm(offsets[:, :3], axis=1) > 1.0)


def test_travel_and_pivot_are_the_same_poses_as_task_poses():
    workspace = Workspace(travel=TRAVEL, pivot=PIVOT, verify_grid=3)
    expected = _centre_offsets(_segment_rows(SAMPLES_PER_SEGMENT), PIVOT)
    samples = sample_offsets(workspace, degrees=True)
    np.testing.assert_allclose(_sorted(samples), _sorted(expected), atol=1e-9)
    task = Workspace(samples={"poses": [list(row) for row in expected]})
    along, posed = (
        evaluate_over_poses(DESIGN, offsets_deg=w.sample_offsets(), clearance=False) for w in (workspace, task)
    )
    assert along.worst_cond_M == pytest.approx(posed.worst_cond_M, rel=1e-12)
    assert np.allclose(np.sort(along.leg_lengths.ravel()), np.sort(posed.leg_lengths.ravel()), rtol=1e-12)
    # the verify grid checks each segment densely, on poses the samples never hold
    dense = _centre_offsets(_segment_rows(VERIFY_PER_SEGMENT), PIVOT)
    verify = verify_offsets(workspace, degrees=True)
    np.testing.assert_allclose(_sorted(verify), _sorted(dense), atol=1e-9)
    unseen = [row for row in verify if not np.any(np.all(np.isclose(samples, row, atol=1e-9), axis=1))]
    assert len(unseen) == len(dense) - len(expected)


def test_the_box_turns_about_the_pivot_too():
    box = Workspace(rotation_deg={"roll": (-10, 10), "pitch": (-5, 5)}, pivot=PIVOT)
    corners = np.array([[0, 0, 0, r, p, 0] for r in (-10, 10) for p in (-5, 5)], dtype=float)
    expected = _centre_offsets(np.vstack([np.zeros(6), corners]), PIVOT)
    np.testing.assert_allclose(_sorted(box.sample_offsets()), _sorted(expected), atol=1e-9)


def test_certification_covers_each_travel_segment_as_a_box_of_one_axis():
    roots, covers = workspace_roots(Workspace(travel=TRAVEL))
    assert "4 travel segments" in covers and "box" not in covers  # no ranges: no box
    assert len(roots) == 4
    for (low, high), (axis, (a, b)) in zip(roots, TRAVEL.items()):
        column = ["x", "y", "z", "roll", "pitch", "yaw"].index(axis)
        scale = 1.0 if column < 3 else np.pi / 180
        expected_low, expected_high = np.zeros(6), np.zeros(6)
        expected_low[column], expected_high[column] = a * scale, b * scale
        np.testing.assert_allclose(low, expected_low)
        np.testing.assert_allclose(high, expected_high)
    with pytest.raises(ValueError, match="pivot"):
        workspace_roots(Workspace(travel=TRAVEL, pivot=PIVOT))


def _document(**extra) -> dict:
    """A small hexapod in millimetres over a per-axis travel (rotations about a pivot)."""
    document = {
        "name": "catalogue_test",
        "variables": {
            "a1": {"lower": 20, "upper": 400},
            "a2": {"lower": 20, "upper": 400},
            "b1": {"lower": 20, "upper": 400},
            "b2": {"lower": 20, "upper": 400},
            "zp": {"lower": 50, "upper": 300},
        },
        "gauge": {"platform_radius": 100},
        "physics": {
            "unit_m": 0.001,
            "payload": {"mass_kg": 30, "com": [0, 0, 50], "inertia_kgm2": [0.1, 0.1, 0.15]},
        },
        "workspace": {
            "travel": {"x": [-50, 50], "z": [-25, 25], "roll": [-15, 15], "yaw": [-30, 30]},
            "pivot": [0, 0, 50],
            "verify": {"grid": 3},
        },
        "constraints": {"joint_angle_deg": {"base": 60, "platform": 60}, "base_radius": {"max": 175}},
        "costs": ["worst_condition_number"],
        "initial_guesses": [
            {"name": "wide_base", "a1": 150, "a2": 40, "b1": 150, "b2": 50, "zp": 120},
            {"name": "compact", "a1": 140, "a2": 60, "b1": 140, "b2": 60, "zp": 100},
        ],
        "ipopt": {"tol": 1e-8, "max_iter": 300},
    }
    return document | extra


CATALOGUE = [
    {"name": "tiny", "length_m": [0.05, 0.06], "force_N": 250, "stiffness_N_per_m": 1e7},
    {"name": "short", "length_m": [0.10, 0.16], "force_N": 250, "stiffness_N_per_m": 1e7},
    {"name": "weak", "length_m": [0.17, 0.27], "force_N": 52, "stiffness_N_per_m": 1e7},
    {"name": "medium", "length_m": [0.13, 0.21], "force_N": 250, "stiffness_N_per_m": 1e7},
    {"name": "long", "length_m": [0.17, 0.27], "force_N": 400, "stiffness_N_per_m": 2e7},
]


def test_the_catalogue_chooses_what_a_loop_over_its_actuators_chooses(tmp_path):
    config = parse_config(_document(actuators=CATALOGUE), "catalogue.yaml")
    outcome = run_catalogue(config, tmp_path, progress=False, workers=1)
    best_name, best_value, values = None, None, {}
    for block in CATALOGUE:
        document = _document()
        document["physics"] = dict(document["physics"], actuator=block)
        single = parse_config(document, "single.yaml")
        assert single.constraints.leg_length == pytest.approx([v / 0.001 for v in block["length_m"]], rel=1e-12)
        (summary,) = summarise(run(single, progress=False, workers=1).records, ["worst_condition_number"])
        values[block["name"]] = None if summary.best is None else summary.verified
        if summary.best is not None and (best_value is None or summary.verified < best_value):
            best_name, best_value = block["name"], summary.verified
    assert values["tiny"] is None and values["weak"] is None and best_name is not None
    assert outcome.best == best_name
    assert {row.actuator: row.value for row in outcome.rows} == pytest.approx(values)
    table = json.loads((tmp_path / "catalogue.json").read_text())
    assert table["best"] == best_name and [a["actuator"] for a in table["actuators"]] == [b["name"] for b in CATALOGUE]
    assert all((tmp_path / block["name"] / "results.json").is_file() for block in CATALOGUE)
    failures = {row.actuator: row.failure for row in outcome.rows if not row.feasible}
    assert set(failures) == {"tiny", "weak"}
    assert failures["tiny"].startswith("the actuator's leg lengths [0.05, 0.06] m cannot hold")
    assert failures["weak"].startswith("the actuator's force 52 N cannot hold")


def test_the_actuator_sets_the_force_limit_and_the_stiffness_unless_given():
    document = _document()
    document["physics"]["actuator"] = {"length_m": [0.1, 0.2], "force_N": 300, "stiffness_N_per_m": 2e7}
    config = parse_config(document, "a.yaml")
    assert config.physics_limits.leg_force_max_N == 300 and config.physics.leg_stiffness_N_per_m == 2e7
    assert config.to_dict()["physics"]["actuator"]["length_m"] == [0.1, 0.2]
    explicit = copy.deepcopy(document)
    explicit["constraints"]["leg_force_N"] = {"max": 280}
    explicit["constraints"]["leg_length"] = {"min": 120, "max": 250}
    config = parse_config(explicit, "a.yaml")
    assert config.physics_limits.leg_force_max_N == 280  # an explicit limit wins
    assert config.constraints.leg_length == (120, 200)  # both length limits hold
    clash = copy.deepcopy(document)
    clash["physics"]["leg_stiffness_N_per_m"] = 1e7
    with pytest.raises(ConfigError, match="physics.leg_stiffness_N_per_m"):
        parse_config(clash, "a.yaml")


BAD_INPUT = [
    ("workspace.travel.x", lambda d: d["workspace"]["travel"].update(x=[10, 50])),
    ("workspace.pivot", lambda d: d["workspace"].update(pivot=[0, 50])),
    ("physics.actuator.length_m", lambda d: d["physics"].update(actuator={"length_m": [0.2, 0.1]})),
    ("actuators[1].name", lambda d: d.update(actuators=[CATALOGUE[1], dict(CATALOGUE[2], name="short")])),
]


def test_bad_travel_pivot_actuator_and_catalogue_are_one_line_naming_the_key(tmp_path):
    commands = []
    for index, (_, spoil) in enumerate(BAD_INPUT):
        document = _document()
        spoil(document)
        path = tmp_path / f"bad{index}.yaml"
        path.write_text(json.dumps(document))  # JSON is YAML
        commands.append(["run", str(path), "--out", str(tmp_path / f"out{index}"), "--quiet"])
    for (key, _), (status, out, err) in zip(BAD_INPUT, cli_many(commands)):
        assert status == 2, (key, out, err)
        assert len(err.strip().splitlines()) == 1 and f"{key}:" in err, err
    assert not any((tmp_path / f"out{index}").exists() for index in range(len(BAD_INPUT)))


def test_commands_that_take_one_run_refuse_a_catalogue_in_one_line(tmp_path):
    """Only `run` designs a catalogue; every other command reading the config says so instead of
    quietly taking its first actuator."""
    path = tmp_path / "catalogue.yaml"
    path.write_text(json.dumps(_document(actuators=CATALOGUE)))
    design = "a1=150,a2=40,b1=150,b2=50,zp=120"
    commands = {
        "evaluate": ["evaluate", "--design", design, "--workspace", str(path)],
        "compare": ["compare", str(path), "--out", str(tmp_path / "compare")],
        "bench": ["bench", "--workspace", str(path)],
        "datasheet": ["datasheet", "--design", design, "--config", str(path)],
        "reproduce --datasheet": ["reproduce", "--datasheet", str(path), "--out", str(tmp_path / "docs")],
    }
    for command, (status, out, err) in zip(commands, cli_many(list(commands.values()))):
        assert status == 2, (command, out, err)
        assert len(err.strip().splitlines()) == 1 and f"actuators: {command} takes one actuator" in err, err
