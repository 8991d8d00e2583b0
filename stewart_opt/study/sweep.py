"""Running a sweep: every grid point x cost x start one task, mapped over the execution backends.

The sweep file's schema: study/config/sweep_file.py.

Output in DIR: sweep.json (the grid, its first resolved point and the fingerprint of all), solves.jsonl (each solve
as it finishes, with the fingerprint; what --resume keeps of it: study/sweep_log.py),
solves.parquet (one row per solve), points.parquet (one row per grid point and cost: the best
verified value and its design).
"""

from __future__ import annotations

import contextlib
import errno
import fcntl
import json
import math
import os
import signal
import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..model.design import DESIGN_NAMES
from .config.sweep_file import Sweep
from .errors import ConfigError
from .execution import ClusterLost, Progress, check_scheduler, map_tasks, stop_on_signals
from .multistart import default_workers, solve_task
from .records import LOCK_FILE, DirectoryBusy, write_json_atomic
from .sweep_log import SOLVES_LOG, Resumed, SolvesLog, logged_fingerprint, resumable

SWEEP_FILE, SOLVES_TABLE, POINTS_TABLE = "sweep.json", "solves.parquet", "points.parquet"


@dataclass(frozen=True)
class SweepOutcome:
    records: list[dict]  # every finished solve, with its grid point
    interrupted: bool
    skipped: int  # solves taken from solves.jsonl (--resume)
    solves_path: Path
    points_path: Path
    invalid: int = 0  # lines of solves.jsonl skipped as invalid or foreign (--resume)
    refuted: int = 0  # resumed successes the SVD did not confirm, solved again


def solve_key(record: dict) -> tuple[int, str, str]:
    """Identity of a solve in a sweep: (grid point, cost, start name)."""
    return int(record["point"]), record["cost"], record["start"]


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


def _column_value(value):
    """A grid value as a table cell: scalars as they are, lists and mappings as their JSON text."""
    return value if isinstance(value, (int, float, str, bool)) or value is None else json.dumps(value)


def _sense(cost: str) -> str:
    from ..nlp.costs import COSTS, WORKSPACE_COSTS

    if cost in COSTS:
        return "min" if COSTS[cost].sense == "minimise" else "max"
    return WORKSPACE_COSTS[cost]


def _verified(record: dict):
    verified = record.get("verified_objective")
    return record.get("objective") if verified is None else verified


def solves_frame(sweep: Sweep, records: list[dict]):
    """pandas DataFrame, one row per solve in task order: point, the grid columns, cost, start,
    status, success, objective, verified_objective, a1..zp (design), wall_time_s, then the
    other scalars of the record and, for workspace costs, workspace.* (its indices at the design:
    workspace.worst_cond_M, workspace.max_stroke_ratio, ...)."""
    import pandas as pd

    order = {(p, c, s.name): i for i, (p, c, s) in enumerate(sweep.tasks())}
    rows = []
    for record in sorted(records, key=lambda r: order.get(solve_key(r), len(order))):
        row = {"point": record["point"]}
        row.update({key: _column_value(value) for key, value in record["grid"].items()})
        row.update(
            {
                "cost": record["cost"],
                "start": record["start"],
                "status": record.get("status"),
                "success": bool(record.get("success")),
                "objective": record.get("objective"),
                "verified_objective": _verified(record),
            }
        )
        row.update({name: (record.get("design") or {}).get(name) for name in DESIGN_NAMES})
        row["wall_time_s"] = record.get("wall_time_s")
        for key, value in record.items():
            if key not in row and key not in ("grid", "fingerprint") and isinstance(value, (int, float, str, bool)):
                row[key] = value
        # a workspace solve's indices at its design (worst_cond_M, max_stroke_ratio, ...)
        for key, value in (record.get("workspace") or {}).items():
            if isinstance(value, (int, float, str, bool)):
                row[f"workspace.{key}"] = value
        rows.append(row)
    columns = ["point", *sweep.keys, "cost", "start", "status", "success", "objective", "verified_objective"]
    frame = pd.DataFrame(rows) if rows else pd.DataFrame(columns=[*columns, *DESIGN_NAMES, "wall_time_s"])
    for name in ("objective", "verified_objective", *DESIGN_NAMES, "wall_time_s"):
        frame[name] = pd.to_numeric(frame[name], errors="coerce").astype(float)
    return frame


def points_frame(sweep: Sweep, solves):
    """pandas DataFrame, one row per grid point and cost: point, the grid columns, cost, sense,
    solves, succeeded, best (the best verified value over the successful solves, NaN if none),
    best_start, and the best solve's design a1..zp and other numeric columns.

    Grouped, not filtered per point: time and memory grow with points + solves (a 20,000-point
    grid took a minute per write when each point scanned every solve)."""
    import pandas as pd

    numeric = [c for c in solves.columns if c not in ("point", "success") and pd.api.types.is_numeric_dtype(solves[c])]
    numeric = [c for c in numeric if c not in sweep.keys and c != "verified_objective"]
    senses: dict[str, str] = {}
    rows = []
    for point in sweep.points:
        grid = {k: _column_value(v) for k, v in point.values.items()}
        for cost in point.config.costs:
            sense = senses.setdefault(cost, _sense(cost))
            rows.append({"point": point.index, **grid, "cost": cost, "sense": sense})
    frame = pd.DataFrame(rows)
    if not len(solves):
        return frame.assign(solves=0, succeeded=0, best=math.nan, best_start=None)
    keys = ["point", "cost"]
    success = solves["success"].astype(bool)
    counts = pd.DataFrame(
        {"solves": solves.groupby(keys).size(), "succeeded": success.groupby([solves["point"], solves["cost"]]).sum()}
    ).reset_index()
    good = solves[success & solves["verified_objective"].notna()]
    picks = []
    for sense, part in good.groupby(good["cost"].map(lambda c: senses.get(c) or _sense(c))):
        values = part.groupby(keys, sort=False)["verified_objective"]
        # the first best solve of each point and cost, in task order (as idxmin/idxmax give)
        picks.append(part.loc[values.idxmin() if sense == "min" else values.idxmax()])
    best_columns = ["best", "best_start", *numeric]
    if picks:
        best = pd.concat(picks)[[*keys, "verified_objective", "start", *numeric]]
        best = best.rename(columns={"verified_objective": "best", "start": "best_start"})
    else:
        best = pd.DataFrame(columns=[*keys, *best_columns])
    frame = frame.merge(counts, on=keys, how="left").merge(best, on=keys, how="left")
    frame["solves"] = frame["solves"].fillna(0).astype(int)
    frame["succeeded"] = frame["succeeded"].fillna(0).astype(int)
    frame["best"] = frame["best"].astype(float)
    return frame


def non_dominated(values, senses) -> np.ndarray:
    """Mask (n,) of the rows of `values` (n, k) that no other row dominates; senses: k of min/max.

    A row dominates another when it is at least as good in every column and better in one.
    NaN rows are never on the front.
    """
    values = np.asarray(values, dtype=float)
    signs = np.array([1.0 if s == "min" else -1.0 for s in senses])
    costs = values * signs
    finite = np.all(np.isfinite(costs), axis=1)
    mask = finite.copy()
    for i in np.flatnonzero(finite):
        others = costs[finite]
        dominated = np.all(others <= costs[i], axis=1) & np.any(others < costs[i], axis=1)
        mask[i] = not dominated.any()
    return mask


@contextlib.contextmanager
def naming_the_file(path: Path | None, kept: Callable[[], str] | None = None):
    """An OSError in the block names `path` when it names no file (a failed write() does not),
    reads as ENOSPC when its text says so (pyarrow's errors), and carries a note saying where
    the finished solves are (`kept()`)."""
    try:
        yield
    except OSError as error:
        code = error.errno or (errno.ENOSPC if "No space left" in str(error) else None)
        if (error.filename is None and path is not None) or code != error.errno:
            named = OSError(code, error.strerror or str(error), str(path) if path else error.filename)
            named.__notes__ = list(getattr(error, "__notes__", []))
            error = named
        if kept is not None and not getattr(error, "__notes__", None):
            error.add_note(kept())
        raise error from None


def write_tables(sweep: Sweep, records: list[dict], out_dir: Path) -> tuple[Path, Path]:
    """Write DIR/solves.parquet and DIR/points.parquet (each atomically); their paths."""
    solves = solves_frame(sweep, records)
    points = points_frame(sweep, solves)
    paths = []
    for frame, name in ((solves, SOLVES_TABLE), (points, POINTS_TABLE)):
        path = Path(out_dir) / name
        temporary = path.with_name(f".{name}.tmp")
        with naming_the_file(path):
            try:
                frame.to_parquet(temporary, index=False)
                os.replace(temporary, path)
            except BaseException:
                with contextlib.suppress(OSError):
                    temporary.unlink()  # a torn temporary file is no table
                raise
        paths.append(path)
    return paths[0], paths[1]
