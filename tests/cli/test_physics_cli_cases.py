"""Physics inputs as a user gives them to `evaluate`, `run` and `sweep`: values beyond the admitted
ranges refused with one line (exit 2), the Fig. 4 (b) design's singular yaw a result (exit 0, or 7
under --certify), a payload six legs cannot hold named as such."""

import json
import math

import pytest
import yaml
from cli_driver import cli_many

FIG4B = "a1=2,a2=0.7321,b1=1.7321,b2=0,zp=1"
NEAR_SINGULAR_YAW = 89.99999940395357
PHYSICS = {
    "unit_m": 0.1,
    "payload": {"mass_kg": 40, "com": [0, 0, 0.3], "inertia_kgm2": [0.4, 0.4, 0.6]},
    "wrenches": [[0, 60, -100, 2, 0, 0]],
    "leg_stiffness_N_per_m": 2.0e7,
}
#: (a change of the physics block, the key the error names) for each input the probe met.
OUT_OF_RANGE = [
    ({"inertia_kgm2": [1e-20, 1e-20, 1e-20]}, "physics.payload.inertia_kgm2"),
    ({"inertia_kgm2": [1e-300, 1e-300, 1e-300]}, "physics.payload.inertia_kgm2"),
    ({"inertia_kgm2": [5e-324, 5e-324, 5e-324]}, "physics.payload.inertia_kgm2"),
    ({"com": [0, 0, 1e8]}, "physics.payload.com[2]"),
    ({"com": [1e11, 0, 0]}, "physics.payload.com[0]"),
    ({"mass_kg": 1e-20, "inertia_kgm2": [1e-16, 1e-16, 1e-16], "com": [0, 0, 1e4]}, "physics.payload.mass_kg"),
    ({"unit_m": 1e9}, "physics.unit_m"),
    ({"unit_m": 1e6}, "physics.unit_m"),
    ({"unit_m": 1e-12}, "physics.unit_m"),
]


def _physics(change: dict) -> dict:
    block = json.loads(json.dumps(PHYSICS))
    for key, value in change.items():
        (block if key == "unit_m" else block["payload"])[key] = value
    return block


def _write(path, document: dict):
    path.write_text(yaml.safe_dump(document))
    return str(path)


def _run_config(physics: dict, **extra) -> dict:
    return {
        "name": "physics_case",
        "variables": {"a1": {"value": 2}, "a2": {"value": 0.7321}, "b1": {"value": 1.7321}, "b2": {"value": 0}}
        | {"zp": {"lower": 0.9, "upper": 1.1}},
        "physics": physics,
        "workspace": {"rotation_deg": {"yaw": [80, 95]}, "samples": "corners", "verify": {"grid": 3}},
        "costs": ["worst_condition_number"],
        "initial_guesses": [{"name": "fig4b", "a1": 2, "a2": 0.7321, "b1": 1.7321, "b2": 0, "zp": 1}],
    } | extra


def _one_line(result, code: int, *words):
    status, out, err = result
    assert status == code, err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err and "internal error" not in err, err
    for word in words:
        assert word in err, err


@pytest.mark.parametrize("change, key", OUT_OF_RANGE)
def test_out_of_range_physics_is_refused_by_evaluate_run_and_sweep(tmp_path, change, key):
    physics = _physics(change)
    config = _write(tmp_path / "physics.yaml", {"physics": physics})
    run = _write(tmp_path / "run.yaml", _run_config(physics))
    sweep = _write(
        tmp_path / "sweep.yaml",
        {"base": _run_config(physics), "grid": {"variables.zp.upper": [1.05, 1.1]}},
    )
    results = cli_many(
        [
            ["evaluate", "--design", FIG4B, "--config", config],
            ["run", run, "--out", str(tmp_path / "run_out")],
            ["sweep", sweep, "--out", str(tmp_path / "sweep_out")],
        ]
    )
    for result in results:
        _one_line(result, 2, f"{key}: expected ", " in [")


def test_the_singular_yaw_is_a_result_at_evaluate(tmp_path):
    config = _write(tmp_path / "physics.yaml", {"physics": PHYSICS})
    near, exact, as_json = cli_many(
        [
            ["evaluate", "--design", FIG4B, "--offset", f"yaw={NEAR_SINGULAR_YAW!r}", "--config", config],
            ["evaluate", "--design", FIG4B, "--offset", "yaw=90", "--config", config],
            ["evaluate", "--design", FIG4B, "--offset", "yaw=90", "--config", config, "--json"],
        ]
    )
    for status, _, err in (near, exact, as_json):
        assert status == 0 and err == "", err  # no RuntimeWarning either
    assert "singular pose" not in near[1] and "inf" not in near[1].split("leg forces")[1]
    assert "singular pose: J_SI is singular" in exact[1]
    assert "natural frequencies (Hz)  0 " in exact[1]
    record = json.loads(as_json[1])
    assert record["physics_singular"] is True
    assert record["leg_forces_N"] == [[None] * 6] * 2
    # every null is named, as docs/cli.md says
    assert all(record["non_finite"][f"leg_forces_N[{c}][{i}]"] == "inf" for c in range(2) for i in range(6))
    assert record["natural_frequencies_hz"][0] == 0 and record["translational_stiffness_N_per_m"][2] == 0


def test_the_singular_yaw_as_a_task_pose_under_workspace(tmp_path):
    poses = [[0, 0, 0, 0, 0, NEAR_SINGULAR_YAW], [0, 0, 0, 0, 0, 90], [0, 0, 0, 0, 0, 80]]
    workspace = _write(tmp_path / "task.yaml", {"physics": PHYSICS, "workspace": {"samples": {"poses": poses}}})
    text, as_json = cli_many(
        [
            ["evaluate", "--design", FIG4B, "--workspace", workspace],
            ["evaluate", "--design", FIG4B, "--workspace", workspace, "--json"],
        ]
    )
    assert text[0] == 0 and text[2] == "", text[2]
    assert "singular poses      1 of" in text[1] and "max |leg force|     inf (a singular pose)" in text[1]
    assert as_json[0] == 0 and as_json[2] == ""
    record = json.loads(as_json[1])
    assert record["physics"]["singular_poses"] == 1 and record["physics"]["lowest_first_frequency"]["value_hz"] == 0
    assert record["non_finite"]["physics.worst_leg_force.value_N"] == "inf"


def test_the_fig4b_yaw_box_with_physics_is_not_certified_and_a_run_keeps_its_record(tmp_path):
    workspace = _write(
        tmp_path / "box.yaml",
        {"physics": PHYSICS, "workspace": {"rotation_deg": {"yaw": [80, 95]}, "verify": {"grid": 3}}},
    )
    run = _write(tmp_path / "run.yaml", _run_config(PHYSICS, certify={"gap": 0.01, "max_boxes": 2000}))
    sampled, certified, as_json, ran = cli_many(
        [
            ["evaluate", "--design", FIG4B, "--workspace", workspace],
            ["evaluate", "--design", FIG4B, "--workspace", workspace, "--certify"],
            ["evaluate", "--design", FIG4B, "--workspace", workspace, "--certify", "--json"],
            ["run", run, "--out", str(tmp_path / "out")],
        ]
    )
    assert sampled[0] == 0 and sampled[2] == "", sampled[2]
    assert certified[0] == 7 and "internal error" not in certified[2], certified[2]
    assert as_json[0] == 7, as_json[2]
    bounds = json.loads(as_json[1])["certified"]
    assert bounds["physics_certification"]["status"] == "singular"
    assert bounds.get("leg_force_N", {}).get("upper") is None
    assert ran[0] in (0, 1) and "internal error" not in ran[2], ran[2]
    records = [json.loads(line) for line in (tmp_path / "out" / "runs.jsonl").read_text().splitlines()]
    assert len(records) == 1 and records[0]["certified"]["physics_certification"]["status"] == "singular"


def test_a_payload_the_legs_cannot_hold_says_so(tmp_path):
    heavy = _physics({"mass_kg": 400})
    document = _run_config(heavy, constraints={"leg_force_N": {"max": 180}})
    run = _write(tmp_path / "run.yaml", document)
    workspace = _write(tmp_path / "ws.yaml", {k: document[k] for k in ("physics", "workspace", "constraints")})
    results = cli_many(
        [
            ["run", run, "--out", str(tmp_path / "out")],
            ["evaluate", "--design", FIG4B, "--workspace", workspace],
        ]
    )
    # |(0, 60, -100 - 400 g)| = 4024.45 N against 6 x 180 N
    weight = math.hypot(60, 100 + 400 * 9.81)
    for result in results:
        _one_line(result, 2, "constraints.leg_force_N.max: the payload cannot be held", f"{weight:.6g} N")
    assert not (tmp_path / "out" / "runs.jsonl").exists()


def test_a_3x2_inertia_is_named_in_plain_words(tmp_path):
    physics = _physics({"inertia_kgm2": [[0.4, 0], [0, 0.4], [0, 0]]})
    config = _write(tmp_path / "physics.yaml", {"physics": physics})
    (result,) = cli_many([["evaluate", "--design", FIG4B, "--config", config]])
    _one_line(result, 2, "physics.payload.inertia_kgm2[0]: expected a row of 3 numbers")
    assert "expected expected" not in result[2]
