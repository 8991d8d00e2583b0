"""Execution backends behind one seam: map a task function over tasks, yield results as they land.

`map_tasks(function, tasks, workers=..., scheduler=...)` runs `function(*task)` for every task
serially, over a local process pool (`workers` > 1) or as tasks on a Dask cluster (`scheduler`
= "tcp://host:port", or "tls://host:port" with the certificates of Dask's configuration), and
yields `(index, result)` in completion order, one at a time, so the caller can write each result
down before the next arrives (on Dask, as each batch of tasks arrives: a Dask task carries about
`TASK_S` seconds of solves). Tasks carry plain data (a config and a start); each worker process
builds and caches its own NLP (see `multistart.solve_task`).

Stopping: `stop_on_signals()` turns the first SIGINT/SIGTERM into a request that `map_tasks`
honours within a fraction of a second: nothing new is started, the solves in flight finish and
are yielded, then it returns. A second signal stops at once (KeyboardInterrupt).
"""

from __future__ import annotations

import asyncio
import contextlib
import ctypes
import logging
import math
import multiprocessing
import os
import re
import signal
import socket
import sys
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait

from ..errors import ConfigError
from .scheduler_probe import probe_scheduler

#: How often (s) a waiting loop looks at the stop request.
POLL_S = 0.1
#: Seconds of work one Dask task carries. A task costs the cluster a few milliseconds of its own
#: (scheduling, transfer, the result's round trip); solves of milliseconds go in batches this long.
TASK_S = 0.5

#: Linux prctl option: signal the child when its parent dies.
_PR_SET_PDEATHSIG = 1


class StopRequest:
    """Set by a signal handler; read by `map_tasks` between results."""

    def __init__(self):
        self.signals: list[int] = []
        self.holding = False

    def __bool__(self) -> bool:
        return bool(self.signals)

    def request(self, signum: int) -> None:
        self.signals.append(signum)

    @contextlib.contextmanager
    def hold(self):
        """A block that further signals do not interrupt (they are still recorded): the writing
        of the final tables, which a second Ctrl-C used to lose."""
        self.holding = True
        try:
            yield
        finally:
            self.holding = False


NEVER = StopRequest()
#: The stop request of the innermost `stop_on_signals` block of this process (NEVER outside one).
_current = NEVER


def stop_requested() -> bool:
    """Whether a signal asked the running `stop_on_signals` block to stop (for work inside one task,
    such as a certification, that can end early)."""
    return bool(_current)


@contextlib.contextmanager
def stop_on_signals() -> Iterator[StopRequest]:
    """Install SIGINT/SIGTERM handlers for the block; the first signal requests a stop, the second interrupts."""
    stop = StopRequest()

    def handler(signum, frame):
        # Raising at the first signal would be swallowed by CasADi's own interrupt check inside a
        # serial solve and end that solve as failed: record the request, let the solve land.
        if stop and not stop.holding:
            raise KeyboardInterrupt
        stop.request(signum)

    if threading.current_thread() is not threading.main_thread():
        yield stop
        return
    global _current
    previous = {sig: signal.signal(sig, handler) for sig in (signal.SIGINT, signal.SIGTERM)}
    outer, _current = _current, stop
    try:
        yield stop
    finally:
        _current = outer
        for sig, old in previous.items():
            signal.signal(sig, old)


def die_with_parent() -> None:
    """Make this (child) process end when its parent does, even after SIGKILL of the parent.

    Linux: prctl(PR_SET_PDEATHSIG, SIGKILL); elsewhere a daemon thread watching the parent's pid.
    """
    parent = os.getppid()
    if sys.platform.startswith("linux"):
        libc = ctypes.CDLL(None, use_errno=True)
        if libc.prctl(_PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0) == 0:
            if os.getppid() != parent:  # the parent died before prctl took effect
                os._exit(1)
            return

    def watch():
        while os.getppid() == parent:
            time.sleep(0.5)
        os._exit(1)

    threading.Thread(target=watch, name="parent-watch", daemon=True).start()


def _pool_worker_init() -> None:
    die_with_parent()
    # Ctrl-C reaches the whole process group: the parent decides, workers only get terminated.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)


def map_tasks(
    function: Callable,
    tasks: Sequence[tuple],
    workers: int = 1,
    scheduler: str | None = None,
    stop: StopRequest = NEVER,
    task_s: float | None = None,
) -> Iterator[tuple[int, object]]:
    """Yield (index into tasks, function(*task)) for every task, as each one completes.

    workers: local processes (1: serial, in this process); scheduler: a Dask scheduler address
    (then workers is ignored: the cluster's workers run the tasks, in batches of about task_s
    seconds each [TASK_S], 0: one task each). `function` must be importable by name (a module-level
    function) for the pool and Dask backends.
    """
    if scheduler:
        yield from _dask(function, tasks, scheduler, stop, TASK_S if task_s is None else task_s)
    elif workers <= 1 or len(tasks) <= 1:
        yield from _serial(function, tasks, stop)
    else:
        yield from _pool(function, tasks, workers, stop)


def _serial(function, tasks, stop) -> Iterator[tuple[int, object]]:
    for index, task in enumerate(tasks):
        if stop:
            return
        result = function(*task)
        if len(stop.signals) > 1:
            # the second signal interrupted this solve: its result is not a finished solve
            raise KeyboardInterrupt
        yield index, result


def _pool(function, tasks, workers, stop) -> Iterator[tuple[int, object]]:
    context = multiprocessing.get_context("fork" if sys.platform.startswith("linux") else "spawn")
    executor = ProcessPoolExecutor(workers, mp_context=context, initializer=_pool_worker_init)
    # A short queue: results stream back one by one and a stop waits for few solves.
    window = 2 * workers
    pending = iter(enumerate(tasks))
    running: dict = {}
    finished = False
    try:
        while True:
            while not stop and len(running) < window:
                item = next(pending, None)
                if item is None:
                    break
                index, task = item
                running[executor.submit(function, *task)] = index
            if not running:
                break
            if stop:
                for future in list(running):
                    if future.cancel():
                        del running[future]
            done, _ = wait(running, timeout=POLL_S, return_when=FIRST_COMPLETED)
            for future in done:
                yield running.pop(future), future.result()
        finished = True
    finally:
        # ProcessPoolExecutor has no public terminate, and shutdown forgets its processes
        processes = list((getattr(executor, "_processes", None) or {}).values())
        executor.shutdown(wait=finished, cancel_futures=True)
        if not finished:
            # an interrupted run (second signal, or an error): end the workers now
            for process in processes:
                process.terminate()
            for process in processes:
                process.join()


#: One solve at a time per worker process, whatever the worker's thread count (IPOPT's MUMPS is
#: not thread-safe).
_SOLVE_LOCK = threading.Lock()


#: glibc mallopt parameters: M_TRIM_THRESHOLD, M_MMAP_THRESHOLD.
_M_TRIM_THRESHOLD, _M_MMAP_THRESHOLD = -1, -3
_allocator_tuned = False


def tune_allocator() -> bool:
    """Undo, in this process, the allocator setting a Dask nanny gives its workers.

    The nanny starts workers with MALLOC_TRIM_THRESHOLD_=65536, and setting any threshold stops
    glibc from raising its mmap threshold as it sees large blocks freed: every IPOPT solve then
    maps and unmaps its work arrays afresh, and the page faults add about 12% of system time to
    each solve. Fixed thresholds (32 MiB mmap, 64 MiB trim) give the solve back the speed it has
    in a plain process, at the cost of keeping up to 64 MiB freed memory for reuse.
    Returns whether the thresholds were set (glibc only; elsewhere nothing to undo).
    """
    global _allocator_tuned
    if _allocator_tuned or not sys.platform.startswith("linux"):
        return _allocator_tuned
    try:
        libc = ctypes.CDLL(None)
        _allocator_tuned = bool(libc.mallopt(_M_MMAP_THRESHOLD, 32 << 20) and libc.mallopt(_M_TRIM_THRESHOLD, 64 << 20))
    except (OSError, AttributeError):  # not glibc
        _allocator_tuned = False
    return _allocator_tuned


def _dask_batch(function, tasks):
    """Run `function(*task)` for each task of a batch in this worker: [(result, seconds), ...]."""
    out = []
    with _SOLVE_LOCK:
        tune_allocator()
        for task in tasks:
            began = time.perf_counter()
            result = function(*task)
            out.append((result, time.perf_counter() - began))
    return out


#: Most tasks in one batch, and how many recent task times the estimate of a task's time uses.
MAX_BATCH, _RECENT = 256, 64


class BatchSizer:
    """How many tasks the next Dask task carries: about `task_s` seconds of them, by the median
    of the recent measured task times (one task until a time is known, and with task_s 0); near
    the end no more than what is left over twice the slots, so the last batches share out evenly."""

    def __init__(self, task_s: float = TASK_S):
        self.task_s = task_s
        self.recent: list[float] = []

    def record(self, seconds: float) -> None:
        self.recent.append(seconds)
        del self.recent[:-_RECENT]

    def size(self, remaining: int, slots: int) -> int:
        if not self.recent or self.task_s <= 0:
            return 1
        typical = max(sorted(self.recent)[len(self.recent) // 2], 1e-6)
        wanted = min(MAX_BATCH, math.ceil(self.task_s / typical))
        return max(1, min(wanted, math.ceil(remaining / (2 * max(1, slots)))))


#: A Dask scheduler address: [tcp|tls|ws|wss]://HOST:PORT or HOST:PORT.
_ADDRESS = re.compile(r"((tcp|tls|ws|wss)://)?[^\s/:]+(:\d+)?|(tcp|tls)://\[[0-9a-fA-F:]+\](:\d+)?")
#: Seconds between looks at the stop request while every running task is still running.
WAIT_S = 0.25
#: Seconds to wait for the scheduler to answer before giving up.
CONNECT_TIMEOUT_S = 20


def check_scheduler(scheduler: str | None) -> None:
    """Connect to the Dask scheduler once, so a bad address fails before a run writes anything.

    ConfigError (one line) when the address is malformed or nothing answers there.
    """
    if scheduler:
        _connect(scheduler).close()


def _connect(scheduler: str):
    from ..records.results_file import optional_module

    distributed = optional_module("distributed", "cluster")
    if not _ADDRESS.fullmatch(scheduler):
        raise ConfigError(
            "--scheduler", "", f"expected an address tcp://HOST:PORT or tls://HOST:PORT, got {scheduler!r:.200}"
        )
    probe_scheduler(scheduler)  # refused, silent or another protocol: one line at once, not a hang
    try:
        client = distributed.Client(scheduler, set_as_default=False, timeout=CONNECT_TIMEOUT_S)
    except (OSError, TimeoutError, ValueError, TypeError) as error:
        reason = str(error).splitlines()[0][:200] if str(error) else type(error).__name__
        raise ConfigError(
            "--scheduler", "", f"cannot reach a Dask scheduler at {scheduler!r:.200} ({reason})"
        ) from None
    return client


class ClusterLost(RuntimeError):
    """The Dask scheduler went away mid-run (killed, its machine down): the results already
    yielded are whole, the tasks in flight are lost."""


#: Seconds to look for the scheduler again when a task's result fails to arrive.
ALIVE_CHECK_S = 2.0


def _scheduler_alive(scheduler: str) -> bool:
    """Whether the scheduler still takes TCP connections (also under TLS; True for other schemes)."""
    from .scheduler_probe import endpoint

    found = endpoint(scheduler)
    if found is None:
        return True
    try:
        socket.create_connection(found[1:], timeout=ALIVE_CHECK_S).close()
    except OSError:
        return False
    return True


@contextlib.contextmanager
def _quiet_distributed():
    """Keep Dask's own logging (reconnect attempts and their tracebacks) off stderr for the block:
    a lost scheduler is reported once, as one line, by the caller."""
    # Dask's configuration gives some of its loggers levels of their own: quiet each one
    names = [n for n in logging.root.manager.loggerDict if n == "distributed" or n.startswith("distributed.")]
    loggers = [logging.getLogger(name) for name in ["distributed", *names]]
    levels = [logger.level for logger in loggers]
    for logger in loggers:
        logger.setLevel(logging.CRITICAL + 1)
    try:
        yield
    finally:
        for logger, level in zip(loggers, levels):
            logger.setLevel(level)


def _dask(function, tasks, scheduler, stop, task_s=TASK_S) -> Iterator[tuple[int, object]]:
    from ..records.results_file import optional_module

    optional_module("distributed", "cluster")  # its loggers exist before they are quieted
    yielded = 0
    with _quiet_distributed():
        try:
            with _connect(scheduler) as client:
                for item in _dask_stream(client, function, tasks, stop, task_s):
                    yielded += 1
                    yield item
        except (Exception, asyncio.CancelledError) as error:
            # a task's own error is raised as it is; a connection that broke because the
            # scheduler is gone is a ClusterLost, whichever of Dask's errors reported it
            if isinstance(error, ConfigError) or _scheduler_alive(scheduler):
                raise
            raise ClusterLost(
                f"the Dask scheduler at {scheduler} was lost after {yielded} of {len(tasks)} solves"
            ) from error


def _dask_stream(client, function, tasks, stop, task_s=TASK_S) -> Iterator[tuple[int, object]]:
    """Submit a rolling window of batches (pure=False: every solve runs) and yield each batch's
    results as it completes; a batch carries about `task_s` seconds of tasks (`BatchSizer`)."""
    from distributed import as_completed, wait

    pending = list(enumerate(tasks))
    pending.reverse()  # popped from the end: task order
    running: dict = {}
    sizer = BatchSizer(task_s)
    # this client's loop, not the process's default client (a notebook may have another one)
    completed = as_completed(loop=client.loop)
    slots_checked, slots = -math.inf, 1
    try:
        while True:
            if time.monotonic() - slots_checked > 1.0:
                slots = max(1, sum(client.nthreads().values()))
                slots_checked = time.monotonic()
            while not stop and pending and len(running) < 2 * slots:
                batch = [pending.pop() for _ in range(min(len(pending), sizer.size(len(pending), slots)))]
                future = client.submit(_dask_batch, function, [task for _, task in batch], pure=False)
                running[future] = [index for index, _ in batch]
                completed.add(future)
            if not running:
                break
            done = completed.next_batch(block=False)
            if not done:
                # sleep until a task ends, but look at the stop request and the worker count
                # again soon (a polling loop here costs the busy workers a few percent)
                try:
                    with client.as_current():
                        wait(list(running), timeout=WAIT_S, return_when="FIRST_COMPLETED")
                except TimeoutError:
                    pass
                continue
            for future in done:
                indices = running.pop(future)
                # a worker lost mid-task makes the scheduler run the batch elsewhere; an error in
                # a task itself is raised here
                for index, (result, seconds) in zip(indices, future.result()):
                    sizer.record(seconds)
                    yield index, result
    finally:
        if running:
            client.cancel(list(running))


class Progress:
    """A tqdm bar on stderr (done/total, failures, time left) when stdout is a terminal.

    Off a terminal the bar is silent and `close()` prints one summary line instead.
    total: every task of the job; initial, failed: those already done before (a resumed run), failures among them.
    """

    def __init__(
        self, total: int, description: str, enabled: bool = True, initial: int = 0, failed: int = 0, unit: str = "solve"
    ):
        from tqdm import tqdm

        self.enabled = enabled
        self.interactive = enabled and sys.stdout.isatty() and sys.stderr.isatty()
        self.description, self.unit, self.failed = description, unit, failed
        self.began = time.perf_counter()
        self.bar = tqdm(
            total=total,
            initial=initial,
            desc=description,
            unit=unit,
            file=sys.stderr,
            disable=not self.interactive,
            dynamic_ncols=True,
            postfix={"failed": failed} if failed else None,
        )
        self.done = initial

    def step(self, success: bool = True) -> None:
        """One more task finished (a failure if not success)."""
        self.done += 1
        if not success:
            self.failed += 1
            self.bar.set_postfix(failed=self.failed, refresh=False)
        self.bar.update()

    def close(self) -> None:
        self.bar.close()
        if self.enabled and not self.interactive:
            elapsed = time.perf_counter() - self.began
            print(
                f"{self.description}: {self.done}/{self.bar.total} {self.unit}s done, {self.failed} failed,"
                f" {elapsed:.1f} s",
                file=sys.stderr,
            )
