"""What the event log records: one kind per event, each with its typed payload.

A record on disk is ``{"t": seconds, "event": kind, ...payload}`` (the ``--log``
format, one JSON object per line); here each kind is an :class:`EventKind` and its
payload a frozen dataclass, so that a writer cannot misspell a kind or a field.

>>> GrantEvent("finder", "finder_sonars", {"vehicle": 100.0}, 0.15).fields()
{'module': 'finder', 'model': 'finder_sonars', 'sensors': {'vehicle': 100.0}, 'ratio': 0.15}
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from enum import StrEnum
from typing import Any, ClassVar


class EventKind(StrEnum):
    """Every kind of event the planner, the task execution and the door scenario log."""

    TASK_START = "task_start"
    REQUEST = "request"
    EVALUATION = "evaluation"
    GRANT = "grant"
    REJECT = "reject"
    PREEMPT = "preempt"
    REPORT = "report"
    LATE_REPORT = "late_report"
    BELIEF_UPDATE = "belief_update"
    PROTOCOL_ERROR = "protocol_error"
    REPOSSESS = "repossess"
    ACTUATOR_ACTION = "actuator_action"
    TASK_END = "task_end"
    TEC_TASK = "tec_task"
    TEC_STATE = "tec_state"
    TEC_DONE = "tec_done"
    MOTION = "motion"
    OUTCOME = "outcome"


@dataclass(frozen=True)
class Event:
    """An event's payload; :attr:`kind` says which event it is."""

    kind: ClassVar[EventKind]

    def fields(self) -> dict[str, Any]:
        """The payload as the log writes it, field by field, in order."""
        return {f.name: getattr(self, f.name) for f in fields(self)}


@dataclass(frozen=True)
class TaskStartEvent(Event):
    kind = EventKind.TASK_START
    task: str
    modules: list[str]
    state: dict[str, float]


@dataclass(frozen=True)
class RequestEvent(Event):
    kind = EventKind.REQUEST
    module: str
    model: str
    sensors: dict[str, float]


@dataclass(frozen=True)
class EvaluationEvent(Event):
    """A round of the grant-sensor state: every request's row as ``door --json`` gives it."""

    kind = EventKind.EVALUATION
    cycle: int
    delta: float
    beliefs: dict[str, float]
    state: dict[str, float]
    requests: list[dict[str, Any]]


@dataclass(frozen=True)
class GrantEvent(Event):
    kind = EventKind.GRANT
    module: str
    model: str
    sensors: dict[str, float]
    ratio: float | None


@dataclass(frozen=True)
class RejectEvent(Event):
    kind = EventKind.REJECT
    module: str
    model: str
    reason: str


@dataclass(frozen=True)
class PreemptEvent(Event):
    kind = EventKind.PREEMPT
    module: str
    model: str
    ratio: float | None
    reason: str


@dataclass(frozen=True)
class ReportEvent(Event):
    """A report taken in; ``state`` is the state variables when it was granted, what it was made in."""

    kind = EventKind.REPORT
    module: str
    model: str
    report: str
    changes: dict[str, float]
    state: dict[str, float]


@dataclass(frozen=True)
class LateReportEvent(Event):
    kind = EventKind.LATE_REPORT
    module: str
    report: str


@dataclass(frozen=True)
class BeliefUpdateEvent(Event):
    kind = EventKind.BELIEF_UPDATE
    variable: str
    how: str
    beliefs: dict[str, float]


@dataclass(frozen=True)
class ProtocolErrorEvent(Event):
    kind = EventKind.PROTOCOL_ERROR
    module: str
    fault: str
    message: str


@dataclass(frozen=True)
class RepossessEvent(Event):
    kind = EventKind.REPOSSESS
    module: str
    model: str


@dataclass(frozen=True)
class ActuatorActionEvent(Event):
    kind = EventKind.ACTUATOR_ACTION
    action: str
    eu: dict[str, float]
    reason: str
    beliefs: dict[str, float]


@dataclass(frozen=True)
class TaskEndEvent(Event):
    kind = EventKind.TASK_END
    task: str
    sensing_time: float


@dataclass(frozen=True)
class TecTaskEvent(Event):
    kind = EventKind.TEC_TASK
    task: str


@dataclass(frozen=True)
class TecStateEvent(Event):
    kind = EventKind.TEC_STATE
    task: str
    state: str


@dataclass(frozen=True)
class TecDoneEvent(Event):
    kind = EventKind.TEC_DONE
    task: str
    exit: str


@dataclass(frozen=True)
class MotionEvent(Event):
    kind = EventKind.MOTION
    task: str
    distance: float
    uncertainty: float


@dataclass(frozen=True)
class OutcomeEvent(Event):
    """How a run ended, written last: the task, the description files' digest
    (:attr:`~sensorplan.descriptions.loader.Descriptions.digest`), the action and the utility it realised,
    and the truth where the world knows it (a simulation's; a robot's log has none).  What is learned from
    a log (``sensorplan learn --log``) is learned from these."""

    kind = EventKind.OUTCOME
    task: str
    files: str
    actuator_action: str
    utility: float
    truth: dict[str, str]
