"""One run of any task in its model world: the planner's cycles, the action, and what it was worth.

The planner (fig. 4.3) runs the task with the world's modules (those of
:class:`~sensorplan.sim.task_world.TaskWorld`, the model world, by default) until
acting beats every request, inside the world's task state machine (fig. 4.1: the
door worlds drive from room A first, fig. 4.2; a world with none runs the planning
task alone).  Then the run is scored against the truth: the utility the action
realised, U(a, z_true), the sensing it cost, and the clairvoyant's action, the best
under the truth, with its utility.
"""

from __future__ import annotations

import asyncio
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import Any, Protocol

import numpy as np

from sensorplan.descriptions.compile import TaskCompiler
from sensorplan.descriptions.loader import Descriptions
from sensorplan.descriptions.model import Request
from sensorplan.descriptions.variables import own_name
from sensorplan.influence.sensing import Finding
from sensorplan.planner import events
from sensorplan.planner.clock import Clock
from sensorplan.planner.control import PlannerConfig, TaskControl, TaskResult
from sensorplan.planner.log import EventLog
from sensorplan.planner.memo import DecisionMemo
from sensorplan.planner.tec import MachineFault

from .plugin_api import ModuleFactory, PluginFailed, World, WorldFactory, WorldSetup, task_machine
from .task_world import TaskWorld, Truth
from .lifelong import Lifelong
from .wear import worn, wear_rng


class Planner(Protocol):
    """What plans one plan of a task: the sensor planner, or a baseline standing for it."""

    async def run(self) -> TaskResult:
        """Plan the task to its actuator action."""


#: Makes a plan's planner from what :class:`~sensorplan.planner.control.TaskControl` is made with.
PlannerFactory = Callable[..., Planner]


@dataclass
class TaskRun:
    """A task run in its model world, scored against the truth."""

    task: str
    seed: int
    truth: Truth
    result: TaskResult
    #: U(a, z_true) of the actuator action taken, summed over the variables.
    utility: float
    #: C(A_i) of every grant, summed: the sensing the run paid for.
    sensing_cost: float
    #: The best action under the truth, and what it pays.
    clairvoyant_action: str
    clairvoyant_utility: float
    #: Delta, the rate of return the task asks of sensing (eq. 4.3), at the end.
    delta: float
    log: EventLog = field(repr=False)
    #: The task state machine's (state, event) steps, and the exit it reached (fig. 4.1).
    tec_path: tuple[tuple[str, str], ...] = ()
    exit: str = "done"
    #: Every plan of a machine that plans the task more than once (a corridor's doors), each scored when
    #: it ended, the last as the run itself is; empty for a machine that plans once.
    plans: tuple["TaskRun", ...] = ()

    @property
    def right(self) -> bool:
        """Whether the action taken pays what the clairvoyant's does."""
        return self.utility == self.clairvoyant_utility

    def to_json(self) -> dict[str, Any]:
        return {
            "task": self.task,
            "seed": self.seed,
            "truth": {v: own_name(v, s) for v, s in self.truth.states.items()},
            "cycles": [c.to_json() for c in self.result.cycles],
            "actions": list(self.result.actions),
            "actuator_action": self.result.actuator_action,
            "action_values": self.result.action_values,
            "sensing_time": self.result.sensing_time,
            "sensing_cost": self.sensing_cost,
            "utility": self.utility,
            "delta": self.delta,
            "clairvoyant_action": self.clairvoyant_action,
            "clairvoyant_utility": self.clairvoyant_utility,
            "right": self.right,
            "end": self.result.end,
            "tec": [{"state": s, "event": e} for s, e in self.tec_path] + [{"state": self.exit}],
            **({"plans": [{k: v for k, v in p.to_json().items() if k not in ("task", "seed", "tec")}
                          for p in self.plans]} if self.plans else {}),
        }


def realised_utilities(compiler: TaskCompiler, world: World) -> tuple[dict[str, float], float]:
    """U(a, z_true) of every actuator action, summed over the variables, and Delta, in the world as it
    truly is (a utility that reads a belief, ``prob(z)``, reads the truth)."""
    problem = compiler.compile(world.true_state(), []).problem
    index = {v: problem.variable(v).states.index(s) for v, s in world.truth.states.items()}
    for v in problem.variables:  # a joint utility's variable: the combination of its parents' true states
        if v.name not in index:
            column: tuple[Any, ...] = (slice(None), *(index[p] for p in v.parents))
            index[v.name] = int(np.argmax(v.cpt[column]))
    values = {}
    for k, action in enumerate(problem.actions):
        values[action] = float(sum(problem.utilities[v.name][k, index[v.name]] for v in problem.variables))
    return values, problem.delta


async def task_episode(descriptions: Descriptions, task: str, requests: Sequence[Request],
                       state: Mapping[str, float] | None = None, truth: Mapping[str, str] | None = None,
                       seed: int = 0, config: PlannerConfig = PlannerConfig(), log: EventLog | None = None,
                       clock: Clock | None = None, compiler: TaskCompiler | None = None,
                       memo: DecisionMemo | None = None, world: WorldFactory = TaskWorld.open,
                       modules: Mapping[str, ModuleFactory] | None = None,
                       at_end: Callable[[World], None] | None = None,
                       evidence: Sequence[Finding] = (), lifelong: Lifelong = Lifelong(),
                       options: Mapping[str, float] | None = None,
                       planner: "PlannerFactory | None" = None) -> TaskRun:
    """Run ``task`` once in the world ``world`` opens (its model world by default), with ``requests`` as
    its modules' requests and ``modules`` as plug-ins for some of them.

    ``truth`` fixes some world variables' states (the rest are the world's to draw,
    with ``seed``); ``state`` gives the state variables; ``clock`` is the world's
    unless given.  ``compiler``, of the task with ``config``'s engine and
    semantics, and ``memo`` may be shared by many runs (a study's): the tables,
    grant rounds and actions they keep are then made once.  ``at_end`` is called
    with the world when its task state machine has ended, before the world is closed
    (for pictures of it).  A world whose machine plans the task more than once (a
    corridor of doors) is scored by its last plan, and each plan by itself in
    :attr:`TaskRun.plans`; each plan meets the world's modules afresh.
    ``evidence`` is what is known before the task starts: the model world draws its
    truth given it, and the planner starts from it.  ``options`` are the world's
    own (``doors``: :class:`~sensorplan.sim.plugin_api.WorldSpec`).  ``planner`` makes what plans each
    plan in place of the sensor planner (:class:`~sensorplan.planner.control.TaskControl`, made with the same
    arguments): a baseline's hand rules (:class:`~sensorplan.sim.bag.rules.RulePlanner`).

    ``lifelong`` is what the robot brings from its episodes before (:mod:`.lifelong`):
    its worn sensors wear its reports, and where it plans with tables of its own
    (learned, sec. 9.2, or an oracle's) ``compiler`` and ``memo`` are the world's
    alone.
    """
    log = log or EventLog()
    compiler = compiler or TaskCompiler(descriptions, task, config.engine, config.semantics)
    planning = compiler
    believed = lifelong.believed(descriptions)
    if believed is not None:
        planning = TaskCompiler(believed, task, config.engine, config.semantics)
        memo = None
    opened = world(WorldSetup(descriptions, task, tuple(requests), state or {}, truth or {}, seed, config.engine,
                              compiler, modules or {}, tuple(evidence), options or {}))
    try:
        clock = clock or opened.clock()
        plans: list[TaskRun] = []

        async def plan() -> str:
            purposive = opened.modules()  # a machine that plans again meets its modules afresh
            if lifelong.wear:
                purposive = worn(purposive, descriptions, lifelong.wear, lifelong.age, wear_rng(seed + len(plans)))
            control = (planner or TaskControl)(believed or descriptions, task, purposive, opened, clock, log, config,
                                               planning, memo, evidence)
            result = await control.run()
            plans.append(scored(task, seed, compiler, opened, result, log))
            return result.actuator_action

        machine = task_machine(opened, task, compiler.actions, plan, clock, log)
        try:
            exit_state = await machine.run(clock, log)
        except MachineFault as exc:
            raise PluginFailed(f"the world's task state machine {exc}") from None
        if not plans:
            raise PluginFailed(f"the world's task state machine {machine.name} ended in {exit_state!r} without "
                               f"planning the task")
        if at_end is not None:
            at_end(opened)
    finally:
        opened.close()
    last = plans[-1]
    if log.writes:
        log.write(clock.now(), events.OutcomeEvent(task, descriptions.digest, last.result.actuator_action,
                                                   last.utility,
                                                   {v: own_name(v, s) for v, s in last.truth.states.items()}))
    return replace(last, tec_path=tuple(machine.path), exit=exit_state, plans=tuple(plans) if len(plans) > 1 else ())


def scored(task: str, seed: int, compiler: TaskCompiler, world: World, result: TaskResult, log: EventLog) -> TaskRun:
    """A plan that has just ended, scored against the world's truth as it is now: the utility its action
    realised, the sensing it paid for, and the clairvoyant's action and utility."""
    utilities, delta = realised_utilities(compiler, world)
    best = max(utilities, key=lambda a: utilities[a])  # ties: the first listed
    cost = sum(e.cost or 0.0 for c in result.cycles for e in c.evaluations if e.granted and not e.running)
    return TaskRun(task, seed, world.truth, result, utilities[result.actuator_action], float(cost), best,
                   utilities[best], delta, log)


def run_task(descriptions: Descriptions, task: str, requests: Sequence[Request],
             state: Mapping[str, float] | None = None, truth: Mapping[str, str] | None = None, seed: int = 0,
             config: PlannerConfig = PlannerConfig(), log: EventLog | None = None,
             world: WorldFactory = TaskWorld.open, modules: Mapping[str, ModuleFactory] | None = None,
             evidence: Sequence[Finding] = (), lifelong: Lifelong = Lifelong(),
             options: Mapping[str, float] | None = None) -> TaskRun:
    """:func:`task_episode` on its own event loop, on the world's clock.

    Examples
    --------
    The lottery of chapter 2 on a day of good mood: Mr Perfect says so, and NN
    plays the family lottery (106 against the state lottery's 50):

    >>> from sensorplan.descriptions import load_library
    >>> d = load_library("lottery")
    >>> requests = [d.models["perfect"].default_request()]
    >>> run = run_task(d, "lottery", requests, truth={"mood": "mood_good"})
    >>> run.result.actions, run.result.actuator_action, run.utility, run.clairvoyant_action, run.right
    (['perfect'], 'L2', 106.0, 'L2', True)
    """
    return asyncio.run(task_episode(descriptions, task, requests, state, truth, seed, config, log, world=world,
                                    modules=modules, evidence=evidence, lifelong=lifelong, options=options))
