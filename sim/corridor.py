"""The corridor world (``corridor``): several doors in a row, the door task planned at each (a route task).

The robot leaves a known place (5 cm of positional uncertainty, or ``--state
uncertainty=METRES``) and drives down a corridor to each door in turn.  Odometry
grows its uncertainty with every metre driven since the last position fix, so it
arrives at each door with another uncertainty: u' = sqrt(u^2 + (g d)^2) after d
metres.  At each door it runs ``traverse-door`` (fig. 4.2's planning state, the
door task with the world's modules) and goes through, or aborts and drives on to
the next door.  The route's machine is fig. 4.1's with one state per kind of work:
``go-to-next-door`` and ``traverse-door``, until the corridor ends.

The doors' states are drawn from the task's priors, one door at a time, their
angles within the state's range, the legs' lengths uniformly in [2, 12] m, and a
quarter of the doors dark (their lights off: a camera sees little there), all from
the seed.  Each door is the pybullet door scene of ``door-sim``, its door
swung and the robot placed before it on arrival, its true pose drawn from its
belief.  The run is scored door by door (:attr:`~.task_episode.TaskRun.plans`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import cast

import numpy as np

from sensorplan.descriptions.compile import State
from sensorplan.planner.clock import Clock
from sensorplan.planner.events import MotionEvent
from sensorplan.planner.log import EventLog
from sensorplan.planner.tec import Task, TaskStateMachine

from .bag.facts import LIBRARY, TASK
from .door_worlds import BETA_RANGES, DoorWorld
from .facts import APPROACH_SPEED
from .plugin_api import WorldSetup, world_plugin
from .task_world import draw_truth
from .world import World

#: Doors in a corridor unless ``--doors`` says, and at most.
DOORS = 5
MAX_DOORS = 100
#: The positional uncertainty the robot starts the corridor with (metres).
START_UNCERTAINTY = 0.05
#: The lengths of the legs between doors are drawn in this range (metres).
LEG = (2.0, 12.0)
#: Growth of the positional uncertainty per metre driven (metres per metre, as the state variable gives it).
GROWTH = 0.04
#: The share of the corridor's doors that are dark (their lights off), and how dark they are (0 to 1).
DARK_DOORS = 0.25
DARK_LIGHTING = 0.1


@dataclass(frozen=True)
class Door:
    """One door of the corridor: its angle (degrees), the metres driven to it from the one before, and how
    well it is lit (0 to 1)."""

    beta: float
    distance: float
    lighting: float = 1.0


class CorridorWorld(DoorWorld):
    """Doors in a row, each a door scene of the pybullet world; a :class:`~.door_worlds.DoorWorld` whose task
    state machine is the route through them."""

    def __init__(self, setup: WorldSetup, doors: int = DOORS) -> None:
        if setup.truth:
            raise ValueError("--truth: the corridor draws each door's state from the task's priors, door by door; "
                             "it takes no truth")
        if not 1 <= doors <= MAX_DOORS:
            raise ValueError(f"--doors {doors:g}: a corridor has 1 to {MAX_DOORS} doors")
        super().__init__(setup, "sim", shared=True, beta=90.0)
        self.start = self.uncertainty if "uncertainty" in setup.state else START_UNCERTAINTY
        rng = np.random.default_rng([setup.seed, 1])
        drawn = []
        for _ in range(doors):
            state = draw_truth(self.compiler, State({"uncertainty": self.start, "heading_uncertainty": 2.0}), {},
                               rng).states[self._door]
            low, high = BETA_RANGES[state]
            beta, leg = float(low + (high - low) * rng.random()), float(rng.uniform(*LEG))
            drawn.append(Door(beta, leg, DARK_LIGHTING if rng.random() < DARK_DOORS else 1.0))
        self.doors = tuple(drawn)
        #: How many doors the robot has reached.
        self.reached = 0

    def task_machine(self, plan: Task, clock: Clock, log: EventLog) -> TaskStateMachine:
        """The route: drive to the next door (the uncertainty grows with the leg), traverse it or abort, and on
        to the next, until the corridor ends."""
        async def go_to_next_door() -> str:
            if self.reached == len(self.doors):
                return "end-of-corridor"
            door = self.doors[self.reached]
            before = self.start if self.reached == 0 else self.scene.variables()["uncertainty"]
            await clock.sleep(door.distance / APPROACH_SPEED)
            self.beta = door.beta
            arriving = math.hypot(before, GROWTH * door.distance)
            cast(World, self.scene).next_door(door.beta, arriving, door.lighting)
            self.reached += 1
            log.write(clock.now(), MotionEvent(f"go-to-door-{self.reached}", door.distance,
                                               self.scene.variables()["uncertainty"]))
            return "at-door"

        return TaskStateMachine(
            name="route-through-corridor",
            states={"go-to-next-door": go_to_next_door, "traverse-door": plan},
            transitions={("go-to-next-door", "at-door"): "traverse-door",
                         ("go-to-next-door", "end-of-corridor"): "end",
                         ("traverse-door", "go"): "go-to-next-door",
                         ("traverse-door", "abort"): "go-to-next-door"},
            start="go-to-next-door",
            exits=frozenset({"end"}),
        )


@world_plugin(options=["doors"], library=LIBRARY, task=TASK)
def open_corridor(setup: WorldSetup) -> CorridorWorld:
    """The world ``corridor``: ``--doors N`` doors in a row (default 5), on the process's one pybullet
    connection; the bag's door task unless a command names another."""
    doors = setup.options.get("doors", DOORS)
    if doors != int(doors):
        raise ValueError(f"--doors {doors:g}: a number of doors is a whole number")
    return CorridorWorld(setup, int(doors))
