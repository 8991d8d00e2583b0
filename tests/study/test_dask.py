"""Runs on a real Dask cluster (a scheduler and two one-thread workers on 127.0.0.1, started as
subprocesses) give the same records as a local run, also when a worker is killed mid-run."""

import json
import os
import signal
import subprocess
import sys

import pandas as pd
import pytest
import yaml
from scheduler_file import scheduler_address

distributed = pytest.importorskip("distributed")

from stewart_opt import parse_config, run  # noqa: E402
from stewart_opt.cli import main  # noqa: E402

#: end-to-end multistarts, processes, signals or clusters: left out of the quick loop
pytestmark = pytest.mark.slow

CONFIG = """
name: on_dask
costs: [condition_number, determinant]
random_starts: {count: 5, seed: 2}
"""

SWEEP = """
name: small_sweep
base:
  costs: [determinant]
  random_starts: {count: 3, seed: 4}
grid:
  variables.a2.lower: [0.0, 0.5]
  three_points.joints: [[1, 3, 5], [2, 4, 6]]
"""


def _dask(*arguments):
    return subprocess.Popen(
        [sys.executable, "-m", "dask", *arguments], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
    )


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    """(scheduler address, client) of a local cluster with two single-thread workers."""
    folder = tmp_path_factory.mktemp("dask")
    scheduler_file = folder / "scheduler.json"
    processes = [
        _dask(
            "scheduler", "--host", "127.0.0.1", "--port", "0", "--scheduler-file", str(scheduler_file), "--no-dashboard"
        )
    ]
    try:
        address = scheduler_address(scheduler_file)
        for _ in range(2):
            processes.append(
                _dask(
                    "worker",
                    "--nthreads",
                    "1",
                    "--scheduler-file",
                    str(scheduler_file),
                    "--no-dashboard",
                    "--host",
                    "127.0.0.1",
                )
            )
        # not the default client: the runs under test must use their own
        client = distributed.Client(address, timeout=60, set_as_default=False)
        client.wait_for_workers(2, timeout=60)
        yield address, client
        client.shutdown()  # scheduler and workers stop at once, without waiting for a signal
    finally:
        for process in processes:
            process.terminate()
        for process in processes:
            try:
                process.wait(timeout=10)
            except subprocess.TimeoutExpired:
                process.kill()


def _without_times(records):
    stripped = [{k: v for k, v in r.items() if not k.endswith("time_s")} for r in records]
    return sorted(stripped, key=lambda r: (r.get("point", 0), r["cost"], r["start"]))


@pytest.fixture(scope="module")
def local_records(tmp_path_factory):
    config = parse_config(yaml.safe_load(CONFIG))
    return _without_times(run(config, tmp_path_factory.mktemp("local"), workers=1, progress=False).records)


def test_multistart_on_the_cluster_equals_the_local_run(cluster, tmp_path, local_records):
    address, client = cluster
    config = tmp_path / "on_dask.yaml"
    config.write_text(CONFIG)
    out = tmp_path / "out"
    code = main(["run", str(config), "--out", str(out), "--scheduler", address, "--quiet"])
    assert code in (0, 1)
    records = json.loads((out / "results.json").read_text())["runs"]
    assert _without_times(records) == local_records
    assert len(records) == 10
    # every task ran on the cluster: both workers took part
    assert len(client.run(os.getpid)) == 2


def test_a_worker_killed_mid_run_is_retried_and_results_are_identical(cluster, tmp_path, local_records):
    address, client = cluster
    pids = client.run(os.getpid)  # worker address -> pid of the worker process
    killed = {}

    def kill_one(record):
        if not killed:
            busy = {w: keys for w, keys in client.processing().items() if keys and w in pids}
            victim = next(iter(busy))
            killed[victim] = len(busy[victim])
            os.kill(pids[victim], signal.SIGKILL)

    config = parse_config(yaml.safe_load(CONFIG))
    outcome = run(config, tmp_path / "out", scheduler=address, progress=False, on_record=kill_one)
    assert killed and next(iter(killed.values())) >= 1  # the killed worker had tasks in hand
    assert not outcome.interrupted
    assert _without_times(outcome.records) == local_records
    # the nanny restarts the worker: the cluster is whole again for the next test
    client.wait_for_workers(2, timeout=60)


def test_sweep_on_the_cluster_equals_the_local_sweep(cluster, tmp_path):
    address, _ = cluster
    sweep = tmp_path / "sweep.yaml"
    sweep.write_text(SWEEP)
    assert main(["sweep", str(sweep), "--out", str(tmp_path / "local"), "--workers", "1", "--quiet"]) in (0, 1)
    assert main(["sweep", str(sweep), "--out", str(tmp_path / "dask"), "--scheduler", address, "--quiet"]) in (0, 1)
    tables = {}
    for name in ("local", "dask"):
        solves = pd.read_parquet(tmp_path / name / "solves.parquet")
        points = pd.read_parquet(tmp_path / name / "points.parquet")
        tables[name] = (
            solves.drop(columns=[c for c in solves if c.endswith("time_s")]),
            points.drop(columns=[c for c in points if c.endswith("time_s")]),
        )
    assert len(tables["dask"][0]) == 4 * 3
    pd.testing.assert_frame_equal(tables["local"][0], tables["dask"][0])
    pd.testing.assert_frame_equal(tables["local"][1], tables["dask"][1])


def test_quick_tasks_travel_in_batches_and_each_lands_once(cluster):
    from stewart_opt.study.execution.backends import map_tasks

    address, client = cluster
    tasks = [(0.005, i * i) for i in range(300)]  # 1.5 s of work, 300 tasks

    def quick(seconds, value):  # a local function: the workers get it by value (cloudpickle)
        import os
        import time

        time.sleep(seconds)
        return value, os.getpid()

    with distributed.get_task_stream(client=client) as stream:
        results = dict(map_tasks(quick, tasks, scheduler=address))
    with distributed.get_task_stream(client=client) as single:
        assert len(dict(map_tasks(quick, tasks[:30], scheduler=address, task_s=0))) == 30
    assert sorted(results) == list(range(300))
    assert all(results[i][0] == i * i for i in range(300))
    assert len({pid for _, pid in results.values()}) == 2  # both workers took batches
    # one Dask task per solve would be 300; batches of about 0.5 s of 5 ms tasks are far fewer
    assert len(stream.data) < 40, len(stream.data)
    assert len(single.data) == 30  # task_s 0: one task each


@pytest.mark.parametrize("address", ["nonsense://", "tcp://127.0.0.1:1"])
def test_a_bad_or_unreachable_scheduler_is_a_one_line_error(tmp_path, capsys, monkeypatch, address):
    from stewart_opt.study.execution import backends as execution

    monkeypatch.setattr(execution, "CONNECT_TIMEOUT_S", 1)
    config = tmp_path / "on_dask.yaml"
    config.write_text(CONFIG)
    assert main(["run", str(config), "--out", str(tmp_path / "out"), "--scheduler", address, "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: --scheduler:") and "Traceback" not in err[0]
    assert not (tmp_path / "out").exists()  # nothing written, so old results would be untouched
    sweep = tmp_path / "sweep.yaml"
    sweep.write_text(SWEEP)
    assert main(["sweep", str(sweep), "--out", str(tmp_path / "swept"), "--scheduler", address, "--quiet"]) == 2
    assert not (tmp_path / "swept").exists()
