"""The execution seam: every task once, results streamed as they complete, one cached NLP per process."""

import os
import re
import subprocess
import sys
import time

import pytest
import yaml

from stewart_opt import parse_config
from stewart_opt.study.execution.backends import MAX_BATCH, BatchSizer, Progress, StopRequest, _dask_batch, map_tasks
from stewart_opt.study.execution.multistart import _solver, solve_task

CONFIG = """
costs: [condition_number, determinant]
random_starts: {count: 4, seed: 5}
"""


def _sleep_then(seconds, value):
    time.sleep(seconds)
    return value, os.getpid()


def _without_times(record):
    return {k: v for k, v in record.items() if not k.endswith("time_s")}


@pytest.mark.parametrize("workers", [1, 2])
def test_every_task_once_with_its_own_result(workers):
    tasks = [(0.001 * (i % 3), i * i) for i in range(12)]
    results = dict(map_tasks(_sleep_then, tasks, workers=workers))
    assert sorted(results) == list(range(12))
    assert all(results[i][0] == i * i for i in range(12))
    pids = {pid for _, pid in results.values()}
    # serial runs here; a pool runs in other processes
    assert (pids == {os.getpid()}) if workers == 1 else (os.getpid() not in pids)


def test_pool_yields_each_result_as_it_completes_not_in_chunks():
    # one slow task first, then quick ones: the quick results must arrive while the slow one runs
    tasks = [(2.0, "slow")] + [(0.01, f"quick{i}") for i in range(30)]
    began = time.monotonic()
    arrivals = [(time.monotonic() - began, result[0]) for _, result in map_tasks(_sleep_then, tasks, workers=2)]
    quick = [t for t, name in arrivals if name != "slow"]
    assert arrivals[-1][1] == "slow"
    assert len(quick) == 30 and max(quick) < 1.5, arrivals


def test_stop_request_starts_nothing_new_and_keeps_what_finished():
    stop = StopRequest()
    tasks = [(0.05, i) for i in range(40)]
    seen = []
    for index, _ in map_tasks(_sleep_then, tasks, workers=2, stop=stop):
        seen.append(index)
        if len(seen) == 3:
            stop.request(15)
    # the solves in flight at the request (at most a queue of 2 per worker) still land
    assert 3 <= len(seen) <= 3 + 4
    assert len(set(seen)) == len(seen)


def test_backends_agree_on_real_solves():
    config = parse_config(yaml.safe_load(CONFIG))
    tasks = [(config, cost, start) for cost in config.costs for start in config.starts]
    serial = {i: _without_times(r) for i, r in map_tasks(solve_task, tasks, workers=1)}
    pool = {i: _without_times(r) for i, r in map_tasks(solve_task, tasks, workers=2)}
    assert serial == pool
    assert [serial[i]["start"] for i in range(len(tasks))] == [t[2].name for t in tasks]


def test_solver_cache_keyed_by_the_nlp_not_the_object():
    first = parse_config(yaml.safe_load(CONFIG))
    same = parse_config(yaml.safe_load(CONFIG) | {"name": "renamed", "random_starts": {"count": 1}})
    other = parse_config(yaml.safe_load(CONFIG) | {"variables": {"a2": {"lower": 0.5}}})
    assert _solver(first, "determinant") is _solver(same, "determinant")
    assert _solver(first, "determinant") is not _solver(other, "determinant")
    assert _solver(first, "determinant") is not _solver(first, "condition_number")


def test_a_dask_batch_carries_about_its_seconds_of_tasks():
    sizer = BatchSizer(0.5)
    assert sizer.size(1000, 2) == 1  # no time measured yet: one task
    for seconds in [3.0, 0.02, 0.02, 0.01, 0.02]:  # the first one built the NLP
        sizer.record(seconds)
    assert sizer.size(1000, 2) == 25  # 0.5 s over the median 20 ms
    assert sizer.size(40, 2) == 10  # the last 40 tasks over twice the 2 slots
    assert sizer.size(3, 2) == 1
    for _ in range(100):
        sizer.record(1e-5)
    assert sizer.size(10**6, 2) == MAX_BATCH
    unbatched = BatchSizer(0)
    unbatched.record(0.001)
    assert unbatched.size(1000, 2) == 1


def test_a_dask_batch_runs_its_tasks_in_order_and_times_each():
    out = _dask_batch(_sleep_then, [(0.02, "a"), (0.0, "b")])
    assert [result[0] for result, _ in out] == ["a", "b"]
    assert out[0][1] >= 0.02 > out[1][1]


def test_progress_off_a_terminal_prints_one_summary_line(capsys):
    bar = Progress(5, "demo", enabled=True, initial=1, failed=1)
    for success in (True, False, True, True):
        bar.step(success)
    bar.close()
    err = capsys.readouterr().err
    assert re.fullmatch(r"demo: 5/5 solves done, 2 failed, \d+\.\d s", err.strip()), err
    quiet = Progress(3, "quiet", enabled=False)
    quiet.step()
    quiet.close()
    assert capsys.readouterr().err == ""


_FAULTS_CHILD = """
import resource, sys
import numpy as np

def faults():
    before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
    for _ in range(100):
        # 1 MiB, freed at once: below numpy's 4 MiB madvise(MADV_HUGEPAGE), where a block that
        # happened to be 2 MiB aligned faulted in as two huge pages (300 faults, not 51,400)
        block = np.ones(1 << 17)
        del block
    return resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before

faults()
untuned = faults()  # before the package is imported: what importing it may set is not the tuning
from stewart_opt.study.execution.backends import tune_allocator
assert tune_allocator() and tune_allocator()
faults()
print(untuned, faults())
"""


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="glibc's allocator thresholds are Linux-only")
def test_allocator_tuning_stops_the_page_faults_of_a_dask_workers_environment():
    # a Dask nanny starts its workers with MALLOC_TRIM_THRESHOLD_=65536: every large block is
    # then mapped afresh and faults in page by page, which tune_allocator() undoes
    environment = os.environ | {"MALLOC_TRIM_THRESHOLD_": "65536"}
    out = subprocess.run(
        [sys.executable, "-c", _FAULTS_CHILD], env=environment, capture_output=True, text=True, check=True
    ).stdout
    untuned, tuned = map(int, out.split())
    assert untuned > 100 * 128  # 100 blocks of 256 pages (25,700 measured)
    assert tuned < untuned / 50
