"""Running a study's pending episodes on Dask distributed, keeping every finished one.

By default a ``LocalCluster`` of ``workers`` processes, one thread each (pybullet
keeps one DIRECT connection per process); or an existing cluster at a scheduler's
address.  Results are written as they come, in chunks, so that a kill loses at
most the last :data:`FLUSH_SECONDS` of finished episodes, and Ctrl-C (or SIGTERM)
writes what is finished before it stops.
"""

from __future__ import annotations

import itertools
import logging
import math
import os
import signal
import sys
import threading
import time
from collections.abc import Callable, Iterable, Iterator
from contextlib import contextmanager
from typing import Any, TextIO

from .deadlines import ClusterTimeout, Deadlines, Waited
from .design import Design
from .episodes import Files, Packed, run_packed
from .scheduler import SchedulerAddress, TlsFiles, check_scheduler
from .store import ResultStore

#: Dask settings of the workers a study starts itself.  Each periodic callback of a worker's event loop
#: takes the GIL from the episodes: its profiler and GIL monitor are off, and its event-loop tick, system
#: monitor and memory monitor run every second or so instead of every 20-500 ms (measured: episodes ran
#: about 6 % slower in a worker than in the client, and as fast with these).
WORKER_CONFIG = {"distributed.worker.profile.enabled": False,
                 "distributed.admin.system-monitor.gil.enabled": False,
                 "distributed.admin.tick.interval": "1s",
                 "distributed.admin.system-monitor.interval": "5s",
                 "distributed.worker.memory.monitor-interval": "1s"}

#: The module every worker of a study's own cluster loads as it starts (it ignores Ctrl-C).
WORKER_SETUP = "sensorplan.sim.study.worker_setup"

#: The environment variable that sets a new worker process's "distributed" logger level (Dask reads
#: ``DASK_*`` variables when the process imports it).
WORKER_LOG_LEVEL = "DASK_LOGGING__DISTRIBUTED"

#: Finished rows are written at least this often (seconds), and whenever this many are waiting.
FLUSH_SECONDS = 1.0
FLUSH_ROWS = 256
#: The longest a study's own cluster may take to close (its workers are then killed).
CLOSE_SECONDS = 10.0
#: Batches out on the cluster per worker at a time: enough that none waits, few enough that a stop is quick.
IN_FLIGHT_PER_WORKER = 4
#: How often the study looks for finished batches (a batch of model-world episodes takes about 0.5 s).
POLL_SECONDS = 0.005


class Progress:
    """Episodes done out of the total, the rate and the time left, on a stream (stderr).

    On a terminal one line is rewritten; elsewhere a line is printed every few seconds.
    """

    def __init__(self, total: int, done: int, stream: TextIO | None = None, every: float = 5.0) -> None:
        self.total, self.done, self.start_done = total, done, done
        self.stream = stream if stream is not None else sys.stderr
        self.started = time.monotonic()
        self.every = every
        self.shown = 0.0
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())

    def line(self) -> str:
        elapsed = max(time.monotonic() - self.started, 1e-9)
        rate = (self.done - self.start_done) / elapsed
        left = (self.total - self.done) / rate if rate > 0 else math.inf
        width = 24
        filled = int(width * self.done / self.total) if self.total else width
        eta = f"{left:.0f} s left" if math.isfinite(left) else "time left unknown"
        return f"study [{'#' * filled}{'.' * (width - filled)}] {self.done}/{self.total} episodes, {rate:.1f}/s, {eta}"

    def advance(self, n: int) -> None:
        self.done += n
        now = time.monotonic()
        if self.tty:
            if now - self.shown >= 0.1 or self.done == self.total:
                self.stream.write("\r" + self.line())
                self.stream.flush()
                self.shown = now
        elif now - self.shown >= self.every or self.done == self.total:
            self.stream.write(self.line() + "\n")
            self.stream.flush()
            self.shown = now

    def close(self) -> None:
        if self.tty:
            self.stream.write("\n")
            self.stream.flush()


def batch_size(count: int, workers: int, largest: int = 32) -> int:
    """Episodes per task: ``count`` pending cut into about eight tasks per worker, at most ``largest`` each.

    Small tasks lose little when a worker is killed; many small ones cost Dask about
    a millisecond each, nothing beside a pybullet episode, so those go four at most.

    >>> batch_size(100, 2, 32), batch_size(10_000, 1, 1024), batch_size(3, 4, 4)
    (7, 1024, 1)
    """
    return max(1, min(largest, math.ceil(count / max(1, 8 * workers))))


class Interrupts:
    """Ctrl-C and SIGTERM while the study's episodes run: each raises KeyboardInterrupt (SIGTERM too, unless
    the caller's handler raises its own kind), so that the rows finished are written and the cluster closed.

    A handler's exception raised inside a garbage-collector callback (Dask's
    scheduler registers one) is dropped by Python, as "unraisable", so every signal
    is also recorded, and :meth:`check`, called from the study's own loop, raises
    one that was dropped; the dropped one is not printed.
    """

    def __init__(self) -> None:
        self.caught: list[int] = []
        self.previous: dict[int, Any] = {}
        self.unraisable = sys.unraisablehook

    def _unraisable(self, unraisable) -> None:
        if not isinstance(unraisable.exc_value, KeyboardInterrupt):
            self.unraisable(unraisable)

    def __enter__(self) -> "Interrupts":
        sys.unraisablehook = self._unraisable
        if threading.current_thread() is threading.main_thread():
            for s in (signal.SIGINT, signal.SIGTERM):
                if signal.getsignal(s) != signal.SIG_IGN:  # a signal the caller ignores stays ignored
                    self.previous[s] = signal.signal(s, self._handle)
        return self

    def __exit__(self, *exc: object) -> None:
        for s, handler in self.previous.items():
            signal.signal(s, handler)
        sys.unraisablehook = self.unraisable

    def _handle(self, signum: int, frame: object) -> None:
        self.caught.append(signum)
        self._raise(signum, frame)

    def _raise(self, signum: int, frame: object) -> None:
        handler = self.previous.get(signum)
        if callable(handler):
            handler(signum, frame)  # the caller's own: it raises its kind of interrupt
        raise KeyboardInterrupt

    def check(self) -> None:
        """Raise the interrupt of a signal whose handler's exception was dropped."""
        if self.caught:
            self._raise(self.caught.pop(0), None)


@contextmanager
def _interrupts_deferred():
    """While a cluster starts or stops, Ctrl-C and SIGTERM wait, and are acted on as the block ends, when the
    cluster can be stopped whole (an interrupt half-way through starting one leaves processes behind); a
    second one is acted on at once.  Nothing changes outside the main thread."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    caught: list[int] = []

    def record(signum: int, frame: object) -> None:
        caught.append(signum)
        if len(caught) > 1:  # asked twice: stop now, whatever is left half-done
            handler = previous.get(signum)
            if callable(handler):
                handler(signum, frame)
            raise KeyboardInterrupt

    previous = {s: signal.signal(s, record) for s in (signal.SIGINT, signal.SIGTERM)
                if signal.getsignal(s) != signal.SIG_IGN}
    try:
        yield
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)
        if caught:
            first = caught[0]
            handler = previous[first]
            if callable(handler):
                handler(first, None)
            elif handler == signal.SIG_DFL:
                signal.raise_signal(first)


@contextmanager
def _children_silent():
    """Processes started in the block write nothing to this one's stderr (they inherit /dev/null as
    theirs): a worker that Ctrl-C stops as it starts, before it ignores SIGINT (:mod:`.worker_setup`),
    prints a traceback, and what goes wrong on a worker reaches the study as a failed batch anyway."""
    try:
        saved = os.dup(2)
    except OSError:
        yield
        return
    try:
        with open(os.devnull, "wb") as null:
            os.dup2(null.fileno(), 2)
        yield
    finally:
        os.dup2(saved, 2)
        os.close(saved)


@contextmanager
def _dask_logs_quiet():
    """Dask's own log records stay out of the study's output, in this process and in every worker it starts.

    Its records while a cluster closes (a comm closed under a worker killed by
    SIGTERM, say) come with tracebacks, and Dask restores its handlers' levels as it
    closes, so the level is set on the logger itself; a worker started later (a
    nanny's restart) reads it from the environment.  What goes wrong reaches the
    study as a failed batch or a lost cluster, and is reported as such.
    """
    # asyncio's logger reports the scheduler's own tasks that fail as a cluster stops ("Task exception
    # was never retrieved"): those are Dask's too.
    loggers = [logging.getLogger("distributed"), logging.getLogger("asyncio")]
    levels, previous = [logger.level for logger in loggers], os.environ.get(WORKER_LOG_LEVEL)
    for logger in loggers:
        logger.setLevel(logging.CRITICAL)
    os.environ[WORKER_LOG_LEVEL] = "critical"
    try:
        yield
    finally:
        for logger, level in zip(loggers, levels):
            logger.setLevel(level)
        if previous is None:
            os.environ.pop(WORKER_LOG_LEVEL, None)
        else:
            os.environ[WORKER_LOG_LEVEL] = previous


@contextmanager
def dask_client(workers: int | None, scheduler: SchedulerAddress | None, tls: TlsFiles | None = None,
                deadlines: Deadlines = Deadlines()):
    """A client of a new LocalCluster with ``workers`` processes, or of the cluster at ``scheduler``, its
    handshake checked first (:func:`~.scheduler.check_scheduler`) and a worker waited for within the
    deadlines."""
    from dask.distributed import Client

    with _dask_logs_quiet():
        if scheduler is not None:
            check_scheduler(scheduler, deadlines, tls)
            security = None
            if tls is not None:
                from distributed.security import Security

                security = Security(tls_ca_file=tls.ca, tls_client_cert=tls.cert, tls_client_key=tls.key,
                                    require_encryption=True)
            client = Client(scheduler.url, timeout=f"{deadlines.connect}s", security=security)
            try:
                try:
                    client.wait_for_workers(1, timeout=deadlines.join)
                except TimeoutError:
                    raise ClusterTimeout(scheduler.url, Waited.WORKER, deadlines.join,
                                         "start one with: dask worker " + scheduler.url + "; --join-timeout sets "
                                         "the wait") from None
                yield client
            finally:
                client.close()
            return
        yield from _local_client(workers)


def _local_client(workers: int | None):
    """A client of a new LocalCluster of ``workers`` processes (a generator for :func:`dask_client`)."""
    import dask
    from dask.distributed import Client, LocalCluster

    cluster = client = None
    try:
        # The workers' statistical profiler samples every thread every 10 ms and takes the GIL from the
        # episodes; a study has no use for its flame graphs.
        with _interrupts_deferred(), dask.config.set(WORKER_CONFIG):
            # The scheduler's HTTP server (health and metrics) on a free loopback port: no clash with
            # another cluster's 8787, and nothing served beyond this machine.
            with _children_silent():
                cluster = LocalCluster(n_workers=workers or 1, threads_per_worker=1, processes=True,
                                       dashboard_address=None, scheduler_kwargs={"dashboard_address": "127.0.0.1:0"},
                                       silence_logs=logging.ERROR, preload=[WORKER_SETUP])
            client = Client(cluster)
        yield client
    finally:
        with _interrupts_deferred():
            if client is not None:
                client.close(timeout=CLOSE_SECONDS)
            if cluster is not None:
                cluster.close(timeout=CLOSE_SECONDS)


def run_pending(pending: Iterable, design: Design, files: Files, store: ResultStore, client,
                progress: Progress | None = None, on_rows: Callable[[list[dict]], None] | None = None,
                engine: str = "auto", deadlines: Deadlines = Deadlines(), count: int | None = None) -> int:
    """Run ``pending`` on ``client``'s cluster, writing rows to ``store`` as they come; returns how many ran.

    ``pending`` is taken as the cluster needs it: a few batches per worker are out
    at a time, so a study at its limit neither builds its design whole nor waits
    for a million episodes to be sent before it can stop.  ``count`` is how many
    there are (for the batches' size; ``pending``'s length when None).  ``engine``
    is the engine the workers' planners value with (a built-in one: a worker
    process knows the engines its package registers).  With no batch back for
    ``deadlines.batch`` seconds, the rows so far are written and
    :class:`~.deadlines.ClusterTimeout` raised.

    On KeyboardInterrupt (Ctrl-C, or SIGTERM) the finished rows are written, the
    rest cancelled, and the interrupt raised again.
    """
    from dask.distributed import as_completed

    address = str(getattr(client, "scheduler", None) and client.scheduler.address or "the cluster")
    n_workers = len(client.scheduler_info().get("workers", {})) or 1
    count = len(pending) if count is None else count  # type: ignore[arg-type]
    size = batch_size(count, n_workers, design.batch_size)
    stream = (list(b) for b in _chunks(iter(pending), size))
    buffer: list[dict] = []
    written = 0
    last = time.monotonic()

    def flush() -> None:
        nonlocal written, last
        store.append(buffer)
        if on_rows is not None:
            on_rows(list(buffer))
        written += len(buffer)
        buffer.clear()
        last = time.monotonic()

    # The files' texts go to every worker once, not with every task.
    shared = client.scatter(files, broadcast=True, hash=False)
    out: dict[str, Any] = {}
    finished = as_completed()

    def submit(n: int) -> None:
        for batch in itertools.islice(stream, n):
            future = client.submit(run_packed, Packed.of(batch), design=design, files=shared, engine=engine,
                                   pure=False)
            out[future.key] = future
            finished.add(future)

    with Interrupts() as interrupts:
        try:
            submit(IN_FLIGHT_PER_WORKER * n_workers)
            for future in _each_within(finished, deadlines.batch, address, interrupts.check):
                try:
                    rows = future.result().value()
                except Exception:
                    interrupts.check()  # a batch lost with its worker to the signal that stops the study
                    raise
                del out[future.key]
                submit(1)
                buffer.extend(rows)
                if progress is not None:
                    progress.advance(len(rows))
                if len(buffer) >= FLUSH_ROWS or time.monotonic() - last >= FLUSH_SECONDS:
                    flush()
            flush()
        except ClusterTimeout:
            flush()
            client.cancel(list(out.values()))
            raise
        except KeyboardInterrupt:
            # Every batch that finished is kept, whether or not its result was taken yet.
            for future in out.values():
                if future.status == "finished":
                    try:
                        buffer.extend(future.result(timeout=FLUSH_SECONDS).value())
                    except Exception:  # noqa: BLE001 - lost with its worker meanwhile: not kept, run again later
                        continue
            flush()
            client.cancel(list(out.values()))
            raise
        finally:
            if progress is not None:
                progress.close()
    return written


def _chunks(items: Iterator, size: int) -> Iterator[tuple]:
    """``items`` in tuples of ``size`` (the last one shorter), taken as they are asked for."""
    while chunk := tuple(itertools.islice(items, size)):
        yield chunk


def _each_within(finished, seconds: float, address: str, check: Callable[[], None]):
    """The futures of ``finished`` (an ``as_completed`` that may grow meanwhile) as they finish, each within
    ``seconds`` of the one before (:class:`ClusterTimeout` if none does); ``check`` is called between polls."""
    last = time.monotonic()
    while not finished.is_empty():
        check()
        ready = finished.next_batch(block=False)
        if ready:
            yield from ready
            last = time.monotonic()
        elif time.monotonic() - last > seconds:
            raise ClusterTimeout(address, Waited.BATCH, seconds, "--batch-timeout sets the wait")
        else:
            time.sleep(POLL_SECONDS)
