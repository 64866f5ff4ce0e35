"""The sensor planner of chapters 4-5: requests, tokens and grants, task control,
bus-driver timing, progress watch, preemption and the event log."""

from __future__ import annotations

from typing import TYPE_CHECKING

from sensorplan.influence.lazy_names import resolver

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


__getattr__, __dir__ = resolver(__name__, _WHERE)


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
