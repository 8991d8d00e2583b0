"""Result files of a run: runs.jsonl (one line per finished solve, flushed as it lands) and
results.json (written atomically: temporary file, then rename)."""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path

RUNS_FILE = "runs.jsonl"
RESULTS_FILE = "results.json"


def run_key(record: dict) -> tuple[str, str]:
    """Identity of a solve in a run: (cost, start name)."""
    return record["cost"], record["start"]


def read_runs(directory: Path) -> list[dict]:
    """Records already in DIR/runs.jsonl; a torn last line (a kill mid-write) is skipped."""
    path = Path(directory) / RUNS_FILE
    if not path.exists():
        return []
    records = []
    for line in path.read_text().splitlines():
        try:
            records.append(json.loads(line))
        except json.JSONDecodeError:
            continue
    return records


class RunLog:
    """Appends finished solves to DIR/runs.jsonl, one JSON object a line, flushed and synced."""

    def __init__(self, directory: Path, fresh: bool):
        directory.mkdir(parents=True, exist_ok=True)
        self._file = open(directory / RUNS_FILE, "w" if fresh else "a")

    def append(self, record: dict) -> None:
        self._file.write(json.dumps(record, allow_nan=False) + "\n")
        self._file.flush()
        os.fsync(self._file.fileno())

    def close(self) -> None:
        self._file.close()


def write_json_atomic(path: Path, payload: dict) -> None:
    """Write JSON to `path` so that a reader sees the old file or the new one, never a torn one."""
    path = Path(path)
    handle, temporary = tempfile.mkstemp(dir=path.parent, prefix=path.name, suffix=".tmp")
    try:
        with os.fdopen(handle, "w") as file:
            json.dump(payload, file, indent=1, allow_nan=False)
            file.write("\n")
            file.flush()
            os.fsync(file.fileno())
        os.replace(temporary, path)
    except BaseException:
        if os.path.exists(temporary):
            os.unlink(temporary)
        raise
