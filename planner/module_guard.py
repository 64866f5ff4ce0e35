"""Plug-in modules behind a deadline: every call into one runs on a thread of its own and must return in time.

A plug-in module is code the planner does not know.  :class:`GuardedModule` stands
for it: each protocol call (``start``, ``granted``, ...) and the one read of its
``name`` run on the module's own thread, and the planner waits at most
:data:`CALL_DEADLINE` seconds of wall time for it.  A call that does not return in
time raises :class:`~sensorplan.planner.protocol.ModuleBlocked`: the planner cuts the
module off (a ``blocked`` fault) and the task goes on; the stuck thread is a daemon
and is abandoned.

The module speaks through a line of its own (:class:`_Line`) whose messages are
copied to plain values on the module's thread (so that no method of the module's
objects runs on the planner's) and handed to the planner's line when the call
returns.  A plug-in module therefore speaks during the planner's calls, which is
what the protocol asks (sec. 4.1: a module answers a call with its request or its
report, delayed by the time its work takes).

Why a thread per module rather than a process: a call through the module's thread
costs about 20 microseconds (measured; a new thread per call cost 430) and keeps the
module's objects in reach of its world; a process would cost milliseconds a call and
a copy of the world.  A thread cannot be killed, so a module that blocks for ever
keeps a thread and its memory until the command ends; it gets no more calls.  The
thread ends when the task tells the module to stop.
"""

from __future__ import annotations

import math
import queue
import threading
from collections.abc import Callable, Mapping
from typing import Any

from sensorplan.descriptions.model import Request
from sensorplan.planner.modules import Grant, Link, PurposiveModule
from sensorplan.planner.protocol import ModuleBlocked, plain_number, plain_str

#: How long, in wall-clock seconds, the planner waits for one call into a plug-in module.
CALL_DEADLINE = 5.0
#: The most messages one call may leave (more is a flood, refused as the planner's check would).
MAX_CALL_MESSAGES = 10_000


class GuardedModule:
    """A plug-in module whose every call runs on its own thread, with a deadline (module docstring)."""

    def __init__(self, module: object, deadline: float | None = None) -> None:
        self._module: Any = module
        self._deadline = CALL_DEADLINE if deadline is None else deadline
        self._stuck: str | None = None
        self._lock = threading.Lock()
        self._calls: queue.SimpleQueue = queue.SimpleQueue()
        self._answers: queue.SimpleQueue = queue.SimpleQueue()
        self._thread: threading.Thread | None = None
        self._name: Any = None
        self._name_error: BaseException | None = None
        try:
            self._name = self._call("name", lambda: getattr(module, "name"), None)
        except ModuleBlocked as exc:
            self._name_error = exc
        except BaseException as exc:  # noqa: BLE001 - what reading its name raised is raised again when asked
            self._name_error = exc

    @property
    def wrapped(self) -> object:
        """The plug-in's module this one stands for."""
        return self._module

    @property
    def name(self) -> Any:
        """The module's name as it was read once; what reading it raised, again."""
        if self._name_error is not None:
            raise self._name_error
        return self._name

    def start(self, link: Link) -> None:
        self._call("start", lambda line: self._module.start(line), link)

    def granted(self, grant: Grant, link: Link) -> None:
        self._call("granted", lambda line: self._module.granted(grant, line), link)

    def rejected(self, request: Request, decision: Any, link: Link) -> None:
        self._call("rejected", lambda line: self._module.rejected(request, decision, line), link)

    def preempted(self, grant: Grant, link: Link) -> None:
        self._call("preempted", lambda line: self._module.preempted(grant, line), link)

    def updated(self, link: Link) -> None:
        self._call("updated", lambda line: self._module.updated(line), link)

    def stop(self, link: Link) -> None:
        self._call("stop", lambda line: self._module.stop(line), link)

    def _call(self, method: str, call: Callable[..., object], link: Link | None) -> Any:
        """Run ``call`` on the module's thread, wait for it at most the deadline, then hand its messages to
        ``link``."""
        with self._lock:
            if self._stuck is not None:
                raise ModuleBlocked(f"{method}(): the module has not returned from {self._stuck}() yet")
            line = _Line(link) if link is not None else None
            if self._thread is None or not self._thread.is_alive():
                self._thread = threading.Thread(target=_serve, args=(self._calls, self._answers),
                                                name="plug-in module", daemon=True)
                self._thread.start()
            self._calls.put((call, line))
            try:
                failed, value = self._answers.get(timeout=self._deadline)
            except queue.Empty:
                self._stuck = method
                if line is not None:
                    line.close()
                raise ModuleBlocked(f"{method}() did not return within {self._deadline:g} s") from None
            if method == "stop":  # the task is over: the thread ends (a later call starts another)
                self._calls.put(None)
                self._thread = None
            if failed:
                raise value
            if line is not None:
                line.deliver()
            return value


def _serve(calls: queue.SimpleQueue, answers: queue.SimpleQueue) -> None:
    """A guarded module's thread: each call run, its value or what it raised answered, until told to end."""
    while True:
        job = calls.get()
        if job is None:
            return
        call, line = job
        try:
            answers.put((False, call(line) if line is not None else call()))
        except BaseException as exc:  # noqa: BLE001 - handed to the planner, whose fault it is
            answers.put((True, exc))


class _Line:
    """The line a guarded module holds during one call: its messages kept, as plain values, until the call
    returns; after the call, or once it has overrun, nothing it sends is kept."""

    def __init__(self, link: Link) -> None:
        self._link = link
        self._now = link.now()
        self._messages: list[Callable[[], None]] = []
        self._open = True

    @property
    def module(self) -> str:
        return self._link.module

    @property
    def open(self) -> bool:
        return self._open and self._link.open

    def now(self) -> float:
        """The task's time when the call began (it does not move while a module works)."""
        return self._now

    def request(self, request: Request, delay: float = 0.0) -> None:
        if self._keep():
            plain = _plain_request(request)
            seconds = _plain_delay(delay)
            self._messages.append(lambda: self._link.request(plain, seconds))  # type: ignore[arg-type]

    def report(self, grant: Grant, report: str, delay: float, changes: Mapping[str, float] | None = None) -> None:
        if self._keep():
            gid = getattr(grant, "id", None)
            plain = plain_str(report)
            copied = _plain_changes(changes)
            seconds = _plain_delay(delay)
            self._messages.append(lambda: self._link.report(_GrantId(gid), plain, seconds, copied))  # type: ignore

    def _keep(self) -> bool:
        if not self.open:
            return False
        if len(self._messages) >= MAX_CALL_MESSAGES:
            raise RuntimeError(f"more than {MAX_CALL_MESSAGES} messages in one call")
        return True

    def deliver(self) -> None:
        """Hand the call's messages to the planner's line, on the planner's thread."""
        self._open = False
        for message in self._messages:
            message()

    def close(self) -> None:
        self._open = False
        self._messages.clear()


class _GrantId:
    """A grant as a guarded module's report names it: its id only."""

    __slots__ = ("id",)

    def __init__(self, gid: object) -> None:
        self.id = gid if type(gid) is int else None


def _plain_request(request: object) -> object:
    """A request read on the module's thread: a Request of plain values, or a plain stand-in the planner
    refuses (nothing of the module's runs on the planner's thread)."""
    if not isinstance(request, Request):
        return f"a {type(request).__name__}"
    model = plain_str(request.model)
    times: dict[str, float] = {}
    for key, value in list(dict(request.times).items())[:MAX_CALL_MESSAGES]:
        sensor, seconds = plain_str(key), plain_number(value)
        if sensor is None or seconds is None:
            return f"a request of {type(key).__name__} to {type(value).__name__}"
        times[sensor] = seconds
    if model is None:
        return f"a request for a {type(request.model).__name__}"
    try:
        return Request(model, times)
    except (ValueError, OverflowError):
        return f"a request for {model} that cannot be written"


def _plain_changes(changes: object) -> object:
    if changes is None:
        return {}
    if not isinstance(changes, Mapping):
        return f"a {type(changes).__name__}"
    out: dict[str, float] = {}
    for key, value in list(changes.items())[:MAX_CALL_MESSAGES + 1]:
        name, number = plain_str(key), plain_number(value)
        if name is None or number is None:
            return f"a mapping of {type(key).__name__} to {type(value).__name__}"
        out[name] = number
    return out


def _plain_delay(delay: object) -> float:
    number = plain_number(delay)
    return math.nan if number is None else number


def guarded(module: PurposiveModule, deadline: float | None = None) -> PurposiveModule:
    """``module`` behind a deadline (:class:`GuardedModule`), as a purposive module."""
    return GuardedModule(module, deadline)
