"""What a world and a purposive module of any task are to the system: the protocols plug-ins implement.

A **world** (fig. 4.1's environment) holds the truth of a task, its state
variables and a clock, and gives each purposive module a view of the robot, never
the truth.  The planner (:class:`~sensorplan.planner.control.TaskControl`) sees
its state variables and the changes a module's work makes to them; the run is
scored against its truth.  A world is opened from a :class:`WorldSetup` by a
:data:`WorldFactory`.  A world may also say what the robot does around the planning
task (:class:`WithTaskMachine`): a task state machine of fig. 4.1, such as the door
worlds' drive from room A (fig. 4.2), with the planning task as one of its states.

A **module** is any :class:`~sensorplan.planner.modules.PurposiveModule`; a
module plug-in is a :data:`ModuleFactory` that makes one from a
:class:`ModuleContext`: the task's module it stands for, the requests it may make
and the robot the world gives it.

Both are found by name (:mod:`sensorplan.sim.plugins`): the shipped ones and any
installed package's through the entry point groups ``sensorplan.worlds`` and
``sensorplan.modules``, a script's through ``--plugin FILE.py``.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Hashable, Mapping, Sequence
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import TYPE_CHECKING, Any, Protocol, cast

from sensorplan.descriptions.errors import DescriptionError

if TYPE_CHECKING:
    from sensorplan.descriptions.compile import State, TaskCompiler
    from sensorplan.descriptions.loader import Descriptions
    from sensorplan.descriptions.model import Request
    from sensorplan.planner.clock import Clock
    from sensorplan.planner.log import EventLog
    from sensorplan.planner.modules import PurposiveModule
    from sensorplan.planner.tec import Task, TaskStateMachine
    from sensorplan.influence.sensing import Finding

    from .task_world import Truth


@dataclass(frozen=True)
class ModuleContext:
    """What a module plug-in is made with: the task's module it stands for (``name``), the requests that
    module may make (its models' requests, one per sensor alternative), and the robot the world gives it
    (what the robot has: readings of its sensors, never the truth)."""

    name: str
    requests: tuple["Request", ...]
    robot: object


class PluginFailed(RuntimeError):
    """A plug-in raised while it made its module or world: the plug-in's failure, named as such."""


class ImpossibleTruth(ValueError):
    """A truth the task's priors give probability zero: a world refuses it."""


def first_line(exc: BaseException) -> str:
    """The first line of an exception's message, at most 200 characters: what a user is shown of it."""
    text = str(exc).strip().splitlines()
    return (text[0] if text else "")[:200]


#: Makes a purposive module for a world from its context.
ModuleFactory = Callable[[ModuleContext], "PurposiveModule"]


def modules_for(setup: "WorldSetup", module_of: Mapping[str, str | None], robot: object,
                default: ModuleFactory) -> list["PurposiveModule"]:
    """A world's modules: one per module of the task that has requests or a plug-in, in the order of its
    requests, made by the plug-in chosen for it or else by ``default``, each given ``robot``.

    ``module_of`` maps each requested model to its module
    (:attr:`~sensorplan.descriptions.compile.TaskCompiler.module_of`).
    """
    task = setup.descriptions.task(setup.task)
    grouped: dict[str, list["Request"]] = {m.text: [] for m in task.modules if m.text in setup.modules}
    for r in setup.requests:
        grouped.setdefault(str(module_of[r.model]), []).append(r)
    made = [setup.modules.get(name, default)(ModuleContext(name, tuple(requests), robot))
            for name, requests in grouped.items()]
    for module, name in zip(made, grouped):
        if name in setup.modules:
            check_registration(module, name, setup)
    return made


def check_registration(module: "PurposiveModule", name: str, setup: "WorldSetup") -> None:
    """Refuse, naming both, a module plug-in standing for the task's module ``name`` whose declared model
    (a :class:`~sensorplan.sim.facts.ModuleFacts`, as the door modules declare theirs) asks for a sensor the
    world does not have, or names world states the task lacks; :class:`PluginFailed` when it does.

    The world's sensors are those of its description files.  Only a declaration is read (never a
    property of the plug-in's code), so that the check runs none of it; a module that declares nothing
    is checked by the planner as it asks.
    """
    import inspect

    from .facts import ModuleFacts

    inner = getattr(module, "wrapped", module)
    facts = inspect.getattr_static(inner, "facts", None)
    if not isinstance(facts, ModuleFacts):
        return
    d = setup.descriptions
    who = f"the module plug-in standing for {name}"
    missing = [s for s in facts.times if s not in d.sensors]
    if missing:
        raise PluginFailed(f"{who}: its model {facts.model} asks for sensor {missing[0]!r}, which the world does "
                           f"not have (its sensors: {', '.join(sorted(d.sensors))})")
    model = d.models.get(facts.model)
    if model is None:
        raise PluginFailed(f"{who}: its model {facts.model!r} is not in the description files (models: "
                           f"{', '.join(sorted(d.models))})")
    task = d.task(setup.task)
    states = set(d.variables(task).by_state)
    lacking = [z for z in model.state_names() if z not in states]
    if lacking:
        raise PluginFailed(f"{who}: its model {facts.model} names world state {lacking[0]!r}, which task "
                           f"{setup.task} lacks (its states: {', '.join(sorted(states))})")


@dataclass(frozen=True)
class WorldSetup:
    """What a world is opened with.

    ``truth`` fixes world variables' true states (the rest are the world's to
    draw); ``state`` gives the state variables; ``modules`` are the module plug-ins
    chosen for some of the task's modules, by the task's module name (the world
    makes the others as it likes); ``compiler``, when given, is the planner's, to
    share its tables.
    """

    descriptions: "Descriptions"
    task: str
    requests: tuple["Request", ...]
    state: Mapping[str, float] = field(default_factory=dict)
    truth: Mapping[str, str] = field(default_factory=dict)
    seed: int = 0
    engine: str = "auto"
    compiler: "TaskCompiler | None" = None
    modules: Mapping[str, ModuleFactory] = field(default_factory=dict)
    #: What is known of the world before the task starts (hard or virtual evidence): the truth is drawn
    #: given it, and the planner starts from it.
    evidence: tuple["Finding", ...] = ()
    #: The world's own options (``--doors 5``), each one its plug-in declares (:class:`WorldSpec`).
    options: Mapping[str, float] = field(default_factory=dict)

    def __post_init__(self) -> None:
        object.__setattr__(self, "requests", tuple(self.requests))
        object.__setattr__(self, "evidence", tuple(self.evidence))
        for name in ("state", "truth", "modules", "options"):
            object.__setattr__(self, name, MappingProxyType(dict(getattr(self, name))))
        if self.modules:
            task = self.descriptions.task(self.task)
            unknown = sorted(set(self.modules) - task.module_set())
            if unknown:
                raise ValueError(f"task {self.task} has no module {unknown[0]!r} for a plug-in to stand for; its "
                                 f"modules are {', '.join(m.text for m in task.modules)}")


class World(Protocol):
    """A world of any task, as the planner, its modules and the run's score see it."""

    @property
    def truth(self) -> "Truth":
        """The true world state the run is scored against."""

    def variables(self) -> Mapping[str, float]:
        """The state variables the planner sees now."""

    def apply(self, changes: Mapping[str, float]) -> None:
        """What a module's work did to the state variables, delivered with its report."""

    def clock(self) -> "Clock":
        """The clock the run's planner and modules keep time by."""

    def modules(self) -> Sequence["PurposiveModule"]:
        """The purposive modules, each with its view of the robot (never the truth)."""

    def true_state(self) -> "State":
        """The state variables with the truth taken in: the world as it truly is, to score the run by."""

    def close(self) -> None:
        """Release what the world holds."""


#: Opens a world from its setup.
WorldFactory = Callable[[WorldSetup], World]


@dataclass(frozen=True)
class WorldSpec:
    """What a world plug-in says of itself beyond opening worlds: the options it takes (``doors``), and the
    shipped description set and task it runs when a command names none."""

    options: frozenset[str] = frozenset()
    library: str | None = None
    task: str | None = None


def world_plugin(options: Sequence[str] = (), library: str | None = None,
                 task: str | None = None) -> Callable[[WorldFactory], WorldFactory]:
    """Declare a world factory's :class:`WorldSpec`: a decorator.

    Examples
    --------
    A world plug-in that takes a ``doors`` option and opens the door task's model world:

    >>> from sensorplan.sim.door_worlds import open_door_model
    >>> @world_plugin(options=["doors"], library="door")
    ... def open_hall(setup):
    ...     return open_door_model(setup)
    >>> sorted(world_spec(open_hall).options), world_spec(open_hall).library
    (['doors'], 'door')
    """
    spec = WorldSpec(frozenset(options), library, task)

    def declare(factory: WorldFactory) -> WorldFactory:
        setattr(factory, "world_spec", spec)
        return factory

    return declare


def world_spec(factory: object) -> WorldSpec:
    """The :class:`WorldSpec` a world factory declares; a factory that declares none takes no options."""
    spec = getattr(factory, "world_spec", None)
    return spec if isinstance(spec, WorldSpec) else WorldSpec()


class WithTaskMachine(Protocol):
    """A world that runs the planning task inside a task state machine of its own (fig. 4.1)."""

    def task_machine(self, plan: "Task", clock: "Clock", log: "EventLog") -> "TaskStateMachine":
        """The machine to run: ``plan`` (the planner's task, whose event is its actuator action) is the task
        of one or more of its states, and the world's own tasks (motions) are the others."""


def task_machine(world: World, task: str, actions: Sequence[str], plan: "Task", clock: "Clock",
                 log: "EventLog") -> "TaskStateMachine":
    """The task state machine a run of ``task`` goes through in ``world``: the world's own
    (:class:`WithTaskMachine`), or the planning task alone
    (:func:`~sensorplan.planner.tec.planning_only`)."""
    from sensorplan.planner.tec import planning_only

    if has_task_machine(world):
        return cast(WithTaskMachine, world).task_machine(plan, clock, log)
    return planning_only(task, plan, actions)


def has_task_machine(world: object) -> bool:
    """Whether ``world``'s class has a task state machine of its own (:class:`WithTaskMachine`): asked of its
    class once, since a study asks it of every episode's world and a protocol's ``isinstance`` is slow."""
    return _class_has_task_machine(cast(Hashable, type(world)))


@functools.lru_cache(maxsize=512)
def _class_has_task_machine(cls: Hashable) -> bool:
    return callable(getattr(cls, "task_machine", None))


class GuardedWorld:
    """A world whose failures are named as its own: whatever one of its methods raises becomes
    :class:`PluginFailed` naming the world, so that a broken world plug-in ends a run with a message,
    not with the planner's traceback."""

    def __init__(self, name: str, world: World) -> None:
        self._name, self._world = name, world
        self._variables = world.variables

    def _call(self, method: str, *args: object) -> Any:
        try:
            return getattr(self._world, method)(*args)
        except PluginFailed:
            raise  # a plug-in of the world's (a module) named already
        except Exception as exc:  # noqa: BLE001 - a world plug-in's failure is reported as the plug-in's
            raise PluginFailed(f"world plug-in {self._name!r}: {method}() raised {type(exc).__name__}: "
                               f"{first_line(exc)}") from None

    @property
    def truth(self) -> "Truth":
        try:
            return self._world.truth
        except Exception as exc:  # noqa: BLE001 - a world plug-in's failure is reported as the plug-in's
            raise PluginFailed(f"world plug-in {self._name!r}: its truth raised {type(exc).__name__}: "
                               f"{first_line(exc)}") from None

    def variables(self) -> Mapping[str, float]:
        try:  # the planner asks for these a dozen times a cycle: the one call kept short
            return self._variables()
        except Exception as exc:  # noqa: BLE001 - a world plug-in's failure is reported as the plug-in's
            raise PluginFailed(f"world plug-in {self._name!r}: variables() raised {type(exc).__name__}: "
                               f"{first_line(exc)}") from None

    def apply(self, changes: Mapping[str, float]) -> None:
        self._call("apply", changes)

    def clock(self) -> "Clock":
        return self._call("clock")

    def modules(self) -> Sequence["PurposiveModule"]:
        return self._call("modules")

    def true_state(self) -> "State":
        return self._call("true_state")

    def close(self) -> None:
        self._call("close")


class GuardedMachineWorld(GuardedWorld):
    """A guarded world with a task state machine of its own (:class:`WithTaskMachine`): the machine is
    checked, and each of the world's own tasks in it guarded as its methods are."""

    def task_machine(self, plan: "Task", clock: "Clock", log: "EventLog") -> "TaskStateMachine":
        from sensorplan.planner.tec import TaskStateMachine

        machine = self._call("task_machine", plan, clock, log)
        if not isinstance(machine, TaskStateMachine) or plan not in machine.states.values():
            raise PluginFailed(f"world plug-in {self._name!r}: task_machine() must return a TaskStateMachine "
                               "with the planning task as one of its states")

        def guarded(state: str, task: "Task") -> "Task":
            async def run() -> str:
                try:
                    event = await task()
                except Exception as exc:  # noqa: BLE001 - a world plug-in's failure is reported as the plug-in's
                    raise PluginFailed(f"world plug-in {self._name!r}: its task {state!r} raised "
                                       f"{type(exc).__name__}: {first_line(exc)}") from None
                if not isinstance(event, str):
                    raise PluginFailed(f"world plug-in {self._name!r}: its task {state!r} ended with "
                                       f"{type(event).__name__}, not an event's name")
                return event
            return run

        machine.states = {s: t if t is plan else guarded(s, t) for s, t in machine.states.items()}
        return machine


def open_world(name: str, factory: WorldFactory, setup: WorldSetup) -> GuardedWorld:
    """The world ``factory`` opens for ``setup``, guarded (:class:`GuardedWorld`); a failure to open it is
    :class:`PluginFailed` naming the world ``name``."""
    try:
        world = factory(setup)
    except (PluginFailed, ImpossibleTruth, DescriptionError):
        raise
    except Exception as exc:  # noqa: BLE001 - a world plug-in's failure is reported as the plug-in's
        raise PluginFailed(f"world plug-in {name!r} cannot open: {type(exc).__name__}: {first_line(exc)}") from None
    return (GuardedMachineWorld if has_task_machine(world) else GuardedWorld)(name, world)


def make_module(name: str, factory: ModuleFactory, context: ModuleContext) -> "PurposiveModule":
    """The module the plug-in ``name`` makes for ``context``, behind a deadline
    (:mod:`~sensorplan.planner.module_guard`); its failure is :class:`PluginFailed`."""
    from sensorplan.planner.module_guard import guarded

    try:
        return guarded(factory(context))
    except Exception as exc:  # noqa: BLE001 - a module plug-in's failure is reported as the plug-in's
        raise PluginFailed(f"module plug-in {name!r} cannot make module {context.name}: {type(exc).__name__}: "
                           f"{first_line(exc)}") from None
