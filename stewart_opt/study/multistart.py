"""Multistart: every cost from every start, serial or over a process pool, with a progress bar.

Each finished solve goes to DIR/runs.jsonl at once; results.json is rewritten atomically at
the end and on interruption, so no finished solve is lost.
"""

from __future__ import annotations

import multiprocessing
import os
import signal
import sys
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path

from ..nlp.problem import build_problem
from ..nlp.solve import Solver
from .config import RunConfig, Start
from .records import RESULTS_FILE, RunLog, read_runs, run_key, write_json_atomic

#: Use a process pool from this many solves on (below it the pool start-up is not worth it).
PARALLEL_FROM = 40


@dataclass(frozen=True)
class RunOutcome:
    records: list[dict]
    interrupted: bool
    skipped: int  # solves taken from runs.jsonl (--resume)


# Per process: the config being run and its solvers (IPOPT instances are built once per cost).
_SOLVERS: tuple[RunConfig | None, dict[str, Solver]] = (None, {})
_CONFIG: RunConfig | None = None


def _solver(config: RunConfig, cost: str) -> Solver:
    global _SOLVERS
    if _SOLVERS[0] is not config:
        _SOLVERS = (config, {})
    solvers = _SOLVERS[1]
    if cost not in solvers:
        problem = build_problem(cost, config.variables, config.three_points, config.gauge)
        solvers[cost] = Solver(problem, config.ipopt)
    return solvers[cost]


def solve_task(config: RunConfig, cost: str, start: Start) -> dict:
    """One solve as its results.json record (solvers are built once per process and cost)."""
    return _solver(config, cost).solve(start.design, start.name).to_json()


def _worker_init(config: RunConfig) -> None:
    global _CONFIG
    _CONFIG = config
    # the parent handles Ctrl-C; workers just get terminated
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)


def _worker_solve(task: tuple[int, str, Start]) -> tuple[int, dict]:
    index, cost, start = task
    return index, solve_task(_CONFIG, cost, start)


def tasks(config: RunConfig) -> list[tuple[int, str, Start]]:
    """(index, cost, start) for every cost and start, in results order (cost-major)."""
    return [(i, cost, start) for i, (cost, start) in enumerate((c, s) for c in config.costs for s in config.starts)]


def default_workers(n_tasks: int) -> int:
    return min(os.cpu_count() or 1, 8) if n_tasks >= PARALLEL_FROM else 1


def _iterate(config: RunConfig, todo: list, workers: int) -> Iterator[tuple[int, dict]]:
    if workers <= 1:
        for index, cost, start in todo:
            yield index, solve_task(config, cost, start)
        return
    context = multiprocessing.get_context("fork" if sys.platform != "win32" else "spawn")
    pool = context.Pool(workers, initializer=_worker_init, initargs=(config,))
    try:
        yield from pool.imap_unordered(_worker_solve, todo, chunksize=max(1, len(todo) // (8 * workers)))
        pool.close()
    finally:
        pool.terminate()
        pool.join()


class _Progress:
    """A one-line progress bar on stderr, shown only on a terminal."""

    def __init__(self, total: int, enabled: bool):
        self.total, self.done, self.enabled = total, 0, enabled and sys.stderr.isatty()

    def step(self, label: str) -> None:
        self.done += 1
        if self.enabled:
            width = 30
            filled = width * self.done // max(self.total, 1)
            sys.stderr.write(f"\r[{'#' * filled}{'.' * (width - filled)}] {self.done}/{self.total} {label:<40.40}")
            sys.stderr.flush()

    def close(self) -> None:
        if self.enabled:
            sys.stderr.write("\n")


def results_payload(config: RunConfig, records: list[dict]) -> dict:
    """The results.json document: resolved config and the runs in task order."""
    order = {(cost, start.name): i for i, cost, start in tasks(config)}
    runs = sorted(records, key=lambda r: order.get(run_key(r), len(order)))
    return {"config": config.to_dict(), "runs": runs}


def run(
    config: RunConfig,
    out_dir: Path,
    resume: bool = False,
    workers: int | None = None,
    progress: bool = True,
    on_record: Callable[[dict], None] | None = None,
) -> RunOutcome:
    """Solve every cost from every start; records land in out_dir/runs.jsonl as they finish.

    With resume, solves already in runs.jsonl are kept and skipped. SIGINT/SIGTERM stop the
    run cleanly: results.json then holds every finished solve and `interrupted` is True.
    """
    out_dir = Path(out_dir)
    known = {run_key(r): r for r in read_runs(out_dir)} if resume else {}
    wanted = {(cost, start.name) for _, cost, start in tasks(config)}
    records = [r for key, r in known.items() if key in wanted]
    todo = [t for t in tasks(config) if (t[1], t[2].name) not in known]
    workers = default_workers(len(todo)) if workers is None else max(1, workers)
    log = RunLog(out_dir, fresh=not resume)
    bar = _Progress(len(todo), progress)
    stop_requested = []

    def stop(signum, frame):
        # The solve in progress takes milliseconds: let it finish and land, then stop. Raising
        # here would be swallowed by CasADi's own interrupt check and end that solve as failed.
        # A second signal stops at once.
        if stop_requested:
            raise KeyboardInterrupt
        stop_requested.append(signum)

    previous = {sig: signal.signal(sig, stop) for sig in (signal.SIGINT, signal.SIGTERM)}
    results = _iterate(config, todo, workers)
    try:
        for _, record in results:
            records.append(record)
            log.append(record)
            bar.step(f"{record['cost']} {record['start']}")
            if on_record:
                on_record(record)
            if stop_requested:
                break
    except KeyboardInterrupt:
        stop_requested.append(signal.SIGINT)
    finally:
        results.close()  # terminates the pool, if any
        for sig, handler in previous.items():
            signal.signal(sig, handler)
        bar.close()
        log.close()
        write_json_atomic(out_dir / RESULTS_FILE, results_payload(config, records))
    return RunOutcome(records, bool(stop_requested), len(known))
