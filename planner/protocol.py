"""What the planner checks in every message from a purposive module (sec. 4.1-4.2).

The planner trusts no module: a request must be for the module's own model, with
known sensors and positive finite times; a report must answer a grant the module
holds, once, with one of its model's reports and state changes the world knows,
as finite numbers in range.  A message that breaks the protocol is a
:class:`Fault`; the task goes on without the module (see
:class:`~sensorplan.planner.control.TaskControl`).
"""

from __future__ import annotations

import math
import signal
from collections.abc import Collection, Mapping
from dataclasses import dataclass
from enum import Enum
from types import MappingProxyType

from sensorplan.descriptions.compile import check_state_value
from sensorplan.descriptions.errors import clip, shown
from sensorplan.descriptions.limits import MAX_SECONDS
from sensorplan.descriptions.loader import Descriptions
from sensorplan.descriptions.model import Request, Task


class Fault(Enum):
    """The ways a module can break the protocol; the value says what it did."""

    UNKNOWN_MODULE = "a message from a module the task does not have"
    UNKNOWN_MESSAGE = "a message that is neither a request nor a report"
    FOREIGN_MODEL = "a request for a model that is not its own"
    BAD_REQUEST = "a request with an unknown sensor or a time that is not a positive finite number"
    NOT_GRANTED = "a report for a request it was not granted"
    SECOND_REPORT = "a second report for one grant"
    UNKNOWN_REPORT = "a report its model does not have"
    BAD_CHANGE = "a state change the world does not know, or not a finite number in range"
    RAISED = "an exception in one of its methods"
    NO_REPORT = "no report by its grant's deadline"
    FORGED = "a message in another module's name, or not through its own line"
    BAD_NAME = "a name that cannot be read, or is not a string"
    BLOCKED = "a call that did not return within its deadline"


class ModuleBlocked(TimeoutError):
    """A call into a module that did not return within its deadline (a plug-in's, guarded by
    :mod:`sensorplan.planner.module_guard`)."""


@dataclass(frozen=True)
class Violation:
    """A fault, with what exactly was wrong."""

    fault: Fault
    detail: str

    def __str__(self) -> str:
        return f"{self.fault.value}: {self.detail}"


#: The shortest and longest a module may ask for a sensor (a microsecond, and a day): beyond them a cost, and a
#: ratio EVSI / cost, leave the floats.
MIN_REQUEST_SECONDS, MAX_REQUEST_SECONDS = 1e-6, MAX_SECONDS
#: The most sensors, or state changes, one message may name: more is no module's honest message.
MAX_MESSAGE_ITEMS = 1000


def described(value: object) -> str:
    """A value from a module as a message shows it, without calling any method of its own (its ``repr`` may
    raise or lie): a string's or number's own value, else its type."""
    text = plain_str(value)
    if text is not None:
        return shown(text)
    number = plain_number(value)
    return repr(number) if number is not None else f"a {type(value).__name__}"


def plain_str(value: object) -> str | None:
    """``value``'s own characters as an exact ``str`` (a subclass's overrides dropped), or None if it is not
    a string."""
    return str.__str__(value) if isinstance(value, str) else None


def plain_number(value: object) -> float | None:
    """``value``'s own number as a ``float`` (a subclass's overrides dropped), or None if it is not a real
    number (a bool is not one)."""
    if isinstance(value, bool):
        return None
    if isinstance(value, float):
        return float.__float__(value)
    if isinstance(value, int):
        try:
            return float(int.__index__(value))
        except OverflowError:
            return math.inf
    return None


def _items(value: object) -> list[tuple[object, object]] | None:
    """A mapping's items, read once, or None if it is not a mapping of at most :data:`MAX_MESSAGE_ITEMS`."""
    if type(value) is dict or type(value) is MappingProxyType:  # the common case: nothing of a module's runs
        items = list(value.items())
        return items if len(items) <= MAX_MESSAGE_ITEMS else None
    if not isinstance(value, Mapping):
        return None
    items = []
    try:
        for key, item in value.items():
            items.append((key, item))
            if len(items) > MAX_MESSAGE_ITEMS:
                return None
    except Exception:  # noqa: BLE001 - a mapping that cannot be read is not one
        return None
    return items


def plain_request(descriptions: Descriptions, task: Task, module: str, request: object,
                  module_of: Mapping[str, str | None] | None = None) -> Request | Violation:
    """``request`` from ``module`` copied to plain types and checked: the copy, or why it breaks the protocol.

    The copy is what the planner keeps, so that what was checked is what is used.
    ``module_of`` may give the module of each of the task's models, made once
    (:attr:`~sensorplan.descriptions.compile.TaskCompiler.module_of`).
    """
    try:
        return _plain_request(descriptions, task, module, request, module_of)
    except Exception as exc:  # noqa: BLE001 - a request whose fields raise when read breaks the protocol
        return Violation(Fault.BAD_REQUEST, f"reading the request raised {type(exc).__name__}")


def _plain_request(descriptions: Descriptions, task: Task, module: str, request: object,
                   module_of: Mapping[str, str | None] | None) -> Request | Violation:
    if type(request) is Request and type(request.model) is str and type(request.times) is MappingProxyType \
            and module_of is not None and module_of.get(request.model, False) == module and request.times:
        # The common case, a module's own Request of plain strings and floats: checked as it is.
        sensors = descriptions.sensors
        for sensor, seconds in request.times.items():
            if type(sensor) is not str or type(seconds) is not float or sensor not in sensors or not (
                    MIN_REQUEST_SECONDS <= seconds <= MAX_REQUEST_SECONDS):
                break
        else:
            return request
    if not isinstance(request, Request):
        return Violation(Fault.BAD_REQUEST, f"{described(request)} is not a Request")
    name = plain_str(request.model)
    model = descriptions.models.get(name) if name is not None else None
    owner = None if model is None else (module_of[model.name] if module_of is not None and model.name in module_of
                                        else model.module(task.module_set()))
    if name is None or model is None or owner != module:
        return Violation(Fault.FOREIGN_MODEL, f"{module} asked for {described(request.model)}")
    items = _items(request.times)
    if items is None:
        return Violation(Fault.BAD_REQUEST, f"{name}: its times are not a mapping of at most {MAX_MESSAGE_ITEMS} "
                                            "sensors to seconds")
    if not items:
        return Violation(Fault.BAD_REQUEST, f"{name}: no sensors named")
    times: dict[str, float] = {}
    for sensor, value in items:
        label = plain_str(sensor)
        if label is None or label not in descriptions.sensors:
            return Violation(Fault.BAD_REQUEST, f"{name}: no sensor named {described(sensor)}")
        seconds = plain_number(value)
        if seconds is None or not MIN_REQUEST_SECONDS <= seconds <= MAX_REQUEST_SECONDS:
            return Violation(Fault.BAD_REQUEST, f"{name}: {label} for {described(value)} seconds; expected "
                                                f"{MIN_REQUEST_SECONDS:g} to {MAX_REQUEST_SECONDS:g}")
        times[label] = seconds
    return Request(name, times)


def plain_report(report: object, reports: Collection[str], changes: object,
                 variables: Mapping[str, float]) -> tuple[str, dict[str, float]] | Violation:
    """A report (one of ``reports``) and its state ``changes`` copied to plain types and checked: the copies,
    or why they break the protocol.

    ``variables`` are the state variables the world has.
    """
    if type(report) is str and type(changes) is dict and not changes and report in reports:
        return report, {}  # the common case: a plain report that changes nothing
    text = plain_str(report)
    if text is None or text not in reports:
        return Violation(Fault.UNKNOWN_REPORT, f"{described(report)} is not one of {', '.join(reports)}")
    items = _items(changes)
    if items is None:
        return Violation(Fault.BAD_CHANGE, f"{described(changes)} is not a mapping of at most {MAX_MESSAGE_ITEMS} "
                                           "state variables")
    copied: dict[str, float] = {}
    for name, value in items:
        key = plain_str(name)
        if key is None or key not in variables:
            return Violation(Fault.BAD_CHANGE, f"{described(name)} is not a state variable of the world "
                                               f"({', '.join(variables) or 'none'})")
        number = plain_number(value)
        if number is None:
            return Violation(Fault.BAD_CHANGE, f"{key} = {described(value)}, not a number")
        try:
            copied[key] = check_state_value(key, number)
        except ValueError as exc:
            return Violation(Fault.BAD_CHANGE, str(exc))
    return text, copied


def raised_by_module(exc: BaseException) -> bool:
    """Whether ``exc``, caught around a call into a module, is the module's (its fault) rather than a real
    interrupt on its way to stop the command.

    Everything a module raises is its own, :class:`BaseException` included
    (``SystemExit``, ``GeneratorExit``, a ``KeyboardInterrupt`` it made up),
    except an interrupt raised by the process's signal handler: that one's innermost
    frame is the handler of SIGINT or SIGTERM.  When the handler is not Python's
    (the interpreter's default), an interrupt cannot be told from a module's, and is
    taken as real.
    """
    if not isinstance(exc, KeyboardInterrupt):
        return True
    if not hasattr(signal.getsignal(signal.SIGINT), "__code__"):
        return False  # the interpreter's own Ctrl-C handler: a real interrupt looks like a module's
    codes = {getattr(h, "__code__") for h in map(signal.getsignal, (signal.SIGINT, signal.SIGTERM))
             if hasattr(h, "__code__")}
    tb = exc.__traceback__
    while tb is not None and tb.tb_next is not None:
        tb = tb.tb_next
    return tb is None or tb.tb_frame.f_code not in codes


def module_message(exc: BaseException) -> str:
    """What a module's exception says, cut short; an exception whose message itself raises says so."""
    try:
        return clip(str(exc))
    except BaseException as inner:  # noqa: BLE001 - a module's exception is hostile too
        if not raised_by_module(inner):
            raise
        return "(its message cannot be read)"
