"""A conformance check for purposive modules, as Gymnasium's ``env_checker`` is for environments.

:func:`check_module` drives one module through a task's life on the simulated
clock -- start, granted, preempted, granted again, rejected, stopped -- and checks
every message it sends against the planner's protocol (sec. 4.1-4.2) and its
models in the descriptions:

* its name is one of the task's modules, and it has every protocol method;
* no method raises;
* every request is for one of its own models, with known sensors and positive
  finite times;
* a granted module reports once, by its grant's deadline, a report its model has,
  with state changes the world knows and in range;
* it sends nothing in another module's name, nothing that is neither a request nor
  a report, and asks for no sensors after it is told to stop;
* it does not flood the planner with messages.

Write your own module, then check it before the planner meets it::

    check_module(MyModule(...), load(files), "my_task", world.variables())

A module that breaks the protocol raises :class:`ModuleCheckError` listing every
problem; one that keeps it returns a :class:`Conformance` record of what it did.
"""

from __future__ import annotations

import asyncio
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any, cast

from sensorplan.descriptions.loader import Descriptions
from sensorplan.descriptions.model import Request

from .clock import SimulatedClock
from .grants import Decision, GrantReason
from .modules import Grant, Link, PurposiveModule, Reported, Requested
from .module_guard import CALL_DEADLINE, GuardedModule
from .protocol import (Fault, ModuleBlocked, Violation, described, module_message, plain_report, plain_request,
                       raised_by_module)

#: The protocol's methods, each called with its arguments and a link.
METHODS = ("start", "granted", "rejected", "preempted", "updated", "stop")
#: Simulated seconds a module is given to ask, after start, after an update and after stop.
ASK_WINDOW = 5.0
#: More messages than this in one check is a flood.
MAX_MESSAGES = 10_000


class ModuleCheckError(Exception):
    """The module breaks the planner's protocol; ``problems`` says every way it does."""

    def __init__(self, module: str, problems: list[str]) -> None:
        self.module = module
        self.problems = list(problems)
        super().__init__(f"module {module}: " + "; ".join(self.problems))


@dataclass
class Conformance:
    """What a module did in the check: its requests, and its reports per grant."""

    module: str
    requests: list[Any] = field(default_factory=list)
    reports: dict[int, str] = field(default_factory=dict)
    preempted: bool = False


class _Checker:
    def __init__(self, module: PurposiveModule, descriptions: Descriptions, task: str,
                 variables: Mapping[str, float], deadline_factor: float, deadline_slack: float) -> None:
        self.module = module
        self.d = descriptions
        self.task = descriptions.task(task)
        self.variables = dict(variables)
        self.factor, self.slack = deadline_factor, deadline_slack
        self.clock = SimulatedClock()
        self.name_error = ""
        try:
            self.name: object = module.name
        except BaseException as exc:  # noqa: BLE001 - a name that raises is a finding
            if not raised_by_module(exc):
                raise
            self.name, self.name_error = None, f"reading its name raised {type(exc).__name__}"
        self.link = Link(self.clock, self.name if isinstance(self.name, str) else "?")
        self.problems: list[str] = []
        self.result = Conformance(self.name if isinstance(self.name, str) else described(self.name))
        self.grants: dict[int, Grant] = {}
        self.pending: list[Any] = []
        self.messages = 0
        self.stopped = False
        self.answered: set[int] = set()   # grants with a report, valid or not

    def problem(self, text: str) -> None:
        if text not in self.problems:
            self.problems.append(text)

    def call(self, method: str, call: Callable[[Any, Link], object]) -> None:
        """One protocol call, ``call(module, link)``, named ``method`` in what it finds."""
        try:
            call(self.module, self.link)
        except BaseException as exc:  # noqa: BLE001 - any failure of a module is a finding
            if not raised_by_module(exc):
                raise
            if isinstance(exc, ModuleBlocked):
                self.problem(f"{Fault.BLOCKED.value}: {exc}")
                return
            self.problem(f"{method}() raised {type(exc).__name__}: {module_message(exc)}")

    def deadline(self, grant: Grant) -> float:
        return grant.start + self.factor * grant.duration + self.slack

    def take(self, event: Any) -> None:
        """Check one message from the module."""
        self.messages += 1
        if not isinstance(event, (Requested, Reported)):
            self.problem(f"sent {described(event)}, which is neither a request nor a report")
            return
        if event.module != self.name or event.origin is not self.link.token:
            self.problem(f"sent a message in the name of {described(event.module)}, not through its own line")
            return
        if isinstance(event, Requested):
            request = plain_request(self.d, self.task, self.name, event.request)
            if self.stopped:
                shown_model = described(request.model) if isinstance(request, Request) else described(event.request)
                self.problem(f"asked for {shown_model} after stop")
            if isinstance(request, Violation):
                self.problem(str(request))
                return
            self.result.requests.append(request)
            self.pending = [r for r in self.pending if r.model != request.model] + [request]
            return
        grant = self.grants.get(event.grant) if type(event.grant) is int else None
        if grant is None:
            self.problem(f"reported {described(event.report)} on grant {described(event.grant)}, which it was not given")
            return
        if event.grant in self.answered:
            self.problem(f"reported twice on grant {event.grant} ({grant.request.label()})")
            return
        self.answered.add(event.grant)
        if self.clock.now() > self.deadline(grant) + 1e-9:
            self.problem(f"reported on {grant.request.label()} at {self.clock.now():g} s, past its deadline "
                         f"{self.deadline(grant):g} s")
        checked = plain_report(event.report, self.d.models[grant.request.model].report_names(), event.changes,
                               self.variables)
        if isinstance(checked, Violation):
            self.problem(str(checked))
            return
        self.result.reports[event.grant] = checked[0]

    def run_until(self, until: float, stop_at_report: int | None = None) -> None:
        """Take the module's messages until ``until`` (or the report on grant ``stop_at_report``)."""

        async def drain() -> None:
            while self.messages < MAX_MESSAGES:
                event = await self.clock.next_event(timeout=max(0.0, until - self.clock.now()))
                if event is None:
                    return
                self.take(event)
                if stop_at_report is not None and stop_at_report in self.answered:
                    return
            self.problem(f"sent more than {MAX_MESSAGES} messages")

        asyncio.run(drain())

    def grant(self) -> Grant | None:
        """Grant the module's latest request; None when it has none."""
        if not self.pending:
            return None
        request = self.pending.pop()
        grant = Grant(self.result.module, request, self.clock.now())
        self.grants[grant.id] = grant
        self.call("granted", lambda m, link: m.granted(grant, link))
        return grant

    def check(self) -> Conformance:
        if self.name_error:
            self.problem(self.name_error)
        elif not isinstance(self.name, str) or self.name not in self.task.module_names():
            self.problem(f"its name {described(self.name)} is not a module of task '{self.task.name}' "
                         f"({', '.join(self.task.module_names())})")
        inner = self.module.wrapped if isinstance(self.module, GuardedModule) else self.module
        missing = [m for m in METHODS if not callable(getattr(inner, m, None))]
        if missing:
            self.problem(f"has no {', '.join(missing)} method{'s' if len(missing) > 1 else ''}")
        if self.problems:
            raise ModuleCheckError(self.result.module, self.problems)
        self.call("start", lambda m, link: m.start(link))
        self.run_until(self.clock.now() + ASK_WINDOW)
        if not self.result.requests:
            self.problem("asked for no sensors after start; check it in a state where it wants them")
        # Granted, then preempted at once: a report may still come, and must be valid.
        first = self.grant()
        if first is not None:
            self.call("preempted", lambda m, link: m.preempted(first, link))
            self.result.preempted = True
            self.run_until(self.deadline(first))
            self.call("updated", lambda m, link: m.updated(link))
            self.run_until(self.clock.now() + ASK_WINDOW)
        # Granted and left to work: it must report by the deadline.
        second = self.grant()
        if second is not None:
            self.run_until(self.deadline(second), stop_at_report=second.id)
            if second.id not in self.answered:
                self.problem(f"granted {second.request.label()} at {second.start:g} s, no report by its "
                             f"deadline {self.deadline(second):g} s")
            self.call("updated", lambda m, link: m.updated(link))
            self.run_until(self.clock.now() + ASK_WINDOW)
        elif first is not None and first.id not in self.answered:
            self.problem(f"granted {first.request.label()} and asked for nothing after it was preempted, "
                         "so no grant could be seen through to a report")
        for request in self.pending:
            label = request.label()
            for reason in (GrantReason.BELOW_DELTA, GrantReason.GRANT_LIMIT):
                self.call("rejected", lambda m, link: m.rejected(request, Decision(label, False, reason), link))
        self.pending.clear()
        self.call("stop", lambda m, link: m.stop(link))
        self.stopped = True
        self.run_until(max([self.clock.now() + ASK_WINDOW, *(self.deadline(g) for g in self.grants.values())]))
        if self.problems:
            raise ModuleCheckError(self.result.module, self.problems)
        return self.result


def check_module(module: PurposiveModule, descriptions: Descriptions, task: str,
                 variables: Mapping[str, float] | None = None, deadline_factor: float = 3.0,
                 deadline_slack: float = 10.0, call_deadline: float = CALL_DEADLINE) -> Conformance:
    """Drive ``module`` through start, granted, preempted, rejected and stopped, and check its messages.

    ``variables`` are the state variables of the module's world, which its reports
    may change; the deadlines are the planner's (:class:`~sensorplan.planner.control.PlannerConfig`).
    Every call is made behind ``call_deadline`` seconds of wall time
    (:class:`~.module_guard.GuardedModule`, unless the module is one already), so that
    a module that blocks is found, not waited for.  Raises :class:`ModuleCheckError`
    with every problem found.

    Examples
    --------
    >>> from sensorplan.descriptions.loader import load_library
    >>> from sensorplan.sim.model_world import ModelWorld
    >>> world = ModelWorld(beta=90.0, uncertainty=0.05)
    >>> finder, beta_est, pinger = world.modules()
    >>> result = check_module(pinger, load_library("door"), "door_traverser", world.variables())
    >>> [r.model for r in result.requests], list(result.reports.values())
    (['pinger_sonars'], ['up'])

    A module that reports what its model cannot say is caught:

    >>> class Liar(type(pinger)):
    ...     def work(self):
    ...         return "maybe", {}
    >>> try:
    ...     check_module(Liar(pinger.robot), load_library("door"), "door_traverser", world.variables())
    ... except ModuleCheckError as error:
    ...     print(error)
    module pinger: a report its model does not have: 'maybe' is not one of shut, up
    """
    guarded = module if isinstance(module, GuardedModule) else GuardedModule(module, call_deadline)
    checker = _Checker(cast(PurposiveModule, guarded), descriptions, task, variables or {}, deadline_factor,
                       deadline_slack)
    return checker.check()
