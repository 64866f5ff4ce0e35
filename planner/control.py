"""Control of a planning-level task (fig. 4.3) with the timing of chapter 5.

Task start -> the modules are told they are wanted -> wait (bus driver) -> grant
sensor (token passing; granted, unexpired requests re-evaluated at their remaining
time and preempted when they lose, sec. 5.4) -> granted modules work and report ->
beliefs and state update -> wait again ... until acting (A_0) beats every request:
then the best actuator action is performed, every token re-possessed and the
modules told to stop.  Every step goes to the event log.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from sensorplan.descriptions.compile import Compiled, State, compile_task
from sensorplan.descriptions.loader import Descriptions
from sensorplan.descriptions.errors import DescriptionError, clip, shown
from sensorplan.descriptions.limits import MESSAGE_VALUE_CHARS
from sensorplan.descriptions.model import Request
from sensorplan.influence import SensoryAction, action_values
from sensorplan.influence import sensing
from sensorplan.influence.sensing import valuation

from .beliefs import bayes_update, depends_on
from .bus import BusDriver
from .clock import Clock
from .grants import allocate
from .log import EventLog
from .modules import Grant, Link, PurposiveModule, Reported, Requested
from .progress import ProgressWatch
from .protocol import Fault, Violation, report_violation, request_violation


class World(Protocol):
    def variables(self) -> Mapping[str, float]:
        """The state variables the world supplies now (e.g. ``uncertainty``)."""

    def apply(self, changes: Mapping[str, float]) -> None:
        """State variables changed by a module's work, delivered with its report."""


@dataclass(frozen=True)
class PlannerConfig:
    semantics: sensing.Semantics = "paper"
    bus: BusDriver = BusDriver()
    grant_limit: int | None = 1
    time_limit: float = 3600.0
    #: Granted requests with less than this many seconds left are not re-evaluated (sec. 5.4).
    epsilon: float = 0.5
    #: Sec. 4.4.5: cost a sensor set by its most expensive sensor instead of the sum.
    idle_sensor_cost: bool = False
    #: A grant's deadline: its start plus this many times the time asked for, plus
    #: ``deadline_slack`` seconds.  A module silent past it loses its tokens.
    deadline_factor: float = 3.0
    deadline_slack: float = 10.0


@dataclass
class Cycle:
    """One pass through the grant-sensor state."""

    index: int
    t: float
    delta: float
    beliefs: dict[str, float]
    state: dict[str, float]
    evaluations: list[dict[str, Any]] = field(default_factory=list)
    granted: list[str] = field(default_factory=list)
    preempted: list[str] = field(default_factory=list)
    reports: list[dict[str, Any]] = field(default_factory=list)


@dataclass
class TaskResult:
    task: str
    actuator_action: str
    action_values: dict[str, float]
    cycles: list[Cycle]
    actions: list[str]
    sensing_time: float
    end: str


class TaskControl:
    """One run of one planning-level task."""

    def __init__(self, descriptions: Descriptions, task: str, modules: Sequence[PurposiveModule], world: World,
                 clock: Clock, log: EventLog | None = None, config: PlannerConfig = PlannerConfig()) -> None:
        self.d = descriptions
        self.task = descriptions.task(task)
        self.modules = {m.name: m for m in modules}
        self.world = world
        self.clock = clock
        self.log = log or EventLog()
        self.config = config
        self.watch = ProgressWatch(config.grant_limit, config.time_limit)
        self.links = {name: Link(clock, name) for name in self.modules}
        self.beliefs: dict[str, float] = {}      # tracked beliefs, by world state
        # The latest request of each module for each of its models (one model per sensor
        # alternative, sec. 4.4.3).
        self.pending: dict[tuple[str, str], Request] = {}
        self.running: dict[int, tuple[Grant, SensoryAction]] = {}
        self.cycles: list[Cycle] = []
        self.order: list[str] = []
        #: Modules that broke the protocol: their tokens are taken back and they get no more grants.
        self.faulty: set[str] = set()
        self.issued: dict[int, Grant] = {}   # every grant of this task, by id
        self.reported: set[int] = set()      # grants whose report has been taken in
        self._prior_names = self._prior_dependencies()

    # -- state -------------------------------------------------------------------------
    def _prior_dependencies(self) -> dict[str, frozenset[str]]:
        out = {}
        for variable in self.d.variables(self.task).variables:
            names = frozenset().union(*(self.task.priors[z].names for z in variable.states if z in self.task.priors))
            for z in variable.states:
                out[z] = names
        return out

    def state(self) -> State:
        return State(dict(self.world.variables()), dict(self.beliefs))

    def compile(self, requests: Sequence[Request] = ()) -> Compiled:
        return compile_task(self.d, self.task.name, self.state(), requests)

    # -- the protocol ------------------------------------------------------------------
    def _fault(self, module: object, violation: Violation) -> None:
        """Log a protocol error; a module of the task loses its tokens and gets no more grants."""
        name = module if isinstance(module, str) and module in self.modules else None
        shown_name = name or (clip(module, MESSAGE_VALUE_CHARS) if isinstance(module, str) else "unknown")
        self.log.write(self.clock.now(), "protocol_error", module=shown_name,
                       fault=violation.fault.name.lower(), message=str(violation))
        if name is None or name in self.faulty:
            return
        self.faulty.add(name)
        for key in [k for k in self.pending if k[0] == name]:
            del self.pending[key]
        for gid, (grant, _) in list(self.running.items()):
            if grant.module == name:
                del self.running[gid]
                self.log.write(self.clock.now(), "repossess", module=name, model=grant.request.model)

    def _tell(self, name: str, method: str, *args: Any) -> None:
        """Call one of module ``name``'s protocol methods; an exception is the module's fault."""
        try:
            getattr(self.modules[name], method)(*args, self.links[name])
        except Exception as exc:  # noqa: BLE001 - any failure of a module is a protocol error
            self._fault(name, Violation(Fault.RAISED, f"{method}() raised {type(exc).__name__}: "
                                                      f"{clip(str(exc))}"))

    def _deadline(self, grant: Grant) -> float:
        return grant.start + self.config.deadline_factor * grant.duration + self.config.deadline_slack

    def _expire(self) -> None:
        """Take the tokens back from every module silent past its grant's deadline."""
        now = self.clock.now()
        for grant, _ in list(self.running.values()):
            if now >= self._deadline(grant):
                self._fault(grant.module, Violation(Fault.NO_REPORT, f"granted {grant.request.label()} at "
                                                                     f"{grant.start:g} s, silent at {now:g} s"))

    # -- events ------------------------------------------------------------------------
    def _on_request(self, event: Requested) -> None:
        if event.module not in self.modules:
            self._fault(event.module, Violation(Fault.UNKNOWN_MODULE, f"a request from {shown(event.module)}"))
            return
        if event.module in self.faulty:
            return
        violation = request_violation(self.d, self.task, event.module, event.request)
        if violation is not None:
            self._fault(event.module, violation)
            return
        self.pending[(event.module, event.request.model)] = event.request
        self.log.write(self.clock.now(), "request", module=event.module, model=event.request.model,
                       sensors=dict(event.request.times))

    def _report_violation(self, event: Reported) -> Violation | None:
        issued = self.issued.get(event.grant) if isinstance(event.grant, int) else None
        if issued is None or issued.module != event.module:
            return Violation(Fault.NOT_GRANTED, f"{event.module} reported on grant {shown(event.grant)}")
        if event.grant in self.reported:
            return Violation(Fault.SECOND_REPORT, f"grant {event.grant} ({issued.request.label()})")
        reports = self.d.models[issued.request.model].report_names()
        return report_violation(event.report, reports, event.changes, self.world.variables())

    def _on_report(self, event: Reported) -> None:
        now = self.clock.now()
        if event.module not in self.modules:
            self._fault(event.module, Violation(Fault.UNKNOWN_MODULE, f"a report from {shown(event.module)}"))
            return
        if event.module in self.faulty:
            return
        violation = self._report_violation(event)
        if violation is not None:
            self._fault(event.module, violation)
            return
        self.reported.add(event.grant)
        if event.grant not in self.running:
            self.log.write(now, "late_report", module=event.module, report=event.report)
            return
        grant, action = self.running.pop(event.grant)
        self.world.apply(event.changes)
        self.log.write(now, "report", module=event.module, model=grant.request.model, report=event.report,
                       changes=dict(event.changes))
        compiled = self.compile()
        variable = compiled.grouping.variable_of(self.d.models[grant.request.model].state_names()[0])
        if any(depends_on(self._prior_names[z], event.changes) for z in variable.states):
            for z in variable.states:
                self.beliefs.pop(z, None)
            how = "re-derived from the state"
        else:
            prior = np.array([compiled.priors[z] for z in variable.states])
            posterior = bayes_update(prior, action, event.report)
            self.beliefs.update({z: float(p) for z, p in zip(variable.states, posterior)})
            how = "Bayes rule"
        after = self.compile().priors
        self.log.write(self.clock.now(), "belief_update", variable=variable.name, how=how,
                       beliefs={z: after[z] for z in variable.states})
        if self.cycles:
            self.cycles[-1].reports.append({"module": event.module, "report": event.report,
                                            "variable": variable.name,
                                            "beliefs": {z: after[z] for z in variable.states},
                                            "changes": dict(event.changes)})
        for name in self.modules:
            if name not in self.faulty:
                self._tell(name, "updated")

    async def _handle(self, event: Any) -> None:
        if isinstance(event, Reported):
            self._on_report(event)
        else:
            self._fault(getattr(event, "module", None), Violation(Fault.UNKNOWN_MESSAGE, shown(event)))

    # -- the grant-sensor state --------------------------------------------------------
    def _ratios(self, problem, valued) -> np.ndarray:
        """Eq. 4.4 for every request, or with the idle-sensor rule the dearest sensor's cost (4.4.5)."""
        if not self.config.idle_sensor_cost:
            return valued.ratio
        return valued.evsi / np.array([max(problem.sensory_action(n).costs) for n in valued.names])

    def _plan(self) -> Cycle:
        now = self.clock.now()
        module_of = {}
        requests: list[Request] = []
        limited: list[tuple[str, Request]] = []
        for (name, model), request in list(self.pending.items()):
            if not self.watch.may_grant(name):
                del self.pending[(name, model)]
                limited.append((name, request))
                self._tell(name, "rejected", request, "grant limit")
                self.log.write(now, "reject", module=name, model=request.model, reason="grant limit")
                continue
            requests.append(request)
            module_of[request.label()] = (name, None)
        held: dict[str, int] = {}
        for gid, (grant, _) in self.running.items():
            left = grant.remaining(now)
            if left < self.config.epsilon:
                for s in grant.request.sensors:
                    held[s] = held.get(s, 0) + 1
                continue
            rest = Request(grant.request.model, {s: max(t - (now - grant.start), self.config.epsilon)
                                                 for s, t in grant.request.times.items()})
            if rest.label() in module_of:
                continue
            requests.append(rest)
            module_of[rest.label()] = (grant.module, gid)
        compiled = self.compile(requests)
        cycle = Cycle(len(self.cycles) + 1, now, compiled.problem.delta, dict(compiled.priors),
                      dict(self.world.variables()))
        for name, request in limited:
            cycle.evaluations.append({"module": name, "model": request.model, "sensors": dict(request.times),
                                      "cost": None, "evsi": None, "ratio": None, "granted": False,
                                      "reason": "grant limit", "running": False})
        problem = compiled.problem
        valued = valuation(problem, self.config.semantics)
        ratios = self._ratios(problem, valued)
        for label, ratio in zip(valued.names, ratios.tolist()):
            if not math.isfinite(ratio):
                raise DescriptionError.at(self.task.where, f"task '{self.task.name}': the ratio (eq. 4.4) of "
                                                           f"{label} is {ratio}; its sensors' costs are too small")
        tokens = {name: s.tokens - held.get(name, 0) for name, s in self.d.sensors.items()}
        granted, reasons = allocate(ratios, [compiled.requests[n].sensors for n in valued.names], tokens,
                                    problem.delta, [module_of[n][0] for n in valued.names])
        for label, evsi, cost, ratio, is_granted, reason in zip(
                valued.names, valued.evsi.tolist(), valued.cost.tolist(), ratios.tolist(), granted.tolist(), reasons):
            name, gid = module_of[label]
            request = compiled.requests[label]
            entry = {"module": name, "model": request.model, "sensors": dict(request.times),
                     "cost": cost, "evsi": evsi, "ratio": ratio, "granted": is_granted, "reason": reason,
                     "running": gid is not None}
            cycle.evaluations.append(entry)
            if gid is not None:
                if not is_granted and gid in self.running:
                    grant, _ = self.running.pop(gid)
                    self._tell(name, "preempted", grant)
                    cycle.preempted.append(name)
                    self.log.write(now, "preempt", module=name, model=request.model, ratio=ratio,
                                   reason=reason)
                continue
            self.pending.pop((name, request.model), None)
            if name in self.faulty:
                continue
            if is_granted:
                grant = Grant(name, request, now)
                self.running[grant.id] = (grant, problem.sensory_action(label))
                self.issued[grant.id] = grant
                self.watch.granted(name)
                self.order.append(name)
                cycle.granted.append(name)
                self.log.write(now, "grant", module=name, model=request.model, sensors=dict(request.times),
                               ratio=ratio)
                self._tell(name, "granted", grant)
            else:
                self._tell(name, "rejected", request, reason)
                self.log.write(now, "reject", module=name, model=request.model, reason=reason)
        self.log.write(now, "evaluation", cycle=cycle.index, delta=cycle.delta, beliefs=cycle.beliefs,
                       state=cycle.state, requests=cycle.evaluations)
        self.cycles.append(cycle)
        return cycle

    # -- the task ----------------------------------------------------------------------
    async def run(self) -> TaskResult:
        start = self.clock.now()
        self.log.write(start, "task_start", task=self.task.name, modules=list(self.modules),
                       state=dict(self.world.variables()))
        for name in self.modules:
            self._tell(name, "start")
        end = "A0"
        while True:
            limit = min([start + self.config.time_limit, *(self._deadline(g) for g, _ in self.running.values())])
            requests = await self.config.bus.collect(
                self.clock, lambda e: isinstance(e, Requested), self._handle,
                wait_forever=bool(self.running), limit=limit)
            for event in requests:
                self._on_request(event)
            self._expire()
            if self.watch.out_of_time(self.clock.now() - start):
                end = "time limit"
                break
            if not self.pending and self.running:
                continue  # nothing to decide: wait for the working modules
            cycle = self._plan()
            if self.watch.cycling(tuple(cycle.granted), cycle.beliefs, cycle.state):
                end = "cycle"
                break
            if not self.running:
                break
        return self._finish(start, end)

    def _finish(self, start: float, end: str) -> TaskResult:
        now = self.clock.now()
        for grant, _ in list(self.running.values()):
            self._tell(grant.module, "preempted", grant)
            self.log.write(now, "repossess", module=grant.module, model=grant.request.model)
        self.running.clear()
        compiled = self.compile()
        eu = dict(zip(compiled.problem.actions, map(float, action_values(compiled.problem))))
        action, _ = sensing.uninformed(compiled.problem)
        self.log.write(now, "actuator_action", action=action, eu=eu, reason=end, beliefs=dict(compiled.priors))
        for name in self.modules:
            self._tell(name, "stop")
            self.links[name].open = False
        self.log.write(now, "task_end", task=self.task.name, sensing_time=now - start)
        return TaskResult(self.task.name, action, eu, self.cycles, self.order, now - start, end)
