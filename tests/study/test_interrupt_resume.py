"""No lost results: runs.jsonl as solves land, atomic results.json, signals, --resume, determinism."""

import json
import signal
import subprocess
import sys
import time

import pytest

from stewart_opt import parse_config, run
from stewart_opt.cli import main

#: end-to-end multistarts, processes, signals or clusters: left out of the quick loop
pytestmark = pytest.mark.slow

CONFIG = """
name: interruptible
costs: [condition_number, min_singular_value]
random_starts: {count: 40, seed: 3}
"""


def _strip_times(records):
    return sorted(
        ({k: v for k, v in r.items() if k != "wall_time_s"} for r in records), key=lambda r: (r["cost"], r["start"])
    )


def _lines(path):
    return [json.loads(line) for line in path.read_text().splitlines()] if path.exists() else []


@pytest.mark.parametrize("signum, workers", [(signal.SIGINT, "1"), (signal.SIGTERM, "2")])
def test_signal_keeps_finished_solves_and_resume_completes(tmp_path, signum, workers):
    config = tmp_path / "run.yaml"
    config.write_text(CONFIG)
    out = tmp_path / "out"
    process = subprocess.Popen(
        [sys.executable, "-m", "stewart_opt.cli", "run", str(config), "--out", str(out), "--workers", workers],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    deadline = time.monotonic() + 120
    while len(_lines(out / "runs.jsonl")) < 5 and time.monotonic() < deadline and process.poll() is None:
        time.sleep(0.02)
    process.send_signal(signum)
    _, err = process.communicate(timeout=60)
    assert process.returncode == 130, err
    assert "Traceback" not in err
    finished = _lines(out / "runs.jsonl")
    results = json.loads((out / "results.json").read_text())
    assert 5 <= len(finished) < 80
    assert _strip_times(results["runs"]) == _strip_times(finished)

    code = main(["run", str(config), "--out", str(out), "--resume", "--quiet"])
    assert code in (0, 1)
    completed = json.loads((out / "results.json").read_text())["runs"]
    assert len(completed) == 80
    assert len({(r["cost"], r["start"]) for r in completed}) == 80
    fresh = run(parse_config(json_free(CONFIG)), tmp_path / "fresh", progress=False, workers=1).records
    assert _strip_times(completed) == _strip_times(fresh)


def json_free(text):
    import yaml

    return yaml.safe_load(text)


def test_same_config_same_results_serial_and_parallel(tmp_path):
    config = parse_config(json_free(CONFIG))
    serial = run(config, tmp_path / "a", progress=False, workers=1).records
    parallel = run(config, tmp_path / "b", progress=False, workers=2).records
    assert _strip_times(serial) == _strip_times(parallel)
    on_disk = json.loads((tmp_path / "b" / "results.json").read_text())["runs"]
    assert [(r["cost"], r["start"]) for r in on_disk] == [
        (c, f"random{i:03d}") for c in config.costs for i in range(40)
    ]


def test_retry_failed_solves_again_only_the_starts_that_did_not_succeed(tmp_path):
    config = tmp_path / "run.yaml"
    config.write_text("name: retry\ncosts: [condition_number]\nrandom_starts: {count: 3, seed: 1}\n")
    out = tmp_path / "out"
    assert main(["run", str(config), "--out", str(out), "--quiet"]) == 0
    lines = _lines(out / "runs.jsonl")
    # the record of one start as a failed solve would leave it
    lines[1] |= {"success": False, "status": "Maximum_Iterations_Exceeded", "failure": "IPOPT did not converge"}
    (out / "runs.jsonl").write_text("".join(json.dumps(line) + "\n" for line in lines))
    assert main(["run", str(config), "--out", str(out), "--resume", "--quiet"]) == 1  # kept as it was
    assert main(["run", str(config), "--out", str(out), "--retry-failed", "--quiet"]) == 0
    after = _lines(out / "runs.jsonl")
    assert len(after) == 4 and after[-1]["start"] == lines[1]["start"] and after[-1]["success"]
    runs = json.loads((out / "results.json").read_text())["runs"]
    assert sorted(r["start"] for r in runs) == sorted(r["start"] for r in lines) and all(r["success"] for r in runs)
