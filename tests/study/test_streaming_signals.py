"""Streaming and signals: each solve is on disk when it is reported, SIGINT/SIGTERM stop promptly
keeping every finished solve, and pool workers never outlive the run, even after SIGKILL."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

from stewart_opt import parse_config, run
from stewart_opt.study.records.run_records import RUNS_FILE

#: end-to-end multistarts, processes, signals or clusters: left out of the quick loop
pytestmark = pytest.mark.slow

# Enough work that an unstopped run takes many seconds on two cores.
LONG = """
name: long
costs: [condition_number, determinant, mean_singular_value, min_singular_value]
random_starts: {count: 150, seed: 11}
"""


def _lines(path: Path) -> list[dict]:
    if not path.exists():
        return []
    records = []
    for line in path.read_text().splitlines():
        try:
            records.append(json.loads(line))
        except json.JSONDecodeError:
            pass
    return records


def _start_run(tmp_path, workers):
    config = tmp_path / "long.yaml"
    config.write_text(LONG)
    out = tmp_path / "out"
    command = [sys.executable, "-m", "stewart_opt.cli", "run", str(config), "--out", str(out), "--workers", workers]
    process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 60
    while len(_lines(out / RUNS_FILE)) < 5 and time.monotonic() < deadline and process.poll() is None:
        time.sleep(0.02)
    assert process.poll() is None, process.communicate()
    return process, out


def test_each_record_is_on_disk_when_reported(tmp_path):
    config = parse_config(yaml.safe_load(LONG) | {"random_starts": {"count": 10, "seed": 1}})
    on_disk = []

    def check(record):
        lines = _lines(tmp_path / "out" / RUNS_FILE)
        on_disk.append(len(lines))
        assert lines[-1]["cost"] == record["cost"] and lines[-1]["start"] == record["start"]

    outcome = run(config, tmp_path / "out", workers=2, progress=False, on_record=check)
    assert on_disk == list(range(1, len(outcome.records) + 1))


@pytest.mark.parametrize("signum, workers", [(signal.SIGINT, "2"), (signal.SIGTERM, "2"), (signal.SIGTERM, "1")])
def test_signal_stops_within_about_a_second_keeping_finished_solves(tmp_path, signum, workers):
    process, out = _start_run(tmp_path, workers)
    sent = time.monotonic()
    process.send_signal(signum)
    before = len(_lines(out / RUNS_FILE))
    _, err = process.communicate(timeout=30)
    stopped_after = time.monotonic() - sent
    assert process.returncode == 130, err
    assert "Traceback" not in err
    finished = _lines(out / RUNS_FILE)
    # the solves in flight at the signal finish (a few tens of ms each), nothing else starts
    assert before <= len(finished) <= before + 2 * int(workers) + 2
    assert len(finished) < 600
    assert stopped_after < 3.0, stopped_after
    results = json.loads((out / "results.json").read_text())["runs"]
    key = lambda r: (r["cost"], r["start"])  # noqa: E731
    assert sorted(map(key, results)) == sorted(map(key, finished))


def _children(pid: int) -> list[int]:
    children = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                status = (entry / "status").read_text()
            except OSError:
                continue
            fields = dict(line.split(":\t", 1) for line in status.splitlines() if ":\t" in line)
            if fields.get("PPid", "").strip() == str(pid):
                children.append(int(entry.name))
    return children


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state not in ("Z", "X")  # a zombie no longer runs


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_pool_workers_die_with_a_killed_parent(tmp_path):
    process, out = _start_run(tmp_path, "2")
    workers = _children(process.pid)
    assert len(workers) >= 2
    os.kill(process.pid, signal.SIGKILL)
    process.communicate(timeout=10)
    deadline = time.monotonic() + 5
    while any(_alive(pid) for pid in workers) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not [pid for pid in workers if _alive(pid)]
    # and nothing keeps writing into the run's records
    count = len(_lines(out / RUNS_FILE))
    time.sleep(0.5)
    assert len(_lines(out / RUNS_FILE)) == count


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_a_second_signal_stops_at_once_and_ends_the_workers(tmp_path):
    process, out = _start_run(tmp_path, "2")
    workers = _children(process.pid)
    process.send_signal(signal.SIGINT)
    process.send_signal(signal.SIGINT)
    _, err = process.communicate(timeout=30)
    assert process.returncode == 130, err
    assert "Traceback" not in err
    assert not [pid for pid in workers if _alive(pid)]
    finished = _lines(out / RUNS_FILE)
    results = json.loads((out / "results.json").read_text())["runs"]
    key = lambda r: (r["cost"], r["start"])  # noqa: E731
    assert sorted(map(key, results)) == sorted(map(key, finished))
