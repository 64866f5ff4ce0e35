"""The ``sensorplan`` console script: Ctrl-C and SIGTERM are handled from its first instruction.

The handlers are installed before anything heavy is imported, so that an interrupt
at any moment, even while the command's libraries load, ends the command with
``interrupted`` on stderr and its exit status: 130 for SIGINT (Ctrl-C), 143 for
SIGTERM (128 + the signal's number, as a shell reports a process it killed), never a
traceback.  Both arrive as exceptions (:class:`KeyboardInterrupt`, and
:class:`Terminated`, a kind of it), so that every ``finally`` on the way runs: a
temporary output file is removed, a study writes the rows it has and stops its
cluster.  Before its first instruction the interpreter itself is starting (some 30 ms
on a quiet machine): a signal then is the interpreter's, unless the process was
started with SIGINT and SIGTERM blocked, in which case it waits, pending, for the
handlers, which unblock them.

An interrupt can still be lost after its handler raised it: a library that catches
everything (``except BaseException``, or C code that clears any error) swallows it
and carries on.  So the first signal starts a watch: every :data:`RECHECK_SECONDS`
until the command has taken its interrupt, SIGUSR2 is sent to the main thread, whose
handler raises the interrupt again unless one is being handled (cleanup that runs in
an ``except`` or ``finally`` is left to finish).  A command still running
:data:`HARD_SECONDS` after the signal ends there, with ``interrupted`` and its status.
"""

from __future__ import annotations

import _thread
import os
import signal
import sys
import time
from types import FrameType

EXIT_INTERRUPTED, EXIT_TERMINATED = 130, 143

#: How often a received interrupt that nothing is handling is raised again, in seconds.
RECHECK_SECONDS = 1.0
#: How long after its first signal a command may run at most, in seconds, whatever swallows its interrupts.
HARD_SECONDS = 30.0


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised where the process is: a kind of interrupt, so that whatever cleans up after Ctrl-C
    cleans up after it too."""


#: Every signal the handlers took, in order: Python drops an exception raised where it cannot be (a
#: garbage-collector callback, a ``__del__``), and a command that ends after one still ends interrupted.
RECEIVED: list[int] = []


def interrupt(signum: int, frame: object) -> None:
    """The SIGINT handler: an interrupt now, even inside ``asyncio.run``."""
    RECEIVED.append(signum)
    _watch()
    raise KeyboardInterrupt


def terminate(signum: int, frame: object) -> None:
    """The SIGTERM handler."""
    RECEIVED.append(signum)
    _watch()
    raise Terminated


class _Watch:
    """The watch over a received interrupt: on only under :func:`run` (which handles SIGUSR2), started once,
    ended when the command takes its interrupt."""

    main_thread: int | None = None
    started: float | None = None
    taken = False
    told: list[object] = []  # the other handlers the lost interrupt was given to


def taken() -> None:
    """Say that the command has taken its interrupt (it is ending with it): the watch stops."""
    _Watch.taken = True


def _watch() -> None:
    if _Watch.main_thread is None or _Watch.started is not None:
        return
    _Watch.started = time.monotonic()
    # The low-level thread: a handler may run while the main thread holds ``threading``'s own locks.
    _thread.start_new_thread(_watching, ())


def _watching() -> None:
    started = _Watch.started or time.monotonic()
    while not _Watch.taken:
        time.sleep(RECHECK_SECONDS)
        if _Watch.taken:
            return
        if time.monotonic() - started >= HARD_SECONDS:
            os.write(2, b"interrupted\n")
            os._exit(received_status())
        signal.pthread_kill(_Watch.main_thread or 0, signal.SIGUSR2)


def _being_handled() -> bool:
    """Whether an interrupt is being handled somewhere on the main thread's stack (in an ``except``, a
    ``finally`` or an ``__exit__`` it started), as such or as the cause of what it became."""
    exc, seen = sys.exc_info()[1], set()
    while exc is not None and id(exc) not in seen:
        if isinstance(exc, KeyboardInterrupt):
            return True
        seen.add(id(exc))
        exc = exc.__cause__ or exc.__context__
    return False


def recheck(signum: int, frame: FrameType | None) -> None:
    """The SIGUSR2 handler: the interrupt received is raised again if it was lost.

    It goes to the handler its signal has now: ours raise it at once, from their own
    frame (so that it is told from a module's,
    :func:`~sensorplan.planner.protocol.raised_by_module`); another one (a study's,
    or one that holds signals back while a cluster starts) is told once, and acts on
    it as it acts on the signal itself.
    """
    if not RECEIVED or _Watch.taken or _being_handled():
        return
    kind = signal.SIGTERM if RECEIVED[0] == signal.SIGTERM else signal.SIGINT
    handler = signal.getsignal(kind)
    if handler in (interrupt, terminate):
        handler(kind, frame)
    elif callable(handler) and all(handler is not told for told in _Watch.told):
        _Watch.told.append(handler)
        handler(kind, frame)


def _send_again(signum: int) -> None:
    time.sleep(0.01)
    os.kill(os.getpid(), signum)


#: How many dropped interrupts were sent again: at most one for each signal received.
_SENT_AGAIN: list[int] = []


def redeliver(unraisable: sys.UnraisableHookArgs) -> None:
    """``sys.unraisablehook``: an interrupt a handler raised where Python cannot raise one (a weakref or
    garbage-collector callback, such as the import system's module locks have) is dropped; the signal is
    sent again, once, from a helper thread, so that it arrives where the command is.  Once a signal has
    come, what objects torn down half-made by it say as they go is not shown (the command is ending,
    interrupted); before, anything is shown as Python shows it."""
    exc = unraisable.exc_value
    if not RECEIVED:
        sys.__unraisablehook__(unraisable)
    elif isinstance(exc, KeyboardInterrupt) and len(_SENT_AGAIN) < len(RECEIVED):
        _SENT_AGAIN.append(RECEIVED[-1])
        _thread.start_new_thread(_send_again, (signal.SIGTERM if isinstance(exc, Terminated) else signal.SIGINT,))


def received_status(index: int = 0) -> int:
    """The exit status of a command ended by the signal numbered ``index`` among those it took."""
    return EXIT_TERMINATED if RECEIVED[index] == signal.SIGTERM else EXIT_INTERRUPTED


def interrupted_status(exc: BaseException) -> int:
    """The exit status of a command ended by ``exc`` (an interrupt, or an error raised from one)."""
    terminated = isinstance(exc, Terminated) or isinstance(exc.__cause__, Terminated)
    return EXIT_TERMINATED if terminated else EXIT_INTERRUPTED


def run() -> None:
    """Console-script entry point."""
    sys.unraisablehook = redeliver
    _Watch.main_thread = _thread.get_ident()
    try:
        signal.signal(signal.SIGUSR2, recheck)
        signal.signal(signal.SIGINT, interrupt)
        signal.signal(signal.SIGTERM, terminate)
        # A launcher that starts the command with both signals blocked (so that none is lost or half-handled
        # while the interpreter starts) has them delivered now, to these handlers, inside this ``try``.
        signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT, signal.SIGTERM})
        from .main import main

        status = main()
    except KeyboardInterrupt as exc:  # before main could catch it: pending at the unblock, or while imports load
        taken()
        print("interrupted", file=sys.stderr)
        status = interrupted_status(exc)
    except Exception as exc:  # noqa: BLE001 - while the command's modules load: no traceback
        if not RECEIVED:
            print(f"sensorplan: internal error while loading: {type(exc).__name__}: {exc}", file=sys.stderr)
            sys.exit(1)
        # An interrupt that came out as another error (Python wraps one raised in a class's ``__set_name__``,
        # a dataclass field, in a RuntimeError; a C extension's import reports it as an ImportError): it ends
        # as the interrupt, below.
        status = 1
    taken()
    if RECEIVED and status not in (EXIT_INTERRUPTED, EXIT_TERMINATED):  # its interrupt was dropped or turned
        print("interrupted", file=sys.stderr)
        status = received_status()
    if status in (EXIT_INTERRUPTED, EXIT_TERMINATED):
        # Stop now: what was written is flushed, and tearing the interpreter down
        # (pybullet, pgmpy) would keep the user waiting, or be interrupted again.
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        signal.signal(signal.SIGTERM, signal.SIG_IGN)
        for stream in (sys.stdout, sys.stderr):
            try:
                stream.flush()
            except (OSError, ValueError):
                pass
        os._exit(status)
    sys.exit(status)
