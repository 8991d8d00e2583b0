"""Benchmark: a sweep run serially against the same sweep on a local 2-worker Dask cluster.

Speed is reported, never asserted. Both runs go through `study.execution.sweep.run_sweep`, so the cluster
time includes what a user pays: task submission, each worker building its NLPs, streaming back.
"""

from __future__ import annotations

import os
import tempfile
import time
from pathlib import Path

import numpy as np

from ..study.config.sweep_file import Sweep, parse_sweep
from ..study.execution.sweep import run_sweep

#: The benchmark sweep: the worst cond(M) over a small workspace (its 9 corners, verified on a
#: 27-pose grid) at 4 scales x 300 starts = 1200 solves of about 7 ms each (active rows), about
#: 9 s of work serially, which reach the cluster as batches of about half a second
#: (execution.TASK_S). With 240 solves (3 s) the start-up each worker pays before its first
#: result (imports, building its NLPs: about 1 s, which the serial run pays once) held the
#: ratio to 1.58x.
SWEEP = {
    "name": "cluster_bench",
    "base": {
        "costs": ["worst_condition_number"],
        "variables": {
            "a1": {"lower": 0.5, "upper": 4.0},
            "a2": {"lower": 0.2, "upper": 4.0},
            "b1": {"lower": 0.5, "upper": 4.0},
            "b2": {"lower": 0.2, "upper": 4.0},
            "zp": {"lower": 0.5, "upper": 4.0},
        },
        "workspace": {
            "translation": {"z": [-0.1, 0.1]},
            "rotation_deg": {"roll": [-5, 5], "yaw": [-5, 5]},
            "verify": {"grid": 3},
        },
        "random_starts": {"count": 300, "seed": 0, "low": 0.6, "high": 2.0},
    },
    "grid": {"workspace.scale": [0.5, 1.0, 1.5, 2.0]},
}

#: Dask settings of the benchmark cluster (README: the same for `dask worker`): the workers'
#: statistical profiler samples the task thread's stack every 10 ms, which costs a busy core
#: about a tenth of its time when workers fill every core (1.6x instead of 1.8x here).
CLUSTER_CONFIG = {"distributed.worker.profile.enabled": False}


#: The engine's own cost per task: this many sleeps of SHORT_TASK_S each (no CPU, so other jobs
#: on the machine barely change what is measured), one per Dask task and in batches.
SHORT_TASKS, SHORT_TASK_S = 1000, 0.002


def _sleep(seconds: float) -> float:
    time.sleep(seconds)
    return seconds


def short_tasks(scheduler: str, count: int = SHORT_TASKS, seconds: float = SHORT_TASK_S) -> dict:
    """Wall time (s) of `count` sleeps of `seconds` on the cluster at `scheduler`, one per Dask
    task (execution task_s 0) and in batches (the default TASK_S)."""
    from ..study.execution.backends import TASK_S, map_tasks

    tasks = [(seconds,)] * count
    out = {"tasks": count, "task_s": seconds, "batch_s": TASK_S}
    for key, task_s in (("one_per_dask_task_s", 0.0), ("batched_s", TASK_S)):
        began = time.perf_counter()
        if len(dict(map_tasks(_sleep, tasks, scheduler=scheduler, task_s=task_s))) != count:
            raise RuntimeError("the cluster returned fewer results than tasks")
        out[key] = time.perf_counter() - began
    return out


def _cpu_s() -> float:
    """CPU time (user + system, s) of this process so far."""
    import resource

    usage = resource.getrusage(resource.RUSAGE_SELF)
    return usage.ru_utime + usage.ru_stime


def _without_times(frame):
    return frame.drop(columns=[c for c in frame.columns if c.endswith("time_s")])


def cluster_speedup(workers: int = 2, sweep: Sweep | None = None, progress: bool = True) -> dict:
    """Wall time of the sweep serially and on a local cluster of `workers` one-thread workers.

    Returns the JSON-ready entry: solves, median and min solve time (s, serial run), serial_s,
    cluster_s, speedup, identical_results (tables equal but for timings), short_tasks (the
    engine's cost per task, `short_tasks`), load_average (1-minute, before and after),
    serial_cpu_s, client_cpu_s and workers_cpu_s (CPU time of the serial run, and of the
    cluster run's client and of each worker).
    """
    import dask
    import pandas as pd
    from distributed import LocalCluster

    sweep = sweep or parse_sweep(SWEEP, "cluster benchmark")
    load_before = os.getloadavg()[0]  # other jobs on the machine: read the ratio against them
    with tempfile.TemporaryDirectory() as work:
        folder = Path(work)
        began, cpu = time.perf_counter(), _cpu_s()
        serial = run_sweep(sweep, folder / "serial", workers=1, progress=progress)
        serial_s, serial_cpu = time.perf_counter() - began, _cpu_s() - cpu
        # the workers are spawned with this configuration
        with (
            dask.config.set(CLUSTER_CONFIG),
            LocalCluster(
                n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None, host="127.0.0.1"
            ) as cluster,
        ):
            # CPU time of the workers and of this process: what the run needs of the cores,
            # whatever other jobs on the machine take from them
            from distributed import Client

            with Client(cluster.scheduler_address, set_as_default=False) as client:
                workers_before = client.run(_cpu_s)
                began, cpu = time.perf_counter(), _cpu_s()
                on_cluster = run_sweep(
                    sweep, folder / "cluster", scheduler=cluster.scheduler_address, progress=progress
                )
                cluster_s, client_cpu = time.perf_counter() - began, _cpu_s() - cpu
                workers_after = client.run(_cpu_s)
            workers_cpu = sorted(workers_after[w] - workers_before[w] for w in workers_after)
            engine = short_tasks(cluster.scheduler_address)
        tables = {}
        for name, outcome in (("serial", serial), ("cluster", on_cluster)):
            tables[name] = (
                _without_times(pd.read_parquet(outcome.solves_path)),
                _without_times(pd.read_parquet(outcome.points_path)),
            )
        identical = all(tables["serial"][i].equals(tables["cluster"][i]) for i in range(2))
    times = [r["wall_time_s"] for r in serial.records]
    return {
        "solves": len(serial.records),
        "grid_points": len(sweep.points),
        "cores": os.cpu_count(),
        "workers": workers,
        "median_solve_s": float(np.median(times)),
        "min_solve_s": float(np.min(times)),
        "serial_s": serial_s,
        "cluster_s": cluster_s,
        "speedup": serial_s / cluster_s,
        "identical_results": identical,
        "serial_cpu_s": serial_cpu,
        "client_cpu_s": client_cpu,
        "workers_cpu_s": workers_cpu,
        "short_tasks": engine,
        "load_average": [load_before, os.getloadavg()[0]],
    }


def format_cluster(entry: dict) -> str:
    return (
        f"sweep of {entry['solves']} solves ({entry['grid_points']} grid points; solve median"
        f" {1e3 * entry['median_solve_s']:.0f} ms, min {1e3 * entry['min_solve_s']:.0f} ms):"
        f" serial {entry['serial_s']:.1f} s, local Dask cluster of {entry['workers']} one-thread workers"
        f" {entry['cluster_s']:.1f} s on {entry['cores']} cores: {entry['speedup']:.2f}x;"
        f" identical results: {entry['identical_results']}" + _cpu_text(entry) + _short_tasks_text(entry)
    )


def _cpu_text(entry: dict) -> str:
    if "workers_cpu_s" not in entry:
        return ""
    workers = ", ".join(f"{s:.1f}" for s in entry["workers_cpu_s"])
    return (
        f"; CPU time: serial {entry['serial_cpu_s']:.1f} s, cluster workers {workers} s, client"
        f" {entry['client_cpu_s']:.1f} s; load average {entry['load_average'][0]:.1f} before,"
        f" {entry['load_average'][1]:.1f} after"
    )


def _short_tasks_text(entry: dict) -> str:
    short = entry.get("short_tasks")
    if not short:
        return ""
    return (
        f"; {short['tasks']} sleeps of {1e3 * short['task_s']:.0f} ms: one per Dask task"
        f" {short['one_per_dask_task_s']:.2f} s, in batches of about {short['batch_s']} s {short['batched_s']:.2f} s"
        f" (all cores busy: {short['tasks'] * short['task_s'] / entry['workers']:.2f} s)"
    )
