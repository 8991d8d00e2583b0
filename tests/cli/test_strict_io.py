"""Strict JSON out of `evaluate --json`, bounded and unambiguous numbers in, tampered results.json
files refused or skipped by every reader, and no terminal control codes in start names; all
through the CLI in subprocesses (no input may end in exit 70)."""

import json

import numpy as np
import pytest
import yaml
from cli_driver import cli, cli_many

FIG4A = "a1=3.464,a2=0,b1=1.732,b2=0,zp=1.732"
DESIGN = dict(zip(("a1", "a2", "b1", "b2", "zp"), (3.464, 0.0, 1.732, 0.0, 1.732)))


def _strict(text):
    def refuse(constant):
        raise ValueError(f"not JSON: {constant}")

    return json.loads(text, parse_constant=refuse)


def _one_line(done, status=2):
    code, _, err = done
    assert code == status, (code, err)
    assert len(err.strip().splitlines()) == 1, err
    return err


REFUSED = {
    "huge_design": (["--design", "a1=1e300,a2=0,b1=1,b2=0,zp=1"], "'a1' must be within"),  # was NaN legs, exit 0
    "huge_pose": (["--design", "a1=2,a2=0,b1=1,b2=0,zp=1", "--pose", "x=1e300"], "'x' must be within"),  # Infinity
    "huge_angle": (["--design", "a1=2,a2=0,b1=1,b2=0,zp=1", "--pose", "roll=1e6"], "'roll' must be within +-360"),
    "pose_twice": (["--design", "a1=2,a2=0,b1=1,b2=0,zp=1", "--pose", "x=0.1,x=0.2"], "'x' is given twice"),
    "pose_underscore": (["--design", "a1=2,a2=0,b1=1,b2=0,zp=1", "--pose", "z=1_7"], "must be a decimal"),  # was 17
    "design_twice": (["--design", "a1=2,a1=3,a2=0,b1=1,b2=0,zp=1"], "'a1' is given twice"),
    "underscore": (["--design", "a1=2,a2=0,b1=1,b2=0,zp=1_0"], "must be a decimal number"),
    "huge_length": (["--design", "a1=2,a2=0,b1=1,b2=0,zp=1", "--length", "1e300"], "--length"),
}


def test_evaluate_refuses_numbers_it_cannot_take_as_written():
    names = sorted(REFUSED)
    for name, done in zip(names, cli_many([["evaluate", *REFUSED[name][0], "--json"] for name in names])):
        assert REFUSED[name][1] in _one_line(done), name


def test_evaluate_json_is_strict_with_a_reason_for_each_null(tmp_path):
    # a platform folded into the base plane with coincident joints: singular, zero legs
    angles = np.radians([0, 60, 120, 180, 240, 300])
    joints = [[float(2 * np.cos(a)), float(2 * np.sin(a))] for a in angles]
    architecture = tmp_path / "folded.yaml"
    architecture.write_text(yaml.safe_dump({"base": joints, "platform": joints}))
    commands = [
        ["evaluate", "--architecture", str(architecture), "--pose", "z=0", "--json"],
        ["evaluate", "--design", "a1=0,a2=0,b1=0,b2=0,zp=1", "--json"],
    ]
    for code, out, err in cli_many(commands):
        assert code == 0, err
        record = _strict(out)
        assert record["singular"] is True
        assert set(record.get("non_finite", {})) <= {k for k, v in record.items() if v is None} | {
            f"{k}[{i}]" for k, v in record.items() if isinstance(v, list) for i, x in enumerate(v) if x is None
        }


def test_strict_json_writes_null_and_says_where():
    from stewart_opt.cli.evaluate import strict_json

    text = strict_json({"legs": [1.0, float("nan")], "worst": {"cond": float("inf")}, "n": 3})
    assert _strict(text) == {
        "legs": [1.0, None],
        "worst": {"cond": None},
        "n": 3,
        "non_finite": {"legs[1]": "nan", "worst.cond": "inf"},
    }


def _record(**changes):
    record = {
        "cost": "condition_number",
        "start": "fig4a",
        "status": "Solve_Succeeded",
        "success": True,
        "objective": 1.5,
        "design": DESIGN,
    }
    record.update(changes)
    return {key: value for key, value in record.items() if value is not ...}


def _results(tmp_path, payload, name="run"):
    directory = tmp_path / name
    directory.mkdir()
    text = payload if isinstance(payload, str) else json.dumps(payload)
    (directory / "results.json").write_text(text)
    return directory


TAMPERED = {
    "config_list": {"config": [1, 2], "runs": [_record()]},
    "costs_number": {"config": {"costs": 5}, "runs": [_record()]},
    "missing_cost": {"config": {}, "runs": [_record(cost=...)]},
    "runs_not_dicts": {"config": {}, "runs": [5, "x", [1]]},
    "objective_text": {"config": {}, "runs": [_record(objective="1.0")]},
    "success_text": {"config": {}, "runs": [_record(success="yes")]},
    "leg_range_number": {"config": {}, "runs": [_record(cost="worst_condition_number", workspace={"leg_range": 5})]},
    "unknown_cost": {"config": {}, "runs": [_record(cost="nonsense")]},
    "control_codes": {"config": {}, "runs": [_record(start="\x1b[2J\x1b]0;owned\x07")]},
    "deep": "[" * 100_000 + "]" * 100_000,
    "costs_unknown": {"config": {"costs": ["nonsense"]}, "runs": [_record()]},
    "design_huge": {"config": {}, "runs": [_record(design=dict(DESIGN, a1=1e300))]},
}


def test_tampered_results_are_a_one_line_error_not_a_crash(tmp_path):
    pytest.importorskip("plotly")
    commands, outputs = [], []
    for case in sorted(TAMPERED):
        directory = _results(tmp_path, TAMPERED[case], name=case)
        outputs += [tmp_path / f"{case}.html", tmp_path / f"{case}.xml"]
        commands.append(["view", str(directory), "--out", str(outputs[-2])])
        commands.append(["export", "--from", str(directory), "--mjcf", str(outputs[-1])])
    for command, done, out in zip(commands, cli_many(commands), outputs):
        code, _, err = done
        *notes, message = err.strip().splitlines()
        assert code == 2 and message.startswith("error: "), (command, err)
        assert all(note.endswith("invalid records") for note in notes), err  # "skipped N invalid records"
        assert "internal error" not in message and "\x1b" not in done[1] + done[2], (command, message)
        assert not out.exists()


def test_a_tampered_record_is_skipped_and_the_rest_is_used(tmp_path):
    pytest.importorskip("pandas")
    from stewart_opt.interop.tables import load_results

    runs = [_record(), _record(start="b", success="yes", objective=9.0), _record(start="c", objective="1.0")]
    directory = _results(tmp_path, {"config": {"costs": ["condition_number"]}, "runs": runs})
    frame = load_results(directory)
    assert list(frame["start"]) == ["fig4a"] and frame["success"].dtype == bool
    assert frame["objective"].dtype == float
    code, _, err = cli("export", "--from", str(directory), "--mjcf", str(tmp_path / "m.xml"))
    assert code == 0 and "skipped 2 invalid records" in err


def test_start_names_with_control_codes_are_refused(tmp_path):
    config = tmp_path / "c.yaml"
    config.write_text(
        yaml.safe_dump(
            {"name": "c", "costs": ["condition_number"], "initial_guesses": [{"name": "a\x1b[31mred", **DESIGN}]}
        )
    )
    message = _one_line(cli("run", str(config), "--out", str(tmp_path / "out"), "--quiet"))
    assert "initial_guesses[0].name" in message and "control codes" in message and "\x1b" not in message
    assert not (tmp_path / "out" / "runs.jsonl").exists()
