"""The sensor planner of chapters 4-5: requests, tokens and grants, task control,
bus-driver timing, progress watch, preemption and the event log."""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

#: Where each public name lives; submodules are imported on first use, so that importing the
#: package (the command line's parser) loads no maths.
_WHERE = {
    "BusDriver": "bus", "Clock": "clock", "RealClock": "clock", "SimulatedClock": "clock",
    "Conformance": "conformance", "ModuleCheckError": "conformance", "check_module": "conformance",
    "BeliefReport": "control", "Cycle": "control", "PlannerConfig": "control", "TaskControl": "control",
    "TaskEnd": "control", "TaskResult": "control", "World": "control", "Decision": "grants", "Evaluation": "grants",
    "grant_round": "grants", "GrantReason": "grant_rules", "GrantRule": "grant_rules", "EventLog": "log",
    "Grant": "modules", "Link": "modules", "PurposiveModule": "modules", "Reported": "modules",
    "Requested": "modules", "SweepPoint": "sweeps", "sweep": "sweeps", "VoiReport": "voi",
    "value_of_information": "voi",
}

__all__ = sorted(_WHERE, key=str)


def __getattr__(name: str) -> Any:
    module = _WHERE.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{module}", __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_WHERE))


if TYPE_CHECKING:
    from .bus import BusDriver
    from .clock import Clock, RealClock, SimulatedClock
    from .conformance import Conformance, ModuleCheckError, check_module
    from .control import BeliefReport, Cycle, PlannerConfig, TaskControl, TaskEnd, TaskResult, World
    from .grant_rules import GrantReason, GrantRule
    from .grants import Decision, Evaluation, grant_round
    from .log import EventLog
    from .modules import Grant, Link, PurposiveModule, Reported, Requested
    from .sweeps import SweepPoint, sweep
    from .voi import VoiReport, value_of_information
