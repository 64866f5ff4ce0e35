"""The sensor planner of chapters 4-5: requests, tokens and grants, task control,
bus-driver timing, progress watch, preemption and the event log."""

from .bus import BusDriver
from .clock import Clock, RealClock, SimulatedClock
from .conformance import Conformance, ModuleCheckError, check_module
from .control import BeliefReport, Cycle, PlannerConfig, TaskControl, TaskEnd, TaskResult, World
from .grants import Decision, Evaluation, GrantReason, grant_round
from .log import EventLog
from .modules import Grant, Link, PurposiveModule, Reported, Requested
from .sweep import SweepPoint, sweep
from .voi import VoiReport, value_of_information

__all__ = [
    "BeliefReport", "BusDriver", "Clock", "Conformance", "Cycle", "Decision", "Evaluation", "EventLog",
    "Grant", "GrantReason", "Link", "ModuleCheckError", "PlannerConfig", "PurposiveModule", "RealClock",
    "Reported", "Requested", "SimulatedClock", "SweepPoint", "TaskControl", "TaskEnd", "TaskResult",
    "VoiReport", "World", "check_module", "grant_round", "sweep", "value_of_information",
]
