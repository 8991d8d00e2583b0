"""Result files of a run: runs.jsonl (one line per finished solve, flushed as it lands) and
results.json (written atomically: temporary file, then rename).

Both carry the fingerprint of the resolved config, so a resumed run only ever keeps solves of
the same config. `RunDirectory` holds an out directory for the length of one run: an exclusive
lock (a second run into it is refused at once), the lines of a resumed run (checked by
`resume_check`), a repaired torn last line, and the results of a previous run, which a fresh run
never replaces: it is refused, or with `force` moves them aside into a folder of their own.
"""

from __future__ import annotations

import errno
import fcntl
import hashlib
import json
import math
import os
import signal
import tempfile
import time
from pathlib import Path

from ..errors import ConfigError

RUNS_FILE = "runs.jsonl"
RESULTS_FILE = "results.json"
LOCK_FILE = ".lock"
#: Mode of every file written (rw-r--r--): results are meant to be read by others.
FILE_MODE = 0o644
DESIGN_KEYS = ("a1", "a2", "b1", "b2", "zp")


class DirectoryBusy(RuntimeError):
    """Another run holds the out directory's lock."""


def run_key(record: dict) -> tuple[str, str]:
    """Identity of a solve in a run: (cost, start name)."""
    return record["cost"], record["start"]


def config_fingerprint(resolved: dict) -> str:
    """SHA-256 (hex, 16 digits) of a resolved config dict, independent of key order."""
    text = json.dumps(resolved, sort_keys=True, separators=(",", ":"), default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def finite_number(value) -> bool:
    """Whether a JSON value is a finite number as a float holds it (not a bool, not an integer
    beyond the floats, which JSON may carry: 1 followed by 400 zeros)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return False
    try:
        return math.isfinite(value)
    except OverflowError:
        return False


def valid_record(record, fingerprint: str | None = None) -> bool:
    """Whether `record` is a solve record this toolbox wrote (and, given a fingerprint, of that config)."""
    if not isinstance(record, dict):
        return False
    if fingerprint is not None and record.get("fingerprint") != fingerprint:
        return False
    if not all(isinstance(record.get(key), str) for key in ("cost", "start", "status")):
        return False
    if not isinstance(record.get("success"), bool):
        return False
    design = record.get("design")
    if not isinstance(design, dict) or set(design) != set(DESIGN_KEYS):
        return False
    if not all(finite_number(v) and v >= 0 for v in design.values()):
        return False
    objective = record.get("objective")
    if objective is not None and not finite_number(objective):
        return False
    # a success is only ever recorded with its value
    return not (record["success"] and objective is None)


def _parse_lines(text: str) -> tuple[list, int]:
    """(parsed JSON values, count of lines that are not JSON)."""
    values, broken = [], 0
    for line in text.splitlines():
        if not line.strip():
            continue
        try:
            values.append(json.loads(line))
        except (json.JSONDecodeError, RecursionError):  # not JSON, or nested too deeply to read
            broken += 1
    return values, broken


def read_runs(directory: Path) -> list[dict]:
    """Valid records in DIR/runs.jsonl (any config); lines that are not records are skipped."""
    path = Path(directory) / RUNS_FILE
    if not path.exists():
        return []
    values, _ = _parse_lines(path.read_text(errors="replace"))
    return [v for v in values if valid_record(v)]


def read_runs_checked(directory: Path, fingerprint: str) -> tuple[list[dict], int]:
    """(records of the config with this fingerprint, count of lines skipped as invalid or foreign)."""
    path = Path(directory) / RUNS_FILE
    if not path.exists():
        return [], 0
    values, broken = _parse_lines(path.read_text(errors="replace"))
    records = [v for v in values if valid_record(v, fingerprint)]
    return records, broken + len(values) - len(records)


def repair_torn_line(path: Path) -> bool:
    """Cut a last line without its newline (a kill or a full disk mid-write); True if one was cut."""
    path = Path(path)
    if not path.exists() or path.stat().st_size == 0:
        return False
    with open(path, "rb+") as file:
        file.seek(-1, os.SEEK_END)
        if file.read(1) == b"\n":
            return False
        file.seek(0)
        data = file.read()
        file.truncate(data.rfind(b"\n") + 1)
    return True


def _fingerprint_on_disk(directory: Path) -> str | None:
    """The fingerprint the directory's results were written with (results.json, else runs.jsonl)."""
    results = directory / RESULTS_FILE
    try:
        payload = json.loads(results.read_text())
        if isinstance(payload, dict) and isinstance(payload.get("fingerprint"), str):
            return payload["fingerprint"]
    except (OSError, ValueError, RecursionError):
        pass
    runs = directory / RUNS_FILE
    if runs.exists():
        values, _ = _parse_lines(runs.read_text(errors="replace"))
        for value in values:
            if isinstance(value, dict) and isinstance(value.get("fingerprint"), str):
                return value["fingerprint"]
    return None


class RunLog:
    """Appends finished solves to DIR/runs.jsonl, one JSON object a line, flushed and synced.

    A torn last line is cut before the first append; every record gets the config's fingerprint.
    """

    def __init__(self, directory: Path, fresh: bool, fingerprint: str | None = None):
        directory = Path(directory)
        directory.mkdir(parents=True, exist_ok=True)
        path = directory / RUNS_FILE
        if not fresh:
            repair_torn_line(path)
        self.fingerprint, self.path = fingerprint, path
        self._file = open(path, "w" if fresh else "a")
        os.chmod(path, FILE_MODE)

    def append(self, record: dict) -> None:
        """Write one record; it is stamped (in place) with the config's fingerprint first."""
        if self.fingerprint is not None:
            record["fingerprint"] = self.fingerprint
        try:
            self._file.write(json.dumps(record, allow_nan=False) + "\n")
            self._file.flush()
            os.fsync(self._file.fileno())
        except OSError as error:
            if error.filename is None:  # a write error (a full disk, `ulimit -f`) names no file
                error.filename = str(self.path)
            raise

    def close(self) -> None:
        try:
            self._file.close()
        except OSError:
            pass  # the failed write was reported where it happened; what was flushed is on disk


class ResultsExist(ConfigError):
    """A fresh run would replace the results already in its out directory (neither resume nor force)."""


#: What a run leaves in its out directory; `force` moves them aside together.
RUN_FILES = (RUNS_FILE, RESULTS_FILE, "best_designs.png", "comparison.json", "comparison.png")
RUN_FILES_LEGACY = (RUNS_FILE + ".previous", RESULTS_FILE + ".previous")  # kept aside by older versions
#: The folder inside the out directory that `force` moves a previous run's files into (UTC time).
ASIDE_PATTERN = "previous-%Y%m%dT%H%M%SZ"


def _solves_held(directory: Path) -> int:
    """How many solves the directory's results hold: the non-empty lines of runs.jsonl, else the
    runs of results.json (1 when it cannot be read: it is kept all the same)."""
    runs = directory / RUNS_FILE
    if runs.exists():
        with open(runs, "rb") as file:
            count = sum(1 for line in file if line.strip())
        if count:
            return count
    results = directory / RESULTS_FILE
    if not results.exists():
        return 0
    try:
        payload = json.loads(results.read_text())
        return len(payload["runs"]) if isinstance(payload, dict) and isinstance(payload.get("runs"), list) else 1
    except (OSError, ValueError, RecursionError):
        return 1


def _aside_name(directory: Path) -> Path:
    """A new folder name for the previous results (the UTC time, then -2, -3, ... if taken)."""
    base = directory / time.strftime(ASIDE_PATTERN, time.gmtime())
    candidate, number = base, 1
    while os.path.lexists(candidate):
        number += 1
        candidate = base.with_name(f"{base.name}-{number}")
    return candidate


def move_aside(directory: Path) -> Path:
    """Move a previous run's files into a new folder DIR/previous-<UTC time>/ (renames: nothing is
    copied or deleted); its path. SIGINT and SIGTERM wait until every file is moved, so that an
    interrupt never leaves a run's files split between the two folders."""
    blocked = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT, signal.SIGTERM})
    try:
        aside = _aside_name(directory)
        aside.mkdir()
        for name in (*RUN_FILES, *RUN_FILES_LEGACY):
            if os.path.lexists(directory / name):
                os.replace(directory / name, aside / name)
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, blocked)
    return aside


def _checked_folder(directory: Path) -> None:
    """Refuse an out directory that is a file, a symbolic link loop or a link to nothing, naming it."""
    if os.path.islink(directory) and not directory.exists():
        try:
            os.stat(directory)
            loop = False
        except OSError as error:
            loop = error.errno == errno.ELOOP
        reason = "a symbolic link loop" if loop else "a symbolic link to a missing folder"
        raise NotADirectoryError(errno.ENOTDIR, f"{reason}; expected a folder", str(directory))
    if directory.exists() and not directory.is_dir():
        raise NotADirectoryError(errno.ENOTDIR, "not a directory", str(directory))


class RunDirectory:
    """An out directory held by one run: locked, its previous results resumed, kept or moved aside.

    resume: the lines of runs.jsonl of this config are read (`lines`, `broken`) for the caller to
    check. A fresh run (no resume) into a directory holding results raises ResultsExist unless
    `force`; resuming results of a different config raises ConfigError unless `force`. With force,
    the previous files go to `moved_to` (`move_aside`), never deleted. DirectoryBusy when another
    run holds the lock.
    """

    def __init__(self, directory: Path, fingerprint: str, resume: bool = False, force: bool = False):
        self.directory = Path(directory)
        self.fingerprint = fingerprint
        _checked_folder(self.directory)
        self.directory.mkdir(parents=True, exist_ok=True)
        self._lock = open(self.directory / LOCK_FILE, "a")
        try:
            fcntl.flock(self._lock.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            self._lock.close()
            raise DirectoryBusy(f"{self.directory}: another run is writing into this directory") from None
        try:
            self.lines, self.broken, self.moved_to = [], 0, None
            held = _solves_held(self.directory)
            on_disk = _fingerprint_on_disk(self.directory) if held else None
            foreign = on_disk is not None and on_disk != fingerprint
            aside = self.directory / ASIDE_PATTERN.replace("%Y%m%dT%H%M%SZ", "<UTC time>")
            if held and resume and foreign and not force:
                raise ConfigError(
                    str(self.directory / RUNS_FILE),
                    "",
                    f"written by a different config (fingerprint {on_disk}, this config {fingerprint}); "
                    f"choose another --out, or add --force to move them aside to {aside} and start over",
                )
            if held and not resume and not force:
                raise ResultsExist(
                    str(self.directory),
                    "",
                    f"holds the results of {held} solve{'s' if held > 1 else ''}; add --resume to keep them and "
                    f"complete the run, or --force to move them aside to {aside} and start over",
                )
            fresh = not resume or foreign or not held
            if held and fresh:
                self.moved_to = move_aside(self.directory)
            elif not fresh:
                self.lines, self.broken = _parse_lines((self.directory / RUNS_FILE).read_text(errors="replace"))
            self.log = RunLog(self.directory, fresh=fresh, fingerprint=fingerprint)
        except BaseException:
            self.release()
            raise

    def write_results(self, payload: dict) -> None:
        """Write results.json (atomically)."""
        write_json_atomic(self.directory / RESULTS_FILE, payload)

    def release(self) -> None:
        """Close the log (if open) and release the lock."""
        log = getattr(self, "log", None)
        if log is not None:
            log.close()
        if not self._lock.closed:
            fcntl.flock(self._lock.fileno(), fcntl.LOCK_UN)
            self._lock.close()


def minimised(cost: str) -> bool:
    """Whether a cost (neutral-pose or workspace) is minimised (else maximised)."""
    from ...nlp.costs import REGISTRY

    return REGISTRY[cost].sense == "minimise"


def better(cost: str, a: float, b: float) -> bool:
    """Whether value a of `cost` is strictly better than b."""
    return a < b if minimised(cost) else a > b


def _sampled_worst(record: dict):
    """The worst cond over the samples and verify grid of a workspace record, where it says."""
    workspace = record.get("workspace") or {}
    key = "worst_cond_J" if "cond_J" in record["certified"] else "worst_cond_M"
    value = workspace.get(key) if isinstance(workspace, dict) else None
    return "n/a" if value is None else f"{value:.6g}"


def best_records(records: list[dict], costs: list[str]) -> dict[str, dict | None]:
    """Per cost, {start, objective, design} of the best verified success, or None."""
    best: dict[str, dict | None] = {cost: None for cost in costs}
    for record in records:
        cost = record.get("cost")
        if cost not in best or not record.get("success") or record.get("objective") is None:
            continue
        current = best[cost]
        if current is None or better(cost, record["objective"], current["objective"]):
            best[cost] = {"start": record["start"], "objective": record["objective"], "design": record["design"]}
            if "certified" in record:
                best[cost]["certified"] = record["certified"]
                best[cost]["certified_feasible"] = record.get("certified_feasible")
                best[cost]["sampled_worst"] = _sampled_worst(record)
    return best


def write_json_atomic(path: Path, payload: dict) -> None:
    """Write JSON to `path` so that a reader sees the old file or the new one, never a torn one."""
    write_text_atomic(path, json.dumps(payload, indent=1, allow_nan=False) + "\n")


def write_text_atomic(path: Path, text: str) -> None:
    """Write `text` to `path` through a temporary file in the same folder, synced, then renamed:
    a reader (or a full disk) sees the old file or the new one, never a torn or empty one."""
    path = Path(path)
    if path.is_dir():
        raise IsADirectoryError(errno.EISDIR, "is a folder, expected a file name", str(path))
    handle, temporary = tempfile.mkstemp(dir=path.parent, prefix=path.name, suffix=".tmp")
    try:
        with os.fdopen(handle, "w") as file:
            file.write(text)
            file.flush()
            os.fsync(file.fileno())
        os.chmod(temporary, FILE_MODE)  # mkstemp makes it 0600
        os.replace(temporary, path)
    except BaseException as error:
        if os.path.exists(temporary):
            os.unlink(temporary)
        if isinstance(error, OSError) and error.filename in (None, temporary):
            error.filename = str(path)  # the error is about the file asked for, not the temporary one
        raise
