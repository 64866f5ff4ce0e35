"""Control of a planning-level task (fig. 4.3) with the timing of chapter 5.

Task start -> the modules are told they are wanted -> wait (bus driver) -> grant
sensor (token passing; granted, unexpired requests re-evaluated at their remaining
time and preempted when they lose, sec. 5.4) -> granted modules work and report ->
beliefs and state update -> wait again ... until acting (A_0) beats every request:
then the best actuator action is performed, every token re-possessed and the
modules told to stop.  Every step goes to the event log.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict, dataclass, field
from enum import StrEnum
from typing import Any, Protocol


from sensorplan.descriptions.compile import Compiled, State, TaskCompiler
from sensorplan.descriptions.loader import Descriptions
from sensorplan.descriptions.errors import DescriptionError, clip, shown
from sensorplan.descriptions.limits import MESSAGE_VALUE_CHARS
from sensorplan.descriptions.model import Request
from sensorplan.influence import engines
from sensorplan.influence.engines import AUTO
from sensorplan.influence.sensing import Finding, SensoryAction

from . import events
from .beliefs import depends_on, take_in
from .bus import BusDriver
from .clock import Clock
from .grants import Decision, Evaluation, GrantReason, GrantRule
from .log import EventLog
from .memo import DecisionMemo
from .modules import Grant, Link, PurposiveModule, Reported, Requested
from .perturb import Setting, applied
from .progress import ProgressWatch
from .protocol import (Fault, ModuleBlocked, Violation, described, module_message, plain_report, plain_request, plain_str,
                       raised_by_module)


class World(Protocol):
    """What the planner needs of the world: its state variables, and changes reported to it."""

    def variables(self) -> Mapping[str, float]:
        """The state variables the world supplies now (e.g. ``uncertainty``)."""

    def apply(self, changes: Mapping[str, float]) -> None:
        """State variables changed by a module's work, delivered with its report."""


@dataclass(frozen=True)
class PlannerConfig:
    """How the planner grants and when it gives up (chapters 4-5).

    Attributes
    ----------
    semantics
        How a request is valued: ``joint`` (the exact influence diagram) or ``paper``
        (its own variables, fig. 4.4); None: as the task declares.
    bus
        The bus driver: how long to wait for requests before granting (sec. 5.2).
    grant_limit
        Grants per module per task, the progress watch's limit (sec. 5.3); None: no limit.
    time_limit
        Seconds of sensing after which the task acts with what it has.
    epsilon
        Granted requests with less than this many seconds left are not re-evaluated (sec. 5.4).
    grant_rule
        The paper's myopic rule, or the joint one that values concurrent grants together (sec. 4.4.1).
    engine
        What computes the values and the beliefs: a registered engine's name
        (``fast``, ``pgmpy``, ...), or ``auto`` (:func:`sensorplan.influence.engines.choose`).
    settings
        Numbers of the task set to given values in every cycle (:mod:`sensorplan.planner.perturb`),
        for studies of how the outcome depends on them.
    deadline_factor, deadline_slack
        A grant's deadline is its start plus ``deadline_factor`` times the time asked
        for plus ``deadline_slack`` seconds; a module silent past it loses its tokens.
    """

    semantics: str | None = None
    bus: BusDriver = BusDriver()
    grant_limit: int | None = 1
    time_limit: float = 3600.0
    epsilon: float = 0.5
    grant_rule: GrantRule = GrantRule.MYOPIC
    engine: str = AUTO
    settings: tuple[Setting, ...] = ()
    deadline_factor: float = 3.0
    deadline_slack: float = 10.0


class TaskEnd(StrEnum):
    """Why a task stopped sensing and acted."""

    #: Acting now, EU(A_0) = Delta, beat every request (eq. 4.3).
    A0 = "A0"
    #: The task's time limit was reached (sec. 5.3).
    TIME_LIMIT = "time limit"
    #: The same grants came round in the same state again (sec. 5.3).
    CYCLE = "cycle"


@dataclass(frozen=True)
class BeliefReport:
    """A report taken in during a cycle, and the beliefs in every world state after it.

    ``variable`` names the variables the report spoke of (comma-separated when it
    testified about several); in a network a report moves the beliefs in others too.
    """

    module: str
    report: str
    variable: str
    beliefs: dict[str, float]
    changes: dict[str, float]
    #: The model the report is of, and the state variables when it was granted: what it was drawn in.
    model: str = ""
    state: dict[str, float] = field(default_factory=dict)

    def to_json(self) -> dict[str, Any]:
        return asdict(self)


@dataclass
class Cycle:
    """One pass through the grant-sensor state: the state it saw, every request's row, what came of it."""

    index: int
    t: float
    delta: float
    beliefs: dict[str, float]
    state: dict[str, float]
    #: The engine that valued the requests (:mod:`sensorplan.influence.engines`).
    engine: str = "fast"
    evaluations: list[Evaluation] = field(default_factory=list)
    granted: list[str] = field(default_factory=list)
    preempted: list[str] = field(default_factory=list)
    reports: list[BeliefReport] = field(default_factory=list)

    def to_json(self) -> dict[str, Any]:
        return {"cycle": self.index, "t": self.t, "delta": self.delta, "engine": self.engine,
                "beliefs": self.beliefs, "state": self.state, "requests": [e.to_json() for e in self.evaluations],
                "granted": self.granted, "preempted": self.preempted, "reports": [r.to_json() for r in self.reports]}


@dataclass
class TaskResult:
    """How a task ended: the actuator action and its EU, every cycle, the modules granted in order."""

    task: str
    actuator_action: str
    action_values: dict[str, float]
    cycles: list[Cycle]
    actions: list[str]
    sensing_time: float
    end: TaskEnd


class TaskControl:
    """One run of one planning-level task (fig. 4.3) with its modules, in a world, on a clock.

    Examples
    --------
    The door task in the model world, at a small uncertainty:

    >>> import asyncio
    >>> from sensorplan.descriptions import load_library
    >>> from sensorplan.planner.clock import SimulatedClock
    >>> from sensorplan.sim.model_world import ModelWorld
    >>> world = ModelWorld(beta=90.0, uncertainty=0.05)
    >>> control = TaskControl(load_library("door"), "door_traverser", world.modules(), world, SimulatedClock())
    >>> result = asyncio.run(control.run())
    >>> result.actions, result.actuator_action, len(result.cycles)
    (['pinger', 'beta_est'], 'go', 3)
    >>> [(e.request.model, e.reason) for e in result.cycles[0].evaluations]
    [('finder_sonars', 'below delta'), ('beta_est_linestriper', 'sonars taken'), ('pinger_sonars', 'granted')]
    """

    def __init__(self, descriptions: Descriptions, task: str, modules: Sequence[PurposiveModule], world: World,
                 clock: Clock, log: EventLog | None = None, config: PlannerConfig = PlannerConfig(),
                 compiler: TaskCompiler | None = None, memo: DecisionMemo | None = None,
                 evidence: Sequence[Finding] = ()) -> None:
        self.d = descriptions
        self.task = descriptions.task(task)
        self.log = log or EventLog()
        self.clock = clock
        self.modules = self._named(modules)
        self.world = world
        self.config = config
        self.watch = ProgressWatch(config.grant_limit, config.time_limit)
        self.links = {name: Link(clock, name) for name in self.modules}
        # The evidence the task starts from, then the reports taken in, kept as evidence.
        self.findings: tuple[Finding, ...] = tuple(evidence)
        # The latest request of each module for each of its models (one model per sensor
        # alternative, sec. 4.4.3).
        self.pending: dict[tuple[str, str], Request] = {}
        self.running: dict[int, tuple[Grant, SensoryAction]] = {}
        #: The state variables when each grant was made: the state its report speaks in.
        self.granted_state: dict[int, dict[str, float]] = {}
        self.cycles: list[Cycle] = []
        self.order: list[str] = []
        #: Modules that broke the protocol: their tokens are taken back and they get no more grants.
        self.faulty: set[str] = set()
        self.issued: dict[int, Grant] = {}   # every grant of this task, by id
        self.reported: set[int] = set()      # grants whose report has been taken in
        # A compiler of the same task, engine and semantics may be shared by many runs (a study's
        # episodes): what it keeps depends only on what it is given.
        self.compiler = compiler or TaskCompiler(descriptions, task, config.engine, config.semantics)
        if compiler is not None and not compiler.fits_run(descriptions, task, config.engine, config.semantics):
            raise ValueError(f"the compiler given is of another task, engine or semantics than task {task}'s run")
        self._prior_names = self.compiler.prior_reads
        # Shared with the compiler's other runs, a memo decides each round on a compiled problem once.
        self.memo = memo or DecisionMemo()

    # -- state -------------------------------------------------------------------------
    def state(self) -> State:
        return State(dict(self.world.variables()), {}, self.findings)

    def compile(self, requests: Sequence[Request] = ()) -> Compiled:
        compiled = self.compiler.compile(self.state(), requests)
        if self.config.settings:
            compiled = applied(self.d, self.task.name, compiled, self.config.settings,
                               frozenset(n for f in self.findings for n in f.variables))
        return compiled

    # -- the protocol ------------------------------------------------------------------
    def _fault(self, module: object, violation: Violation) -> None:
        """Log a protocol error; a module of the task loses its tokens and gets no more grants."""
        name = module if isinstance(module, str) and module in self.modules else None
        shown_name = name or (clip(module, MESSAGE_VALUE_CHARS) if isinstance(module, str) else "unknown")
        self.log.write(self.clock.now(), events.ProtocolErrorEvent(shown_name, violation.fault.name.lower(),
                                                                    str(violation)))
        if name is None or name in self.faulty:
            return
        self.faulty.add(name)
        for key in [k for k in self.pending if k[0] == name]:
            del self.pending[key]
        for gid, (grant, _) in list(self.running.items()):
            if grant.module == name:
                del self.running[gid]
                self.log.write(self.clock.now(), events.RepossessEvent(name, grant.request.model))

    def _named(self, modules: Sequence[PurposiveModule]) -> dict[str, PurposiveModule]:
        """The modules by name; one whose name cannot be read, is not a string or is taken is left out, a
        protocol error."""
        named: dict[str, PurposiveModule] = {}
        for module in modules:
            try:
                given = module.name
                name = given if type(given) is str else plain_str(given)
            except BaseException as exc:  # noqa: BLE001 - a name that raises is the module's fault
                if not raised_by_module(exc):
                    raise
                name, why = None, f"reading its name raised {type(exc).__name__}"
            else:
                why = "its name is not a string" if name is None else f"a second module named {shown(name)}"
            if name is None or name in named:
                self.log.write(self.clock.now(), events.ProtocolErrorEvent(
                    "unknown", Fault.BAD_NAME.name.lower(), f"{Fault.BAD_NAME.value}: {why}"))
                continue
            named[name] = module
        return named

    def _tell(self, name: str, method: str, call: Callable[[PurposiveModule, Link], object]) -> None:
        """Make one protocol call of module ``name`` (``call(module, link)``, named ``method`` in a fault);
        anything it raises (BaseException included, but not a real interrupt) is the module's fault."""
        try:
            call(self.modules[name], self.links[name])
        except BaseException as exc:  # noqa: BLE001 - any failure of a module is a protocol error
            if not raised_by_module(exc):
                raise
            if isinstance(exc, ModuleBlocked):
                if name not in self.faulty:  # a module still stuck in a call is not told again
                    self._fault(name, Violation(Fault.BLOCKED, str(exc)))
                return
            self._fault(name, Violation(Fault.RAISED, f"{method}() raised {type(exc).__name__}: "
                                                      f"{module_message(exc)}"))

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
    def _sender(self, event: Requested | Reported, what: str) -> str | None:
        """The module an event is from, if it may speak: a module of the task, not cut off, through its own
        line; otherwise the event is a fault (or ignored, from a module cut off) and None."""
        name = event.module
        if name not in self.modules:
            self._fault(name, Violation(Fault.UNKNOWN_MODULE, f"a {what} from {shown(name)}"))
            return None
        if name in self.faulty:
            return None
        if event.origin is not self.links[name].token:
            # Whoever sent it, it was not the module it names: that one is not cut off for it.
            self._fault(None, Violation(Fault.FORGED, f"a {what} in the name of {name}, not from its own line"))
            return None
        return name

    def _on_request(self, event: Requested) -> None:
        name = self._sender(event, "request")
        if name is None:
            return
        request = plain_request(self.d, self.task, name, event.request, self.compiler.module_of)
        if isinstance(request, Violation):
            self._fault(name, request)
            return
        self.pending[(name, request.model)] = request
        if self.log.writes:
            self.log.write(self.clock.now(), events.RequestEvent(name, request.model, dict(request.times)))

    def _checked_report(self, event: Reported) -> tuple[Grant, str, dict[str, float]] | Violation:
        """The grant a report answers, the report and its state changes as plain copies, or why it breaks the
        protocol."""
        issued = self.issued.get(event.grant) if type(event.grant) is int else None
        if issued is None or issued.module != event.module:
            return Violation(Fault.NOT_GRANTED, f"{event.module} reported on grant {described(event.grant)}")
        if event.grant in self.reported:
            return Violation(Fault.SECOND_REPORT, f"grant {event.grant} ({issued.request.label()})")
        reports = self.d.models[issued.request.model].report_names()
        checked = plain_report(event.report, reports, event.changes, self.world.variables())
        return checked if isinstance(checked, Violation) else (issued, *checked)

    def _on_report(self, event: Reported) -> None:
        now = self.clock.now()
        name = self._sender(event, "report")
        if name is None:
            return
        checked = self._checked_report(event)
        if isinstance(checked, Violation):
            self._fault(name, checked)
            return
        issued, report, changes = checked
        self.reported.add(issued.id)
        if issued.id not in self.running:
            self.log.write(now, events.LateReportEvent(name, report))
            return
        grant, action = self.running.pop(issued.id)
        granted_in = dict(self.granted_state.pop(issued.id, {}))
        before, evidence = (dict(self.world.variables()) if changes else {}), self.findings
        self.world.apply(changes)
        try:
            how, spoken = self._take_in(action, report, changes)
            after = dict(self.compile().priors)
            if changes:  # the tables the next round values must still evaluate in the new state
                waiting = {r.text: r for r in [*self.pending.values(), *(g.request for g, _ in self.running.values())]}
                self.compile(list(waiting.values()))
        except (DescriptionError, ValueError, ArithmeticError) as exc:
            # A change within its range may still leave a table the task cannot evaluate (a product that
            # overflows, a belief that is no longer a number): the world goes back, the module is cut off.
            self.world.apply({k: before[k] for k in changes if k in before})
            self.findings = evidence
            self._fault(name, Violation(Fault.BAD_CHANGE, f"{shown(changes)} leaves the task unevaluable: "
                                                          f"{clip(str(exc))}"))
            return
        if self.log.writes:
            self.log.write(now, events.ReportEvent(name, grant.request.model, report, dict(changes), granted_in))
            self.log.write(self.clock.now(), events.BeliefUpdateEvent(spoken, how, after))
        if self.cycles:
            self.cycles[-1].reports.append(BeliefReport(name, report, spoken, after, dict(changes),
                                                        grant.request.model, granted_in))
        for other in self.modules:
            if other not in self.faulty:
                self._tell(other, "updated", lambda m, link: m.updated(link))

    def _take_in(self, action: SensoryAction, report: str, changes: Mapping[str, float]) -> tuple[str, str]:
        """Take a report in as a finding (:func:`~sensorplan.planner.beliefs.take_in`); returns how, and the
        variables it spoke of.

        A variable whose prior reads a state variable the module changed is
        re-derived from the new state instead: its earlier evidence is dropped.
        """
        compiled = self.compile()
        grouping = compiled.grouping
        stale = {v.name for v in grouping.variables
                 if any(depends_on(self._prior_names[z], changes) for z in v.states)}
        after = take_in(self.findings, action, report, stale, compiled.problem.independent)
        self.findings = after.findings
        return after.how.value, ", ".join(after.variables)

    async def _handle(self, event: Any) -> None:
        if isinstance(event, Reported):
            self._on_report(event)
        else:
            self._fault(None, Violation(Fault.UNKNOWN_MESSAGE, described(event)))

    # -- the grant-sensor state --------------------------------------------------------
    def _candidates(self, now: float) -> tuple[list[Request], dict[str, tuple[str, int | None]], dict[str, int],
                                                 list[Evaluation]]:
        """The requests of this round: the pending ones, and the running grants at their remaining time.

        Returns the requests, each one's module and grant id (None: not running) by
        label, the tokens held by grants too near their end to be re-evaluated, and
        the requests refused at once by the grant limit.
        """
        owner: dict[str, tuple[str, int | None]] = {}
        requests: list[Request] = []
        limited: list[Evaluation] = []
        for (name, model), request in list(self.pending.items()):
            if not self.watch.may_grant(name):
                del self.pending[(name, model)]
                limited.append(Evaluation(name, request, Decision(request.label(), False, GrantReason.GRANT_LIMIT)))
                continue
            requests.append(request)
            owner[request.label()] = (name, None)
        held: dict[str, int] = {}
        for gid, (grant, _) in self.running.items():
            if grant.remaining(now) < self.config.epsilon:
                for s in grant.request.sensors:
                    held[s] = held.get(s, 0) + 1
                continue
            rest = Request(grant.request.model, {s: max(t - (now - grant.start), self.config.epsilon)
                                                 for s, t in grant.request.times.items()})
            if rest.label() in owner:
                continue
            requests.append(rest)
            owner[rest.label()] = (grant.module, gid)
        return requests, owner, held, limited

    def _apply(self, now: float, cycle: Cycle, compiled: Compiled, owner: Mapping[str, tuple[str, int | None]],
               evaluations: Sequence[Evaluation]) -> None:
        """Carry out a round's decisions: grants, rejections and preemptions of running grants."""
        for e in evaluations:
            label = e.decision.name
            name, gid = owner[label]
            if gid is not None:
                if not e.granted and gid in self.running:
                    grant, _ = self.running.pop(gid)
                    self._tell(name, "preempted", lambda m, link: m.preempted(grant, link))
                    cycle.preempted.append(name)
                    self.log.write(now, events.PreemptEvent(name, e.request.model, e.ratio, e.reason))
                continue
            self.pending.pop((name, e.request.model), None)
            if name in self.faulty:
                continue
            if e.granted:
                grant = Grant(name, e.request, now)
                self.running[grant.id] = (grant, compiled.problem.sensory_action(label))
                self.issued[grant.id] = grant
                self.granted_state[grant.id] = cycle.state
                self.watch.granted(name)
                self.order.append(name)
                cycle.granted.append(name)
                if self.log.writes:
                    self.log.write(now, events.GrantEvent(name, e.request.model, dict(e.request.times), e.ratio))
                self._tell(name, "granted", lambda m, link: m.granted(grant, link))
            else:
                self._reject(now, name, e)

    def _reject(self, now: float, name: str, e: Evaluation) -> None:
        self._tell(name, "rejected", lambda m, link: m.rejected(e.request, e.decision, link))
        if self.log.writes:
            self.log.write(now, events.RejectEvent(name, e.request.model, e.reason))

    def _plan(self) -> Cycle:
        """One pass through the grant-sensor state: collect, value and decide, apply (fig. 4.3)."""
        now = self.clock.now()
        requests, owner, held, limited = self._candidates(now)
        for e in limited:
            self._reject(now, e.module or "", e)
        compiled = self.compile(requests)
        cycle = Cycle(len(self.cycles) + 1, now, compiled.problem.delta, dict(compiled.priors),
                      dict(self.world.variables()), engines.choose(self.config.engine, compiled.problem).name)
        tokens = {name: s.tokens - held.get(name, 0) for name, s in self.d.sensors.items()}
        evaluations = self.memo.grant_round(compiled, tokens, {label: m for label, (m, _) in owner.items()},
                                            self.config.semantics,
                                            {label for label, (_, gid) in owner.items() if gid is not None},
                                            self.config.grant_rule, self.config.engine)
        cycle.evaluations.extend(limited)
        cycle.evaluations.extend(evaluations)
        self._apply(now, cycle, compiled, owner, evaluations)
        if self.log.writes:
            self.log.write(now, events.EvaluationEvent(cycle.index, cycle.delta, cycle.beliefs, cycle.state,
                                                       [e.to_json() for e in cycle.evaluations]))
        self.cycles.append(cycle)
        return cycle

    # -- the task ----------------------------------------------------------------------
    async def run(self) -> TaskResult:
        start = self.clock.now()
        if self.log.writes:
            self.log.write(start, events.TaskStartEvent(self.task.name, list(self.modules), dict(self.world.variables())))
        for name in self.modules:
            self._tell(name, "start", lambda m, link: m.start(link))
        end = TaskEnd.A0
        while True:
            limit = min([start + self.config.time_limit, *(self._deadline(g) for g, _ in self.running.values())])
            requests = await self.config.bus.collect(
                self.clock, lambda e: isinstance(e, Requested), self._handle,
                wait_forever=bool(self.running), limit=limit)
            for event in requests:
                self._on_request(event)
            self._expire()
            if self.watch.out_of_time(self.clock.now() - start):
                end = TaskEnd.TIME_LIMIT
                break
            if not self.pending and self.running:
                continue  # nothing to decide: wait for the working modules
            cycle = self._plan()
            if self.watch.cycling(tuple(cycle.granted), cycle.beliefs, cycle.state):
                end = TaskEnd.CYCLE
                break
            if not self.running:
                break
        return self._finish(start, end)

    def _finish(self, start: float, end: TaskEnd) -> TaskResult:
        now = self.clock.now()
        for grant, _ in list(self.running.values()):
            self._tell(grant.module, "preempted", lambda m, link: m.preempted(grant, link))
            self.log.write(now, events.RepossessEvent(grant.module, grant.request.model))
        self.running.clear()
        compiled = self.compile()
        action, eu = self.memo.actuator_action(compiled, self.config.engine)
        if self.log.writes:
            self.log.write(now, events.ActuatorActionEvent(action, eu, end.value, dict(compiled.priors)))
        for name in self.modules:
            self._tell(name, "stop", lambda m, link: m.stop(link))
            self.links[name].open = False
        if self.log.writes:
            self.log.write(now, events.TaskEndEvent(self.task.name, now - start))
        return TaskResult(self.task.name, action, eu, self.cycles, self.order, now - start, end)
