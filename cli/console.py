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
"""

from __future__ import annotations

import _thread
import os
import signal
import sys
import time

EXIT_INTERRUPTED, EXIT_TERMINATED = 130, 143


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised where the process is: a kind of interrupt, so that whatever cleans up after Ctrl-C
    cleans up after it too."""


#: Every signal the handlers took, in order: Python drops an exception raised where it cannot be (a
#: garbage-collector callback, a ``__del__``), and a command that ends after one still ends interrupted.
RECEIVED: list[int] = []


def interrupt(signum: int, frame: object) -> None:
    """The SIGINT handler: an interrupt now, even inside ``asyncio.run``."""
    RECEIVED.append(signum)
    raise KeyboardInterrupt


def terminate(signum: int, frame: object) -> None:
    """The SIGTERM handler."""
    RECEIVED.append(signum)
    raise Terminated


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


def interrupted_status(exc: BaseException) -> int:
    """The exit status of a command ended by ``exc`` (an interrupt, or an error raised from one)."""
    terminated = isinstance(exc, Terminated) or isinstance(exc.__cause__, Terminated)
    return EXIT_TERMINATED if terminated else EXIT_INTERRUPTED


def run() -> None:
    """Console-script entry point."""
    sys.unraisablehook = redeliver
    try:
        signal.signal(signal.SIGINT, interrupt)
        signal.signal(signal.SIGTERM, terminate)
        # A launcher that starts the command with both signals blocked (so that none is lost or half-handled
        # while the interpreter starts) has them delivered now, to these handlers, inside this ``try``.
        signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT, signal.SIGTERM})
        from .main import main

        status = main()
    except KeyboardInterrupt as exc:  # before main could catch it: pending at the unblock, or while imports load
        print("interrupted", file=sys.stderr)
        status = interrupted_status(exc)
    if RECEIVED and status not in (EXIT_INTERRUPTED, EXIT_TERMINATED):  # its interrupt was dropped
        print("interrupted", file=sys.stderr)
        status = EXIT_TERMINATED if RECEIVED[0] == signal.SIGTERM else EXIT_INTERRUPTED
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
