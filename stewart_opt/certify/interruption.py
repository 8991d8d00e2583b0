"""Ending a certification at a signal: the first SIGINT or SIGTERM ends it at its next round (well
within a second), its bounds still proven over every box; a second one interrupts at once.
"""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Iterator

SIGNALS = (signal.SIGINT, signal.SIGTERM)


class SignalStop:
    """A stop request set by SIGINT or SIGTERM while `installed`; called, it says whether one came.

    The signal is passed on to the handler installed before (a run's own stop request, which
    then ends the run after this solve) unless that is Python's default (KeyboardInterrupt) or
    the system's (SIGTERM ends the process without a word)."""

    def __init__(self):
        self.signum: int | None = None

    def __call__(self) -> bool:
        return self.signum is not None

    @property
    def name(self) -> str:
        """The signal's name (SIGINT, SIGTERM), "" when none came."""
        return "" if self.signum is None else signal.Signals(self.signum).name

    @contextlib.contextmanager
    def installed(self, raising: bool = False) -> Iterator[SignalStop]:
        """The block during which SIGINT and SIGTERM set the request; raising: the first one also
        raises KeyboardInterrupt (for work that cannot be asked to stop, caught by the caller)."""
        if threading.current_thread() is not threading.main_thread():
            yield self  # signal handlers belong to the main thread
            return
        previous = {sig: signal.getsignal(sig) for sig in SIGNALS}

        def handler(signum, frame):
            if self.signum is not None:
                raise KeyboardInterrupt
            self.signum = signum
            before = previous[signum]
            if callable(before) and before is not signal.default_int_handler:
                before(signum, frame)
            if raising:
                raise KeyboardInterrupt

        for sig in SIGNALS:
            signal.signal(sig, handler)
        try:
            yield self
        finally:
            for sig, before in previous.items():
                if before is not None:  # None: a handler not installed from Python, left as it was
                    signal.signal(sig, before)
