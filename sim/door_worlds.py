"""The door worlds as worlds of any task: ``door-model`` and ``door-sim``, opened from a WorldSetup.

The door task's truth is physical in these worlds: the door is open when its angle
beta is at least 60 degrees, and the position is correct (``pos_cor``) when the robot
is truly within 10 cm of where it believes (B.5's fix).  A setup gives the door's
state (``--truth door=door_closed``) or leaves it to the task's priors; beta is then
drawn within that state (0 to 60 degrees, or 60 to 180), unless the world is opened
at a given angle (:meth:`DoorWorld.at_beta`, as ``sensorplan door`` does).  The
robot drives from room A to the door and arrives with the ``uncertainty`` the setup
gives (default: ``medium``, 18 cm), then plans the door task, and goes through or
aborts: fig. 4.2's task state machine (:meth:`DoorWorld.task_machine`).  The
position's truth follows the robot and cannot be given.  The worlds' own modules
(finder, beta estimator, pinger) work as in the ``door`` command; a module plug-in
may stand for one of them, holding the same robot view.

``sensorplan door`` is ``run`` of the door task in these worlds.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Mapping, Sequence

import numpy as np

from sensorplan.descriptions.compile import State, TaskCompiler
from sensorplan.planner.clock import Clock, SimulatedClock
from sensorplan.planner.events import MotionEvent
from sensorplan.planner.log import EventLog
from sensorplan.planner.modules import PurposiveModule
from sensorplan.planner.tec import Task, TaskStateMachine, drive_from_room_a_to_room_b

from .facts import APPROACH_DISTANCE, APPROACH_SPEED, TASK, UNCERTAINTY, check_beta, door_closed
from .plugin_api import ModuleContext, ModuleFactory, PluginFailed, WorldSetup, check_registration, world_plugin
from .task_world import Truth, draw_truth
from .worlds import DoorScene, open_world

#: The robot's position is correct when it is truly within this many metres of its belief (B.5).
POSITION_CORRECT = 0.10
#: The door angles a door state is drawn in, degrees.
BETA_RANGES = {"door_open": (60.0, 180.0), "door_closed": (0.0, 60.0)}


class DoorWorld:
    """A world of the door task (:class:`~sensorplan.sim.plugin_api.World`, with a task state machine of its
    own) on a door scene (:class:`~sensorplan.sim.worlds.DoorScene`: the model world's rules or pybullet's)."""

    def __init__(self, setup: WorldSetup, world: str, shared: bool = False, beta: float | None = None) -> None:
        self.setup = setup
        self.compiler = setup.compiler or TaskCompiler(setup.descriptions, setup.task, setup.engine)
        grouping = self.compiler.grouping
        missing = [z for z in (*BETA_RANGES, "pos_cor", "pos_wrong") if z not in grouping.by_state]
        if missing:
            raise ValueError(f"the door worlds are worlds of the door task; task {setup.task} has no world "
                             f"state {missing[0]}")
        self._door, self._pos = grouping.variable_of("door_open").name, grouping.variable_of("pos_cor").name
        if self._pos in setup.truth:
            raise ValueError(f"--truth {self._pos}: in a door world the position's truth follows the robot's "
                             "true error; give its uncertainty instead (--state uncertainty=METRES)")
        self.uncertainty = float(setup.state.get("uncertainty", UNCERTAINTY["medium"]))
        state = setup.truth.get(self._door)
        if beta is not None:
            given = "door_closed" if door_closed(check_beta(beta)) else "door_open"
            if state not in (None, given):
                raise ValueError(f"--truth {self._door}={state}: a door at {beta:g} degrees is {given}")
        else:
            rng = np.random.default_rng(setup.seed)
            if state is None:  # drawn from the priors the robot arrives with
                arriving = {"uncertainty": self.uncertainty, "heading_uncertainty": 2.0, **setup.state}
                state = draw_truth(self.compiler, State(arriving), {}, rng).states[self._door]
            low, high = BETA_RANGES[state]
            beta = float(low + (high - low) * rng.random())
        self.beta = float(beta)
        self.scene: DoorScene = open_world(world, self.beta, self.uncertainty, setup.seed, shared)
        self._clock = SimulatedClock()
        #: The modules made last (:meth:`modules`), for a picture of what they saw.
        self.made: tuple[PurposiveModule, ...] = ()

    @classmethod
    def at_beta(cls, world: str, beta: float, shared: bool = False) -> Callable[[WorldSetup], "DoorWorld"]:
        """The factory of the door world ``world`` (``model`` or ``sim``) with its door at ``beta`` degrees."""
        return lambda setup: cls(setup, world, shared, beta)

    def task_machine(self, plan: Task, clock: Clock, log: EventLog) -> TaskStateMachine:
        """Fig. 4.2: drive from room A to the door (odometry grows the positional uncertainty to the setup's),
        then plan the door task, ending in room B when its action is ``go`` and aborted otherwise."""
        async def go_to_door() -> str:
            await clock.sleep(APPROACH_DISTANCE / APPROACH_SPEED)
            self.scene.arrive(self.uncertainty)
            log.write(clock.now(), MotionEvent("go-to-door", APPROACH_DISTANCE, self.scene.variables()["uncertainty"]))
            return "at-door"

        return drive_from_room_a_to_room_b(go_to_door, plan)

    def position_error(self) -> float:
        """The experimenter's view, never a module's: how far the robot truly is from where it believes, metres."""
        return self.scene.position_error()

    @property
    def truth(self) -> Truth:
        """The door's state by its angle, the position's by the robot's true error, now."""
        correct = self.scene.position_error() < POSITION_CORRECT
        return Truth({self._door: "door_closed" if door_closed(self.beta) else "door_open",
                      self._pos: "pos_cor" if correct else "pos_wrong"})

    def variables(self) -> Mapping[str, float]:
        return self.scene.variables()

    def apply(self, changes: Mapping[str, float]) -> None:
        self.scene.apply(changes)

    def clock(self) -> Clock:
        return self._clock

    def modules(self) -> Sequence[PurposiveModule]:
        """The task's modules, in its order: the scene's own (finder, beta estimator, pinger), or the module
        plug-in chosen for one, or, for a module the scene has not, the installed module plug-in of its name
        (the bag's camera, lidar and touch probe).  Each holds the scene's robot view; each plug-in is
        checked as it registers (:func:`~sensorplan.sim.plugin_api.check_registration`)."""
        own = {m.name: m for m in self.scene.modules()}
        robot = getattr(next(iter(own.values())), "robot")  # a door scene's modules are AskingModules
        out: list[PurposiveModule] = []
        for name in (m.text for m in self.setup.descriptions.task(self.setup.task).modules):
            factory = self.setup.modules.get(name) or (None if name in own else installed_module(name))
            if factory is None:
                out.append(own[name])
                continue
            module = factory(ModuleContext(name, (), robot))
            check_registration(module, name, self.setup)
            out.append(module)
        self.made = tuple(out)
        return out

    def true_state(self) -> State:
        return State(dict(self.variables()), {}, self.truth.findings(self.compiler.grouping))

    def close(self) -> None:
        self.scene.close()


@functools.lru_cache(maxsize=64)
def installed_module(name: str) -> ModuleFactory:
    """The installed module plug-in ``name`` (an entry point of ``sensorplan.modules``), for a task's module a
    door scene does not make; :class:`PluginFailed` when there is none, naming the module.  Looked up once
    per process: a study's worker opens a world per episode, and the installed packages do not change."""
    from .plugins import PluginError, Plugins

    try:
        return Plugins.find().module_factories({name: name})[name]
    except PluginError as exc:
        raise PluginFailed(f"the task's module {name} is not one of the door scene's (finder, beta_est, pinger), "
                           f"and no module plug-in stands for it: {exc}") from None


@world_plugin(library="door", task=TASK)
def open_door_model(setup: WorldSetup) -> DoorWorld:
    """The world ``door-model``: the door's rule-based model world (:mod:`sensorplan.sim.model_world`)."""
    return DoorWorld(setup, "model")


@world_plugin(library="door", task=TASK)
def open_door_sim(setup: WorldSetup) -> DoorWorld:
    """The world ``door-sim``: the pybullet world (:mod:`sensorplan.sim.world`), on the process's one
    connection."""
    return DoorWorld(setup, "sim", shared=True)


def _door_module(context: ModuleContext, model: str, sim: str) -> PurposiveModule:
    """The door module of its robot's world: the model world's class for its robot, the pybullet one's else."""
    from . import model_world

    if isinstance(context.robot, model_world.ModelRobot):
        return getattr(model_world, model)(context.robot)
    from .modules import purposive

    return getattr(purposive, sim)(context.robot)


def finder(context: ModuleContext) -> PurposiveModule:
    """The module plug-in ``finder``: the door finder (appendix B) of the robot's door world."""
    return _door_module(context, "ModelFinder", "SimFinder")


def beta_est(context: ModuleContext) -> PurposiveModule:
    """The module plug-in ``beta_est``: the beta estimator (appendix C) of the robot's door world."""
    return _door_module(context, "ModelBetaEstimator", "SimBetaEstimator")


def pinger(context: ModuleContext) -> PurposiveModule:
    """The module plug-in ``pinger``: the door pinger (appendix D) of the robot's door world."""
    return _door_module(context, "ModelPinger", "SimPinger")
