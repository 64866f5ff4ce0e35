"""The model world of any task: a true world state, and modules whose reports are drawn from their models.

The paper's planner runs on a task of the user's own, with nothing but its
descriptions.  The truth is one state of each of the task's world variables, given
or drawn from the task's network (its priors in the starting state).  Each module
asks for its requests (``--request``, or what its models' ``asks`` say); when
granted, its report is drawn from its own model, P(x | z_true, state), in the state
of that moment, and is delivered once the time asked for has passed on the clock.
The world's tables are the planner's, evaluated in the world as it truly is: an
expression that reads a belief, ``prob(z)``, reads 1 for a true state and 0 for
the others.  State variables stay as given, unless a model declares an effect on
them (``effects { uncertainty = "0.5 * uncertainty" }``): its module's work then
changes them, from their values when it was granted, and the change arrives with
its report.

A module holds a :class:`TaskRobot`, never the world: the truth reaches it only as
a reading of its sensors.  The world is the shipped world plug-in ``model``
(:class:`~sensorplan.sim.plugin_api.World`); module plug-ins may stand for some of
the task's modules.
"""

from __future__ import annotations

import bisect
import itertools
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Protocol, cast

import numpy as np

from sensorplan.descriptions.compile import State, TaskCompiler
from sensorplan.descriptions.errors import DescriptionError
from sensorplan.descriptions.loader import Descriptions
from sensorplan.descriptions.model import Request
from sensorplan.descriptions.variables import Grouping
from sensorplan.influence.engines import AUTO
from sensorplan.influence.sensing import Finding
from sensorplan.planner.clock import Clock, SimulatedClock
from sensorplan.planner.modules import Grant, Link, PurposiveModule

from .asking import LATENCY, AskingModule
from .plugin_api import ImpossibleTruth, ModuleContext, ModuleFactory, WorldSetup, modules_for


@dataclass(frozen=True)
class Truth:
    """The world state a run is about: one state of each world variable, in the task's order."""

    states: Mapping[str, str]

    def finding(self, grouping: Grouping, variable: str) -> Finding:
        """The truth of ``variable`` as hard evidence on the task's variable."""
        states = grouping.variable(variable).states
        return Finding.trusted(f"truth: {variable} = {self.states[variable]}", (variable,),
                               np.array([float(s == self.states[variable]) for s in states]))

    def findings(self, grouping: Grouping) -> tuple[Finding, ...]:
        """Every variable's truth as hard evidence: the state in which the world truly is."""
        return tuple(self.finding(grouping, v) for v in self.states)


def draw_truth(compiler: TaskCompiler, state: State, given: Mapping[str, str], rng: np.random.Generator) -> Truth:
    """Every variable's true state: ``given`` ones as they are, the rest drawn from P(rest | given).

    Exact for any network, one variable at a time by the chain rule: each is drawn
    from its belief given the truth so far (the task's network in ``state``, by the
    compiler's engine), which is then taken in as evidence.  Raises
    :class:`ImpossibleTruth` when the priors give ``given`` probability zero.

    Examples
    --------
    >>> import numpy as np
    >>> from sensorplan.descriptions import load_library
    >>> compiler = TaskCompiler(load_library("lottery"), "lottery")
    >>> draw_truth(compiler, State(), {"mood": "mood_bad"}, np.random.default_rng(0)).states
    {'mood': 'mood_bad'}
    >>> sorted({draw_truth(compiler, State(), {}, np.random.default_rng(s)).states["mood"] for s in range(20)})
    ['mood_bad', 'mood_good']
    """
    grouping = compiler.grouping
    states: dict[str, str] = {}
    findings: list[Finding] = []

    def take(variable: str, value: str) -> None:
        states[variable] = value
        findings.append(Truth(states).finding(grouping, variable))

    def beliefs() -> Mapping[str, float]:
        return compiler.compile(State(state.variables, {}, (*state.findings, *findings)), ()).priors

    now = beliefs()  # the state itself is checked before the truth is
    for variable, value in given.items():
        take(variable, value)
    if findings:
        try:
            now = beliefs()
        except DescriptionError:
            raise ImpossibleTruth(_impossible(given)) from None
    drawn = False
    for v in grouping.variables:
        if v.name in states:
            continue
        if drawn:  # the belief given the truth drawn so far
            now = beliefs()
        take(v.name, v.states[draw_index(rng, [now[z] for z in v.states])])
        drawn = True
    return Truth({v.name: states[v.name] for v in grouping.variables})


def draw_index(rng: np.random.Generator, weights: Sequence[float]) -> int:
    """An index drawn with probability proportional to ``weights`` (a negative one, round-off, as 0): one
    uniform, by the cumulative sum.

    >>> rng = np.random.default_rng(1)
    >>> sorted({draw_index(rng, [0.0, 0.3, 0.0, 0.7]) for _ in range(100)})
    [1, 3]
    """
    cumulative = list(itertools.accumulate(max(float(w), 0.0) for w in weights))
    return min(bisect.bisect_right(cumulative, rng.random() * cumulative[-1]), len(cumulative) - 1)


def _impossible(given: Mapping[str, str]) -> str:
    from sensorplan.descriptions.variables import qualified

    shown = ", ".join(qualified(v, s) for v, s in given.items())
    return f"the task's priors give the truth {shown} probability 0"


class TaskWorld:
    """The truth of a task's model world, its state variables, its clock and its modules.

    Implements :class:`~sensorplan.sim.plugin_api.World`.  ``modules`` are module
    plug-ins for some of the task's modules, by name; the others ask for their
    requests and report what their models draw (:class:`TaskModule`).
    """

    def __init__(self, setup: WorldSetup) -> None:
        task = setup.task
        self.setup = setup
        self.state = dict(setup.state)
        self.rng = np.random.default_rng(setup.seed)
        # The planner's compiler may be shared: the world's tables are the planner's (module docstring).
        self.compiler = setup.compiler or TaskCompiler(setup.descriptions, task, setup.engine)
        if not self.compiler.fits(setup.descriptions, task):
            raise ValueError(f"the compiler given is of another task, engine or semantics than task {task}'s run")
        self.compiler.layout(setup.requests)  # the requests are checked before anything is drawn
        self.task = self.compiler.task
        for request in setup.requests:
            for variable, _ in setup.descriptions.models[request.model].effects:
                if variable.text not in self.state:
                    raise DescriptionError.at(variable.where, (
                        f"mmodel '{request.model}': an effect on '{variable.text}', which the world's state does "
                        f"not have; give it (--state {variable.text}=VALUE)"))
        self.truth = draw_truth(self.compiler, State(self.state, {}, setup.evidence), dict(setup.truth), self.rng)
        self._true = self.truth.findings(self.compiler.grouping)
        self._clock = SimulatedClock()

    @classmethod
    def open(cls, setup: WorldSetup) -> "TaskWorld":
        """The model world of ``setup``'s task: the shipped world ``model``'s factory."""
        return cls(setup)

    @classmethod
    def of(cls, descriptions: Descriptions, task: str, requests: Sequence[Request],
           state: Mapping[str, float] | None = None, truth: Mapping[str, str] | None = None, seed: int = 0,
           engine: str = AUTO, compiler: TaskCompiler | None = None,
           modules: Mapping[str, ModuleFactory] | None = None) -> "TaskWorld":
        """The model world of ``task`` with these requests, state, truth given and seed."""
        return cls(WorldSetup(descriptions, task, tuple(requests), state or {}, truth or {}, seed, engine, compiler,
                              modules or {}))

    def clock(self) -> Clock:
        """The simulated clock: a model world's time passes as the planner waits."""
        return self._clock

    # -- what the planner sees -----------------------------------------------------------
    def variables(self) -> Mapping[str, float]:
        return dict(self.state)

    def apply(self, changes: Mapping[str, float]) -> None:
        self.state.update({k: float(v) for k, v in changes.items()})

    def true_state(self) -> State:
        """The state variables, with the truth taken in: the world as it truly is."""
        return State(self.state, {}, self._true)

    # -- the modules -----------------------------------------------------------------------
    def modules(self) -> list[PurposiveModule]:
        """One module per module of the task that has requests or a plug-in, each with a view of the robot
        only: the plug-in's where one is given, else a :class:`TaskModule`."""
        return modules_for(self.setup, self.compiler.module_of, TaskRobot(self), task_module)

    def reading(self, request: Request) -> str:
        """A report drawn from ``request``'s model under the truth, in the state of now."""
        compiled = self.compiler.compile(self.true_state(), [request])
        (action,) = compiled.problem.sensing
        column = [compiled.problem.variable(v).states.index(self.truth.states[v]) for v in action.variables]
        p = action.likelihood.reshape(len(action.reports), -1)[:, int(np.ravel_multi_index(
            column, action.likelihood.shape[1:]))]
        return action.reports[draw_index(self.rng, p.tolist())]

    def effects(self, request: Request) -> dict[str, float]:
        """What ``request``'s model declares its work does to the state variables, from their values now."""
        env = dict(self.state)
        return {variable.text: float(expr.evaluate_in(env))
                for variable, expr in self.setup.descriptions.models[request.model].effects}

    def close(self) -> None:
        """Nothing to release."""


class SensorReadings(Protocol):
    """A robot whose sensors, granted for a request, give a reading: what a :class:`TaskModule` needs."""

    def reading(self, request: Request) -> str:
        """What the sensors granted to ``request`` report."""


class TaskRobot:
    """What a module of a task's model world has: readings of its sensors, never the truth itself."""

    __slots__ = ("_world",)

    def __init__(self, world: TaskWorld) -> None:
        self._world = world

    def reading(self, request: Request) -> str:
        """What the sensors granted to ``request`` report (drawn from its model, P(x | z_true, state))."""
        return self._world.reading(request)

    def effects(self, request: Request) -> dict[str, float]:
        """What the work for ``request`` does to the state variables (its model's ``effects``)."""
        return self._world.effects(request)


class TaskModule(AskingModule):
    """A module that asks for its requests and reports what its sensors read (sec. 4.1).

    It asks for all its requests (one per model: its sensor alternatives, sec.
    4.4.3) when the task starts and after every report, until it has had its grant.
    """

    robot: SensorReadings

    def __init__(self, robot: SensorReadings, name: str, requests: tuple[Request, ...]) -> None:
        super().__init__(robot)
        self._name = name
        self.requests = requests

    @property
    def name(self) -> str:
        return self._name

    @property
    def model(self) -> str:
        return self.requests[0].model

    @property
    def times(self) -> dict[str, float]:
        return dict(self.requests[0].times)

    def _ask(self, link: Link) -> None:
        if not self.done and not self.working and self.wants_sensors():
            for request in self.requests:
                link.request(request, LATENCY)

    def granted(self, grant: Grant, link: Link) -> None:
        self.working = True
        self.busy_until = link.now() + grant.duration
        # A robot that says nothing of effects (a world's own) has work that changes no state variable.
        effects = getattr(self.robot, "effects", None)
        link.report(grant, self.robot.reading(grant.request), grant.duration,
                    effects(grant.request) if effects is not None else {})


def task_module(context: ModuleContext) -> TaskModule:
    """The module a model world makes for a task's module with no plug-in: it asks for its requests and
    reports what its robot's sensors read (the robot has :meth:`SensorReadings.reading`)."""
    return TaskModule(cast(SensorReadings, context.robot), context.name, context.requests)
