"""When a benchmark report was measured: one format for every report's "date"."""

from __future__ import annotations

from datetime import datetime, timezone

#: A report's "date": UTC to the minute, e.g. "2026-12-24 05:35 UTC".
FORMAT = "%Y-%m-%d %H:%M UTC"


def measured_now() -> str:
    """The current time as a report's "date" (FORMAT)."""
    return datetime.now(timezone.utc).strftime(FORMAT)
