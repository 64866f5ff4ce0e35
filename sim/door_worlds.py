"""The door worlds as worlds of any task: ``door-model`` and ``door-sim``, opened from a WorldSetup.

The door task's truth is physical in these worlds: the door is open when its angle
beta is at least 60 degrees, and the position is correct (``pos_cor``) when the robot
is truly within 10 cm of where it believes (B.5's fix).  A setup gives the door's
state (``--truth door=door_closed``) or leaves it to the task's priors; beta is then
drawn within that state (0 to 60 degrees, or 60 to 180), and the robot arrives with
the ``uncertainty`` the setup gives (default: ``medium``, 18 cm).  The position's
truth follows the robot and cannot be given.  The worlds' own modules (finder, beta
estimator, pinger) work as in the ``door`` command; a module plug-in may stand for
one of them, holding the same robot view.

``sensorplan door`` keeps its own loop (the drive from room A, fig. 4.2); these
worlds let ``run`` and ``study --task`` plan the door task as any other.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from sensorplan.descriptions.compile import State, TaskCompiler
from sensorplan.planner.clock import Clock, SimulatedClock
from sensorplan.planner.modules import PurposiveModule

from .facts import UNCERTAINTY, door_closed
from .plugin_api import ModuleContext, WorldSetup
from .task_world import Truth, draw_truth
from .worlds import DoorWorld, open_world

#: The robot's position is correct when it is truly within this many metres of its belief (B.5).
POSITION_CORRECT = 0.10
#: The door angles a door state is drawn in, degrees.
BETA_RANGES = {"door_open": (60.0, 180.0), "door_closed": (0.0, 60.0)}


class DoorTaskWorld:
    """A door world (:class:`~sensorplan.sim.worlds.DoorWorld`) as a world of the door task
    (:class:`~sensorplan.sim.plugin_api.World`)."""

    def __init__(self, setup: WorldSetup, world: str, shared: bool = False) -> None:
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
        rng = np.random.default_rng(setup.seed)
        uncertainty = float(setup.state.get("uncertainty", UNCERTAINTY["medium"]))
        state = setup.truth.get(self._door)
        if state is None:  # drawn from the priors the robot arrives with
            arriving = {"uncertainty": uncertainty, "heading_uncertainty": 2.0, **setup.state}
            state = draw_truth(self.compiler, State(arriving), {}, rng).states[self._door]
        low, high = BETA_RANGES[state]
        self.beta = float(low + (high - low) * rng.random())
        self.world: DoorWorld = open_world(world, self.beta, uncertainty, setup.seed, shared)
        self.world.arrive(uncertainty)
        self._clock = SimulatedClock()

    @property
    def truth(self) -> Truth:
        """The door's state by its angle, the position's by the robot's true error, now."""
        correct = self.world.position_error() < POSITION_CORRECT
        return Truth({self._door: "door_closed" if door_closed(self.beta) else "door_open",
                      self._pos: "pos_cor" if correct else "pos_wrong"})

    def variables(self) -> Mapping[str, float]:
        return self.world.variables()

    def apply(self, changes: Mapping[str, float]) -> None:
        self.world.apply(changes)

    def clock(self) -> Clock:
        return self._clock

    def modules(self) -> Sequence[PurposiveModule]:
        """The door world's three modules; a plug-in chosen for one of them holds its robot view."""
        out: list[PurposiveModule] = []
        for module in self.world.modules():
            factory = self.setup.modules.get(module.name)
            robot = getattr(module, "robot")  # a door world's modules are AskingModules, each with its view
            out.append(module if factory is None else factory(ModuleContext(module.name, (), robot)))
        return out

    def true_state(self) -> State:
        return State(dict(self.variables()), {}, self.truth.findings(self.compiler.grouping))

    def close(self) -> None:
        self.world.close()


def open_door_model(setup: WorldSetup) -> DoorTaskWorld:
    """The world ``door-model``: the door's rule-based model world (:mod:`sensorplan.sim.model_world`)."""
    return DoorTaskWorld(setup, "model")


def open_door_sim(setup: WorldSetup) -> DoorTaskWorld:
    """The world ``door-sim``: the pybullet world (:mod:`sensorplan.sim.world`), on the process's one
    connection."""
    return DoorTaskWorld(setup, "sim", shared=True)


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
