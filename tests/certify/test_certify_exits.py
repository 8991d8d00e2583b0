"""`evaluate --certify` and a run's certification through the CLI (a new interpreter each): exit
statuses as docs/cli.md lists them, a zero-length leg as a result, and the first SIGINT or
SIGTERM ending a certification within a second with what it proved kept."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import reference
import yaml

ROOT = Path(__file__).resolve().parents[2]
FIG4B = "a1=2,a2=0.7321,b1=1.7321,b2=0,zp=1"
OPTIMUM = "a1=3.1701,a2=0.2,b1=1.6234,b2=0.2,zp=2.0016"
#: A six-axis box whose 1e-6 gap takes minutes: time to send a signal mid-certification.
LONG_BOX = {
    "translation": {"x": [-0.2, 0.2], "y": [-0.2, 0.2], "z": [-0.2, 0.2]},
    "rotation_deg": {"roll": [-10, 10], "pitch": [-10, 10], "yaw": [-10, 10]},
    "verify": {"grid": 2},
}


def _command(arguments) -> list[str]:
    return [sys.executable, "-m", "stewart_opt.cli", *arguments]


def _env() -> dict:
    return dict(os.environ, PYTHONDONTWRITEBYTECODE="1")


def _cli(arguments, cwd, timeout=180) -> tuple[int, str, str]:
    done = subprocess.run(_command(arguments), capture_output=True, text=True, timeout=timeout, cwd=cwd, env=_env())
    return done.returncode, done.stdout, done.stderr


def _file(tmp_path, name, content) -> str:
    path = tmp_path / name
    path.write_text(yaml.safe_dump(content))
    return str(path)


def test_a_leg_of_zero_length_is_a_singular_result_not_an_internal_error(tmp_path):
    # z fixed at -zp: the platform lies in the base plane, and over x, y +-2 a platform joint meets a base joint
    path = _file(tmp_path, "w.yaml", {"workspace": {"translation": {"x": [-2, 2], "y": [-2, 2], "z": [-1.6, -1.6]}}})
    design = "a1=3,a2=0.2,b1=1.6234,b2=0.2,zp=1.6"
    code, out, err = _cli(["evaluate", "--design", design, "--workspace", path, "--certify", "--json"], tmp_path)
    assert code == 7, err
    assert "internal error" not in err
    certified = json.loads(out)["certified"]
    assert certified["cond_M"]["upper"] is None and certified["status"] == "singular"
    pose = certified["singular_pose"]
    base, platform = reference.joints([3, 0.2, 1.6234, 0.2, 1.6])
    offset = np.array([pose[k] for k in ("x", "y", "z")] + [np.radians(pose[k]) for k in ("roll", "pitch", "yaw")])
    M = reference.pose_M(base, platform, platform[[0, 2, 4], :2], offset + [0, 0, 1.6, 0, 0, 0])
    assert np.linalg.cond(M) >= 1e12  # the pose named is singular by the tests' own SVD
    lower = np.array(certified["leg_length"])[:, 0]
    assert np.all(lower >= 0) and np.min(lower) == 0.0  # a leg may reach zero length: no positive bound


def test_a_physics_certification_on_its_budget_exits_8(tmp_path):
    config = str(ROOT / "configs" / "datasheet_demo.yaml")
    # 400 boxes: cond(M) reaches 1 % within them, the physical indices need about 590
    arguments = ["evaluate", "--design", OPTIMUM, "--workspace", config, "--certify", "--max-boxes", "400", "--json"]
    code, out, err = _cli(arguments, tmp_path)
    certified = json.loads(out)["certified"]
    assert certified["status"] == "certified"  # cond(M) reached the gap ...
    assert certified["physics_certification"]["status"] == "budget"  # ... the physical indices did not
    assert code == 8, err


def test_the_least_box_width_is_its_own_stop_and_exits_8(tmp_path):
    # a gap below the enclosures' rounding: boxes shrink to the least width without reaching it
    path = _file(tmp_path, "w.yaml", {"workspace": {"rotation_deg": {"yaw": [0, 30]}, "verify": {"grid": 3}}})
    arguments = ["evaluate", "--design", FIG4B, "--workspace", path, "--certify", "--gap", "1e-15", "--json"]
    code, out, err = _cli(arguments, tmp_path)
    certified = json.loads(out)["certified"]
    assert certified["status"] == "width" and "budget" not in certified["message"]
    assert "narrower than" in certified["message"]
    assert code == 8, err


def _interrupt(arguments, cwd, signum, after_s) -> tuple[int, str, str, float]:
    """Run the command, send `signum` after `after_s` seconds: (status, stdout, stderr, seconds from
    the signal to the exit)."""
    process = subprocess.Popen(
        _command(arguments), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=cwd, env=_env()
    )
    try:
        time.sleep(after_s)
        assert process.poll() is None, "the command ended before the signal"
        sent = time.perf_counter()
        process.send_signal(signum)
        out, err = process.communicate(timeout=60)
        return process.returncode, out, err, time.perf_counter() - sent
    finally:
        process.kill()


@pytest.mark.slow
@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_a_signal_ends_evaluate_certify_within_a_second_with_its_bounds(tmp_path, signum):
    path = _file(tmp_path, "w.yaml", {"workspace": LONG_BOX})
    # 1e-12: far below what the six-axis box reaches in a minute (1e-6 takes about 8 s)
    arguments = ["evaluate", "--design", OPTIMUM, "--workspace", path, "--certify", "--gap", "1e-12", "--json"]
    code, out, err, seconds = _interrupt(arguments, tmp_path, signum, after_s=6)
    assert code == 130, err
    assert seconds < 1.5
    assert f"interrupted by {signal.Signals(signum).name}" in err
    certified = json.loads(out)["certified"]
    assert certified["status"] == "interrupted" and certified["boxes"] > 1
    assert certified["cond_M"]["upper"] >= certified["cond_M"]["lower"] > 1  # a bound proven so far, printed


@pytest.mark.slow
def test_a_signal_during_a_runs_certification_ends_it_and_keeps_the_solve(tmp_path):
    config = yaml.safe_load((ROOT / "configs" / "workspace_demo.yaml").read_text())
    config.update(
        name="long_certify",
        workspace=LONG_BOX,
        costs=["worst_condition_number"],
        initial_guesses=[config["initial_guesses"][1]],
        certify={"gap": 1e-12, "max_boxes": 2000000},
    )
    config.pop("random_starts")
    path = _file(tmp_path, "run.yaml", config)
    out_dir = tmp_path / "out"
    code, out, err, seconds = _interrupt(["run", path, "--out", str(out_dir), "--quiet"], tmp_path, signal.SIGINT, 10)
    assert seconds < 1.5, err
    assert code == 130, err  # every solve finished, but its certification did not: an interrupted run
    records = [json.loads(line) for line in (out_dir / "runs.jsonl").read_text().splitlines()]
    assert len(records) == 1 and records[0]["success"]
    certified = records[0]["certified"]
    assert certified["status"] == "interrupted" and certified["cond_M"]["upper"] is not None
    assert json.loads((out_dir / "results.json").read_text())["runs"][0]["certified"]["status"] == "interrupted"


def test_a_stop_asked_of_the_run_before_its_certification_ends_it_at_once(tmp_path):
    """A signal during the solve (the run's stop request set) leaves the certification that follows
    nothing to wait for: it ends at its first round, interrupted, with bounds over its one box."""
    from stewart_opt.study.config.run_config import load_config
    from stewart_opt.study.execution.backends import stop_on_signals
    from stewart_opt.study.records.certification import certify_record

    config = yaml.safe_load((ROOT / "configs" / "workspace_demo.yaml").read_text())
    config.update(name="stopped", workspace=LONG_BOX, certify={"gap": 1e-6, "max_boxes": 2000000})
    run = load_config(_file(tmp_path, "run.yaml", config))
    design = dict(zip(("a1", "a2", "b1", "b2", "zp"), (3.1701, 0.2, 1.6234, 0.2, 2.0016)))
    started = time.perf_counter()
    with stop_on_signals() as stop:
        stop.request(signal.SIGINT)
        record = certify_record(run, design)
    assert time.perf_counter() - started < 5
    assert record["certified"]["status"] == "interrupted" and record["certified"]["boxes"] == 1
