"""Running a sweep: every grid point x cost x start one task, mapped over the execution backends.

The sweep file's schema: study/config/sweep_file.py.

Output in DIR: sweep.json (the grid, its first resolved point and the fingerprint of all), solves.jsonl (each solve
as it finishes, with the fingerprint; what --resume keeps of it: study/records/sweep_log.py),
solves.parquet (one row per solve), points.parquet (one row per grid point and cost: the best
verified value and its design; written by study/records/sweep_tables.py).
"""

from __future__ import annotations

import contextlib
import fcntl
import json
import signal
import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from ..config.sweep_file import Sweep
from ..errors import ConfigError
from ..records.run_records import LOCK_FILE, DirectoryBusy, write_json_atomic
from ..records.sweep_log import SOLVES_LOG, Resumed, SolvesLog, logged_fingerprint, resumable, solve_key
from ..records.sweep_tables import naming_the_file, write_tables
from .backends import ClusterLost, Progress, check_scheduler, map_tasks, stop_on_signals
from .multistart import default_workers, solve_task

SWEEP_FILE = "sweep.json"


@dataclass(frozen=True)
class SweepOutcome:
    records: list[dict]  # every finished solve, with its grid point
    interrupted: bool
    skipped: int  # solves taken from solves.jsonl (--resume)
    solves_path: Path
    points_path: Path
    invalid: int = 0  # lines of solves.jsonl skipped as invalid or foreign (--resume)
    refuted: int = 0  # resumed successes the SVD did not confirm, solved again


def _check_resume(sweep: Sweep, out_dir: Path) -> None:
    path = out_dir / SWEEP_FILE
    if path.exists():
        try:
            previous = json.loads(path.read_text()).get("fingerprint")
        except (ValueError, AttributeError):
            previous = None
    else:
        # sweep.json lost: the log's own fingerprint says whose solves these are
        previous = logged_fingerprint(out_dir)
        if previous is None:
            return
    if previous != sweep.fingerprint():
        raise ConfigError(
            sweep.source,
            "",
            f"{out_dir} holds a different sweep; resume it with its own sweep file or use another --out",
        )


def run_sweep(
    sweep: Sweep,
    out_dir: Path,
    resume: bool = False,
    workers: int | None = None,
    scheduler: str | None = None,
    progress: bool = True,
    on_record: Callable[[dict], None] | None = None,
) -> SweepOutcome:
    """Run every task of the sweep; each solve lands in DIR/solves.jsonl as it finishes.

    The tables are written at the end and on interruption (SIGINT/SIGTERM: the solves in flight
    finish, then it stops). With resume, finished solves of the same sweep are kept and skipped;
    a different sweep in DIR is a ConfigError.
    """
    out_dir = Path(out_dir)
    check_scheduler(scheduler)  # a bad address fails here, before the out directory is touched
    out_dir.mkdir(parents=True, exist_ok=True)
    with _locked(out_dir):
        return _run_sweep(sweep, out_dir, resume, workers, scheduler, progress, on_record)


@contextlib.contextmanager
def _locked(out_dir: Path):
    """Hold DIR's lock for the block; DirectoryBusy if another run or sweep holds it."""
    with open(out_dir / LOCK_FILE, "a") as lock:
        try:
            fcntl.flock(lock.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise DirectoryBusy(f"{out_dir}: another run is writing into this directory") from None
        try:
            yield
        finally:
            fcntl.flock(lock.fileno(), fcntl.LOCK_UN)


def _run_sweep(sweep, out_dir, resume, workers, scheduler, progress, on_record) -> SweepOutcome:
    if resume:
        _check_resume(sweep, out_dir)
    all_tasks = sweep.tasks()
    wanted = {(point, cost, start.name) for point, cost, start in all_tasks}
    resumed = resumable(sweep, out_dir) if resume else Resumed([], 0, 0)
    if resumed.invalid or resumed.refuted:
        print(
            f"{out_dir / SOLVES_LOG}: skipped {resumed.invalid} invalid or foreign records,"
            f" {resumed.refuted} successes the SVD does not confirm (solved again)",
            file=sys.stderr,
        )
    known = {solve_key(r): r for r in resumed.records}
    records = [r for key, r in known.items() if key in wanted]
    todo = [t for t in all_tasks if (t[0], t[1], t[2].name) not in known]
    logged = [len(known)]  # solves in solves.jsonl: what a failed write leaves behind

    def kept() -> str:
        if not logged[0]:
            return "no solve had finished"
        return f"the {logged[0]} finished solves are in {out_dir / SOLVES_LOG}, --resume completes the rest"

    with naming_the_file(out_dir / SWEEP_FILE, kept):
        write_json_atomic(out_dir / SWEEP_FILE, {"fingerprint": sweep.fingerprint(), "sweep": sweep.to_dict()})
    workers = default_workers(len(todo)) if workers is None else max(1, workers)
    with naming_the_file(out_dir / SOLVES_LOG, kept):
        log = SolvesLog(out_dir / SOLVES_LOG, sweep.fingerprint(), fresh=not resume)
    bar = Progress(
        len(wanted), sweep.name, progress, initial=len(records), failed=sum(not r.get("success") for r in records)
    )
    points = {p.index: p for p in sweep.points}
    with stop_on_signals() as stop:
        results = map_tasks(
            solve_task, [(points[i].config, cost, start) for i, cost, start in todo], workers, scheduler, stop
        )
        try:
            for index, record in results:
                point = todo[index][0]
                record = {"point": point, "grid": points[point].values, **record}
                records.append(record)
                with naming_the_file(out_dir / SOLVES_LOG, kept):
                    log.append(record)
                logged[0] += 1
                bar.step(bool(record.get("success")))
                if on_record:
                    on_record(record)
        except KeyboardInterrupt:
            stop.request(signal.SIGINT)
        except ClusterLost as error:
            where = f"the {len(records)} finished solves are in {out_dir / SOLVES_LOG}"
            raise ClusterLost(f"{error}; {where}, --resume completes the rest") from None
        finally:
            with stop.hold():  # a second Ctrl-C must not lose the tables of the solves kept
                results.close()
                bar.close()
                log.close()
                with naming_the_file(None, kept):
                    solves_path, points_path = write_tables(sweep, records, out_dir)
    return SweepOutcome(
        records,
        bool(stop) and len(records) < len(wanted),
        len(known),
        solves_path,
        points_path,
        resumed.invalid,
        resumed.refuted,
    )
