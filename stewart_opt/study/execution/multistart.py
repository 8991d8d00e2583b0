"""Multistart: every cost from every start, serial, over a process pool or on a Dask cluster.

Each finished solve goes to DIR/runs.jsonl as it completes; results.json is rewritten
atomically at the end and on interruption, so no finished solve is lost (a run without a
folder keeps its records in memory only). The backends are in
`execution`; `solve_task` is what every worker runs.
"""

from __future__ import annotations

import json
import os
import signal
import sys
from collections import OrderedDict
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path

from ...nlp.costs import WORKSPACE_COSTS
from ...nlp.problems import build_problem
from ...nlp.solvers import Solver
from ...nlp.workspace import WorkspaceSolver
from ..config.run_config import RunConfig, Start
from ..records.resume_check import Resumed, resumed_records
from ..records.run_records import RESULTS_FILE, RUNS_FILE, RunDirectory, best_records, config_fingerprint, run_key
from .backends import ClusterLost, Progress, check_scheduler, map_tasks, stop_on_signals

#: Use a process pool from this many solves on (below it the pool start-up is not worth it).
PARALLEL_FROM = 40


@dataclass(frozen=True)
class RunOutcome:
    """What a run returns.

    records: one results.json record per solve (cost, start), as in DIR/runs.jsonl: design in
        design units, objective the cost's SVD value, success, status, failure, ...
    interrupted: SIGINT or SIGTERM stopped the run before every solve finished.
    skipped: solves resumed from DIR/runs.jsonl (not solved again).
    refuted: resumed successes that the SVD (or a new certification) did not confirm, solved
        (or certified) again.
    invalid: lines of DIR/runs.jsonl skipped: not a record of this config.
    out_dir: where the files are; None for a run kept in memory.
    moved_to: where a previous run's files were moved (force), else None.
    """

    records: list[dict]
    interrupted: bool
    skipped: int
    refuted: int = 0
    invalid: int = 0
    out_dir: Path | None = None
    moved_to: Path | None = None

    def __repr__(self) -> str:
        succeeded = sum(1 for r in self.records if r.get("success"))
        where = "in memory" if self.out_dir is None else str(self.out_dir)
        stopped = ", interrupted" if self.interrupted else ""
        return (
            f"RunOutcome({len(self.records)} solves, {succeeded} succeeded, {self.skipped} resumed, "
            f"{self.refuted} refuted, {self.invalid} lines skipped, {where}{stopped})"
        )


class _InMemory:
    """Stands in for a RunDirectory (and its log) when a run writes no files."""

    moved_to = None

    def __init__(self, fingerprint: str):
        self.fingerprint, self.log = fingerprint, self

    def append(self, record: dict) -> None:
        record["fingerprint"] = self.fingerprint  # as the file's records are stamped

    def write_results(self, payload: dict) -> None:
        pass

    def release(self) -> None:
        pass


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
        from ..records.certification import certify_record, merged

        record = merged(record, certify_record(config, record["design"]))  # one non_finite list for both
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


def _resumed(config: RunConfig, directory, retry_failed: bool) -> Resumed:
    """The checked records of a resumed run (`resume_check`), said on stderr when lines were left out."""
    resumed = resumed_records(config, directory.fingerprint, directory.lines, directory.broken)
    runs = directory.directory / RUNS_FILE
    if resumed.invalid:
        print(f"{runs}: skipped {resumed.invalid} invalid or foreign records", file=sys.stderr)
    if resumed.refuted:
        print(
            f"{runs}: successes not confirmed at their design by the SVD or a new certification: "
            f"{resumed.refuted}, solved or certified again",
            file=sys.stderr,
        )
    for record in resumed.corrected:
        directory.log.append(record)  # the newer line of a start is the one a later resume keeps
    if retry_failed:
        return replace(resumed, records=[r for r in resumed.records if r.get("success")])
    return resumed


def _open(config: RunConfig, out_dir: Path | None, resume: bool, force: bool):
    """The run's directory (locked, previous results checked), or a stand-in for a run in memory."""
    fingerprint = config_fingerprint(config.to_dict())
    if out_dir is None:
        if resume:
            raise ValueError("resume needs an out_dir to resume from")
        return _InMemory(fingerprint)
    directory = RunDirectory(out_dir, fingerprint, resume=resume, force=force)
    if directory.moved_to is not None:
        print(f"{out_dir}: the previous results were moved to {directory.moved_to}", file=sys.stderr)
    return directory


def run(
    config: RunConfig,
    out_dir: Path | None = None,
    resume: bool = False,
    workers: int | None = None,
    progress: bool = True,
    on_record: Callable[[dict], None] | None = None,
    scheduler: str | None = None,
    force: bool = False,
    retry_failed: bool = False,
    force_new: bool = False,
) -> RunOutcome:
    """Solve every cost from every start; records land in out_dir/runs.jsonl as they finish.

    out_dir None: nothing is written, the records are only returned. workers: local processes
    [all cores from PARALLEL_FROM solves on]; scheduler: a Dask scheduler address
    (tcp://host:port), then every solve is a task on that cluster. With resume, the solves in
    runs.jsonl that pass `resume_check` are kept and skipped (lines that do not are counted,
    successes it refutes solved again). SIGINT/SIGTERM stop the run cleanly: results.json then
    holds every finished solve and `interrupted` is True. The out directory is locked for the run
    (records.DirectoryBusy if another run holds it). Results already in it are never replaced:
    without resume they are records.ResultsExist, resuming another config's is a ConfigError,
    unless force (force_new: its older name) moves them aside (`records.move_aside`).
    retry_failed (with resume): the solves that did not succeed are solved again (their old
    records stay in runs.jsonl, the newer record of a start is the one kept).
    """
    out_dir = None if out_dir is None else Path(out_dir)
    check_scheduler(scheduler)  # a bad address fails here, before the out directory is touched
    directory = _open(config, out_dir, resume, force or force_new)
    try:
        resumed = _resumed(config, directory, retry_failed) if resume else Resumed([], 0, 0, [])
    except BaseException:
        directory.release()
        raise
    known = {run_key(r): r for r in resumed.records}
    records = list(known.values())
    todo = [t for t in tasks(config) if (t[1], t[2].name) not in known]
    wanted = len(records) + len(todo)
    workers = default_workers(len(todo)) if workers is None else max(1, workers)
    failed = sum(not r.get("success") for r in records)
    bar = Progress(wanted, config.name, progress, initial=len(records), failed=failed)
    with stop_on_signals() as stop:
        results = map_tasks(solve_task, [(config, cost, start) for _, cost, start in todo], workers, scheduler, stop)
        try:
            for _, record in results:
                records.append(record)
                directory.log.append(record)
                bar.step(record["success"])
                if on_record:
                    on_record(record)
        except KeyboardInterrupt:
            stop.request(signal.SIGINT)
        except ClusterLost as error:
            raise ClusterLost(f"{error}; the {len(records)} {_where(out_dir)}, --resume completes the rest") from None
        except OSError as error:
            error.add_note(_where(out_dir))  # a full disk or `ulimit -f`: say where the work is
            raise
        finally:
            results.close()  # ends the workers of an interrupted run
            bar.close()
            try:
                directory.write_results(results_payload(config, records))
            except OSError as error:
                error.add_note(_where(out_dir, RUNS_FILE))
                raise
            finally:
                directory.release()
    return RunOutcome(
        records,
        bool(stop) and (len(records) < wanted or any(map(_certification_interrupted, records))),
        len(known),
        resumed.refuted,
        resumed.invalid,
        out_dir,
        directory.moved_to,
    )


def _certification_interrupted(record: dict) -> bool:
    """Whether a signal ended this record's certification (its bounds hold, looser than asked)."""
    certified = record.get("certified")
    return isinstance(certified, dict) and certified.get("status") == "interrupted"


def _where(out_dir: Path | None, *names: str) -> str:
    """Where the finished solves are: out_dir's files `names` [runs.jsonl and results.json]."""
    if out_dir is None:
        return "finished solves were kept in memory only"
    names = names or (RUNS_FILE, RESULTS_FILE)
    return "finished solves are in " + " and ".join(str(out_dir / name) for name in names)
