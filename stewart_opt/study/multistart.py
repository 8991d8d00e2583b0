"""Multistart: every cost from every start, serial, over a process pool or on a Dask cluster.

Each finished solve goes to DIR/runs.jsonl as it completes; results.json is rewritten
atomically at the end and on interruption, so no finished solve is lost. The backends are in
`execution`; `solve_task` is what every worker runs.
"""

from __future__ import annotations

import json
import os
import signal
from collections import OrderedDict
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from ..nlp.exchange import WorkspaceSolver
from ..nlp.problem import build_problem
from ..nlp.solve import Solver
from ..nlp.workspace_costs import WORKSPACE_COSTS
from .config import RunConfig, Start
from .execution import ClusterLost, Progress, check_scheduler, map_tasks, stop_on_signals
from .records import RESULTS_FILE, RUNS_FILE, RunDirectory, best_records, config_fingerprint, run_key

#: Use a process pool from this many solves on (below it the pool start-up is not worth it).
PARALLEL_FROM = 40


@dataclass(frozen=True)
class RunOutcome:
    records: list[dict]
    interrupted: bool
    skipped: int  # solves taken from runs.jsonl (--resume)


# Per process: the most recently used solvers, keyed by what defines the NLP. Tasks arrive as
# plain (unpickled) configs, so the key is the config's value, not its identity.
_SOLVERS: OrderedDict[str, Solver] = OrderedDict()
#: Solvers kept per process (a sweep visits its grid points one after the other).
SOLVER_CACHE_SIZE = 16
_NOT_IN_THE_NLP = ("name", "starts", "initial_guesses", "random_starts", "certify")


def _problem_key(config: RunConfig, cost: str) -> str:
    """What the NLP of `cost` depends on: the resolved config without its name and starts."""
    resolved = {k: v for k, v in config.to_dict().items() if k not in _NOT_IN_THE_NLP}
    return json.dumps([cost, resolved], sort_keys=True, default=str)


def _solver(config: RunConfig, cost: str) -> Solver:
    key = _problem_key(config, cost)
    if key in _SOLVERS:
        _SOLVERS.move_to_end(key)
        return _SOLVERS[key]
    if cost in WORKSPACE_COSTS:
        # costs over a workspace: the exchange method over its samples and verify grid
        _SOLVERS[key] = WorkspaceSolver.from_config(config, cost)
    else:
        problem = build_problem(cost, config.variables, config.three_points, config.gauge)
        _SOLVERS[key] = Solver(problem, config.ipopt)
    while len(_SOLVERS) > SOLVER_CACHE_SIZE:
        _SOLVERS.popitem(last=False)
    return _SOLVERS[key]


def solve_task(config: RunConfig, cost: str, start: Start) -> dict:
    """One solve as its results.json record (solvers are built once per process and cost)."""
    record = _solver(config, cost).solve(start.design, start.name).to_json()
    if config.certify is not None and cost in WORKSPACE_COSTS and record.get("success"):
        from .certification import certify_record

        record.update(certify_record(config, record["design"]))
    return record


def tasks(config: RunConfig) -> list[tuple[int, str, Start]]:
    """(index, cost, start) for every cost and start, in results order (cost-major)."""
    return [(i, cost, start) for i, (cost, start) in enumerate((c, s) for c in config.costs for s in config.starts)]


def default_workers(n_tasks: int) -> int:
    return min(os.cpu_count() or 1, 8) if n_tasks >= PARALLEL_FROM else 1


def results_payload(config: RunConfig, records: list[dict]) -> dict:
    """The results.json document: resolved config and the runs in task order."""
    order = {(cost, start.name): i for i, cost, start in tasks(config)}
    runs = sorted(records, key=lambda r: order.get(run_key(r), len(order)))
    best = best_records(runs, list(config.costs))
    resolved = config.to_dict()
    return {"fingerprint": config_fingerprint(resolved), "config": resolved, "best": best, "runs": runs}


def run(
    config: RunConfig,
    out_dir: Path,
    resume: bool = False,
    workers: int | None = None,
    progress: bool = True,
    on_record: Callable[[dict], None] | None = None,
    scheduler: str | None = None,
    force_new: bool = False,
    retry_failed: bool = False,
) -> RunOutcome:
    """Solve every cost from every start; records land in out_dir/runs.jsonl as they finish.

    workers: local processes [all cores from PARALLEL_FROM solves on]; scheduler: a Dask
    scheduler address (tcp://host:port), then every solve is a task on that cluster.
    With resume, solves already in runs.jsonl are kept and skipped. SIGINT/SIGTERM stop the
    run cleanly: results.json then holds every finished solve and `interrupted` is True.
    The out directory is locked for the run (records.DirectoryBusy if another run holds it);
    resuming results of a different config is a ConfigError unless force_new starts over.
    retry_failed (with resume): the solves that did not succeed are solved again (their old
    records stay in runs.jsonl, the newer record of a start is the one kept).
    """
    out_dir = Path(out_dir)
    check_scheduler(scheduler)  # a bad address fails here, before the out directory is touched
    directory = RunDirectory(out_dir, config_fingerprint(config.to_dict()), resume=resume, force_new=force_new)
    known = {run_key(r): r for r in directory.records if not retry_failed or r.get("success")}
    wanted = {(cost, start.name) for _, cost, start in tasks(config)}
    records = [r for key, r in known.items() if key in wanted]
    todo = [t for t in tasks(config) if (t[1], t[2].name) not in known]
    workers = default_workers(len(todo)) if workers is None else max(1, workers)
    log = directory.log
    failed = sum(not r.get("success") for r in records)
    bar = Progress(len(wanted), config.name, progress, initial=len(records), failed=failed)
    with stop_on_signals() as stop:
        results = map_tasks(solve_task, [(config, cost, start) for _, cost, start in todo], workers, scheduler, stop)
        try:
            for _, record in results:
                records.append(record)
                log.append(record)
                bar.step(record["success"])
                if on_record:
                    on_record(record)
        except KeyboardInterrupt:
            stop.request(signal.SIGINT)
        except ClusterLost as error:
            where = f"the {len(records)} finished solves are in {out_dir / RUNS_FILE} and {out_dir / RESULTS_FILE}"
            raise ClusterLost(f"{error}; {where}, --resume completes the rest") from None
        finally:
            results.close()  # ends the workers of an interrupted run
            bar.close()
            try:
                directory.write_results(results_payload(config, records))
            finally:
                directory.release()
    return RunOutcome(records, bool(stop) and len(records) < len(wanted), len(known))
