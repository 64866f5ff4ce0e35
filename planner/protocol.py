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
from collections.abc import Collection, Mapping
from dataclasses import dataclass
from enum import Enum

from sensorplan.descriptions.compile import check_state_value
from sensorplan.descriptions.errors import shown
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


@dataclass(frozen=True)
class Violation:
    """A fault, with what exactly was wrong."""

    fault: Fault
    detail: str

    def __str__(self) -> str:
        return f"{self.fault.value}: {self.detail}"


def request_violation(descriptions: Descriptions, task: Task, module: str, request: object,
                      module_of: Mapping[str, str | None] | None = None) -> Violation | None:
    """Why ``request`` from ``module`` breaks the protocol, or None.

    ``module_of`` may give the module of each of the task's models, made once
    (:attr:`~sensorplan.descriptions.compile.TaskCompiler.module_of`).
    """
    if not isinstance(request, Request):
        return Violation(Fault.BAD_REQUEST, f"{shown(request)} is not a Request")
    model = descriptions.models.get(request.model) if isinstance(request.model, str) else None
    owner = None if model is None else (module_of[model.name] if module_of is not None and model.name in module_of
                                        else model.module(task.module_set()))
    if model is None or owner != module:
        return Violation(Fault.FOREIGN_MODEL, f"{module} asked for {shown(request.model)}")
    if not request.times:
        return Violation(Fault.BAD_REQUEST, f"{request.model}: no sensors named")
    for sensor, seconds in request.times.items():
        if sensor not in descriptions.sensors:
            return Violation(Fault.BAD_REQUEST, f"{request.model}: no sensor named {shown(sensor)}")
        if not isinstance(seconds, (int, float)) or isinstance(seconds, bool) or not (
                math.isfinite(seconds) and seconds > 0):
            return Violation(Fault.BAD_REQUEST, f"{request.model}: {sensor} for {shown(seconds)} seconds")
    return None


def report_violation(report: object, reports: Collection[str], changes: object,
                     variables: Mapping[str, float]) -> Violation | None:
    """Why a report (one of ``reports``) with state ``changes`` breaks the protocol, or None.

    ``variables`` are the state variables the world has.
    """
    if not isinstance(report, str) or report not in reports:
        return Violation(Fault.UNKNOWN_REPORT, f"{shown(report)} is not one of {', '.join(reports)}")
    if not isinstance(changes, Mapping):
        return Violation(Fault.BAD_CHANGE, f"{shown(changes)} is not a mapping of state variables")
    for name, value in changes.items():
        if name not in variables:
            return Violation(Fault.BAD_CHANGE, f"{shown(name)} is not a state variable of the world "
                                               f"({', '.join(variables) or 'none'})")
        try:
            check_state_value(name, value)
        except ValueError as exc:
            return Violation(Fault.BAD_CHANGE, str(exc))
    return None
