"""The address in a `dask scheduler --scheduler-file` file, once the scheduler has written it whole."""

from __future__ import annotations

import json
import time
from pathlib import Path


def scheduler_address(path: Path, timeout: float = 60.0) -> str:
    """The "address" of the scheduler file at `path`, waiting up to `timeout` seconds: the file
    appears before its contents do (read at once, it was seen empty), so it is read until it parses."""
    deadline = time.monotonic() + timeout
    while True:
        try:
            return json.loads(path.read_text())["address"]
        except (FileNotFoundError, json.JSONDecodeError, KeyError):
            if time.monotonic() > deadline:
                raise
            time.sleep(0.1)
