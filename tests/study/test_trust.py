"""Runs you can trust: fingerprints, refused resumes of other configs, invalid records skipped,
one run per out directory, torn lines repaired, old results never replaced."""

import fcntl
import json
import os
import signal
import stat
import subprocess
import sys
import time

import pytest
import yaml

from stewart_opt import ConfigError, parse_config, run
from stewart_opt.cli import main
from stewart_opt.study.records.run_records import config_fingerprint, repair_torn_line

#: end-to-end multistarts, processes, signals or clusters: left out of the quick loop
pytestmark = pytest.mark.slow

QUICK = """
name: quick
costs: [determinant]
random_starts: {count: 6, seed: 2}
"""
# long enough (a few seconds) to be killed in the middle
SLOW = """
name: slow
costs: [condition_number, min_singular_value]
random_starts: {count: 40, seed: 3}
"""
#: A run that lasts long enough for a second process to start and meet it (it is interrupted).
LONG = SLOW.replace("count: 40", "count: 2000")


def _write(tmp_path, text, name="config.yaml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def _lines(path):
    """Records of a runs.jsonl; a line being written at this moment is left out."""
    records = []
    for line in path.read_text().splitlines() if path.exists() else []:
        try:
            records.append(json.loads(line))
        except json.JSONDecodeError:
            pass
    return records


def _cli(*args):
    return subprocess.run(
        [sys.executable, "-m", "stewart_opt.cli", *map(str, args)], capture_output=True, text=True, timeout=300
    )


def _without_times(records):
    return sorted(
        ({k: v for k, v in r.items() if k != "wall_time_s"} for r in records), key=lambda r: (r["cost"], r["start"])
    )


def test_results_and_every_record_carry_the_config_fingerprint(tmp_path):
    config = parse_config(yaml.safe_load(QUICK))
    run(config, tmp_path / "out", progress=False)
    expected = config_fingerprint(config.to_dict())
    results = json.loads((tmp_path / "out" / "results.json").read_text())
    assert results["fingerprint"] == expected
    assert {r["fingerprint"] for r in _lines(tmp_path / "out" / "runs.jsonl")} == {expected}
    assert {r["fingerprint"] for r in results["runs"]} == {expected}
    # key order does not matter, every value does
    shuffled = dict(reversed(list(config.to_dict().items())))
    assert config_fingerprint(shuffled) == expected
    changed = config.to_dict() | {"ipopt": {"tol": 1e-7}}
    assert config_fingerprint(changed) != expected


@pytest.mark.parametrize(
    "edit",
    [
        "variables: {zp: {lower: 0.0, upper: 2.0}}\n",  # a bound
        "three_points: {joints: [2, 4, 6]}\n",  # T
        "ipopt: {tol: 1.0e-7}\n",  # an option
        None,  # the seed (below)
    ],
    ids=["bound", "three_points", "ipopt", "seed"],
)
def test_resume_with_a_different_config_is_refused_in_one_line(tmp_path, capsys, edit):
    path = _write(tmp_path, QUICK)
    out = tmp_path / "out"
    assert main(["run", str(path), "--out", str(out), "--quiet"]) == 0
    before = (out / "results.json").read_bytes(), (out / "runs.jsonl").read_bytes()
    capsys.readouterr()
    changed = QUICK.replace("seed: 2", "seed: 5") if edit is None else QUICK + edit
    _write(tmp_path, changed)
    code = main(["run", str(path), "--out", str(out), "--quiet", "--resume"])
    err = capsys.readouterr().err
    assert code == 2
    assert len(err.strip().splitlines()) == 1 and "different config" in err and "--force" in err
    assert ((out / "results.json").read_bytes(), (out / "runs.jsonl").read_bytes()) == before
    # --force-new (the older name of --force) starts over with the new config, the old files moved aside
    assert main(["run", str(path), "--out", str(out), "--quiet", "--resume", "--force-new"]) == 0
    (aside,) = out.glob("previous-*")
    assert ((aside / "results.json").read_bytes(), (aside / "runs.jsonl").read_bytes()) == before
    new = parse_config(yaml.safe_load(changed), str(path), default_name="config")
    records = _lines(out / "runs.jsonl")
    assert len(records) == 6 and {r["fingerprint"] for r in records} == {config_fingerprint(new.to_dict())}


def test_invalid_and_foreign_records_are_skipped_and_counted(tmp_path, capsys):
    path = _write(tmp_path, QUICK)
    out = tmp_path / "out"
    assert main(["run", str(path), "--out", str(out), "--quiet"]) == 0
    good = _lines(out / "runs.jsonl")
    kept, replaced = good[:3], good[3:]
    bad = [
        "not json at all",
        json.dumps([1, 2, 3]),
        json.dumps(replaced[0] | {"fingerprint": "0" * 16}),  # another config's solve of the same name
        json.dumps(replaced[1] | {"design": {"a1": 1.0}}),  # broken design
        json.dumps({k: v for k, v in replaced[2].items() if k != "success"}),  # missing key
        json.dumps(replaced[2] | {"objective": "2.5"}),  # wrong type
        json.dumps(replaced[2] | {"success": True, "objective": None}),  # a success without a value
    ]
    (out / "runs.jsonl").write_text("".join(json.dumps(r) + "\n" for r in kept) + "\n".join(bad) + "\n")
    capsys.readouterr()
    assert main(["run", str(path), "--out", str(out), "--quiet", "--resume"]) == 0
    captured = capsys.readouterr()
    assert f"skipped {len(bad)} invalid or foreign records" in captured.err
    assert f"(3 resumed, {len(bad)} invalid lines skipped)" in captured.out
    results = json.loads((out / "results.json").read_text())["runs"]
    assert len(results) == 6 and len({r["start"] for r in results}) == 6
    assert _without_times(results) == _without_times(good)


def test_a_second_run_into_a_locked_directory_is_refused_at_once(tmp_path):
    path = _write(tmp_path, QUICK)
    out = tmp_path / "out"
    out.mkdir()
    with open(out / ".lock", "a") as lock:
        fcntl.flock(lock.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        began = time.monotonic()
        result = _cli("run", path, "--out", out, "--quiet")
        assert time.monotonic() - began < 30  # at once: no solve was made
    assert result.returncode == 5, result.stderr
    assert len(result.stderr.strip().splitlines()) == 1 and "another run" in result.stderr
    assert not (out / "runs.jsonl").exists()


def test_a_concurrent_second_run_is_refused_and_the_first_completes(tmp_path):
    path = _write(tmp_path, LONG)
    out = tmp_path / "out"
    first = subprocess.Popen(
        [sys.executable, "-m", "stewart_opt.cli", "run", str(path), "--out", str(out), "--quiet", "--workers", "1"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    deadline = time.monotonic() + 120
    while len(_lines(out / "runs.jsonl")) < 2 and time.monotonic() < deadline:
        time.sleep(0.05)
    second = _cli("run", path, "--out", out, "--quiet", "--resume")
    assert second.returncode == 5, second.stderr
    first.send_signal(signal.SIGINT)
    _, err = first.communicate(timeout=120)
    assert first.returncode == 130, err
    assert json.loads((out / "results.json").read_text())["runs"] == _lines(out / "runs.jsonl")


def test_start_names_are_unique_at_config_time():
    text = QUICK + "initial_guesses:\n  - {name: random003, a1: 1, a2: 0.5, b1: 1, b2: 0.5, zp: 1}\n"
    with pytest.raises(ConfigError, match=r"initial_guesses\[0\]\.name.*random start"):
        parse_config(yaml.safe_load(text))
    text = QUICK + "initial_guesses:\n" + "  - {name: g, a1: 1, a2: 0.5, b1: 1, b2: 0.5, zp: 1}\n" * 2
    with pytest.raises(ConfigError, match="distinct names"):
        parse_config(yaml.safe_load(text))


def test_a_torn_last_line_is_cut_before_appending(tmp_path, capsys):
    path = _write(tmp_path, QUICK)
    out = tmp_path / "out"
    assert main(["run", str(path), "--out", str(out), "--quiet"]) == 0
    text = (out / "runs.jsonl").read_text()
    lines = text.splitlines(keepends=True)
    torn = "".join(lines[:4]) + lines[4][: len(lines[4]) // 2]  # a kill in the middle of line 5
    (out / "runs.jsonl").write_text(torn)
    assert main(["run", str(path), "--out", str(out), "--quiet", "--resume"]) == 0
    repaired = (out / "runs.jsonl").read_text()
    assert repaired.endswith("\n")
    records = [json.loads(line) for line in repaired.splitlines()]  # every line parses: nothing glued
    assert len(records) == 6 and len({r["start"] for r in records}) == 6
    assert "(4 resumed, 1 invalid lines skipped)" in capsys.readouterr().out  # the torn line
    # the repair itself, on its own
    other = tmp_path / "other.jsonl"
    other.write_bytes(b'{"a": 1}\n{"b": ')
    assert repair_torn_line(other) and other.read_bytes() == b'{"a": 1}\n'
    assert not repair_torn_line(other)


def test_sigkill_then_resume_gives_the_fresh_results(tmp_path):
    path = _write(tmp_path, SLOW)
    out = tmp_path / "out"
    process = subprocess.Popen(
        [sys.executable, "-m", "stewart_opt.cli", "run", str(path), "--out", str(out), "--quiet", "--workers", "1"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    deadline = time.monotonic() + 120
    while len(_lines(out / "runs.jsonl")) < 3 and time.monotonic() < deadline:
        time.sleep(0.02)
    process.kill()
    process.wait(timeout=30)
    assert 3 <= len((out / "runs.jsonl").read_text().splitlines()) < 80
    result = _cli("run", path, "--out", out, "--quiet", "--resume")
    assert result.returncode == 0, result.stderr
    resumed = json.loads((out / "results.json").read_text())["runs"]
    fresh = run(parse_config(yaml.safe_load(SLOW), str(path), "config"), tmp_path / "fresh", progress=False).records
    assert _without_times(resumed) == _without_times(fresh)


def test_a_fresh_run_never_replaces_old_results(tmp_path):
    old_path = _write(tmp_path, QUICK, "old.yaml")
    out = tmp_path / "out"
    assert main(["run", str(old_path), "--out", str(out), "--quiet"]) == 0
    old_results, old_runs = (out / "results.json").read_bytes(), (out / "runs.jsonl").read_bytes()
    new_path = _write(tmp_path, SLOW, "new.yaml")
    refused = _cli("run", new_path, "--out", out, "--quiet")
    assert refused.returncode == 2, refused.stderr
    assert "--resume" in refused.stderr and "--force" in refused.stderr
    assert (out / "results.json").read_bytes() == old_results
    process = subprocess.Popen(
        [sys.executable, "-m", "stewart_opt.cli", "run", str(new_path), "--out", str(out), "--quiet", "--workers", "1"]
        + ["--force"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        new_records = [r for r in _lines(out / "runs.jsonl") if r["cost"] == "condition_number"]
        if len(new_records) >= 2:
            break
        time.sleep(0.02)
    process.kill()
    process.wait(timeout=30)
    (aside,) = out.glob("previous-*")
    assert (aside / "results.json").read_bytes() == old_results  # the killed run destroyed nothing
    assert (aside / "runs.jsonl").read_bytes() == old_runs
    assert main(["run", str(new_path), "--out", str(out), "--quiet", "--resume"]) == 0
    assert (aside / "results.json").read_bytes() == old_results  # nor did completing it
    assert json.loads((out / "results.json").read_text())["config"]["name"] == "slow"


def test_files_are_readable_by_others(tmp_path):
    previous = os.umask(0o077)  # even under a strict umask: results are meant to be shared
    try:
        assert main(["run", str(_write(tmp_path, QUICK)), "--out", str(tmp_path / "out"), "--quiet"]) == 0
    finally:
        os.umask(previous)
    for name in ("results.json", "runs.jsonl", "best_designs.png"):
        assert stat.S_IMODE((tmp_path / "out" / name).stat().st_mode) == 0o644, name
