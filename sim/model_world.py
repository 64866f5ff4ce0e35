"""The model world: appendices B-D's measured behaviours as rules.

A door at angle beta (degrees) in a doorway; a robot whose position estimate has an
uncertainty (metres, the state variable the planner sees) and a true error it does
not see.  The three purposive modules behave as their appendices report:

* door finder (B.5): with an uncertainty under 50 cm it fixes the position to
  under 10 cm (reports ``pos_ok``); beyond, it fails (``pos_bad``).  100 s.
* beta estimator (C.4): reads beta within +-2 degrees while the true position error
  is under 30 cm; beyond, it sees the wall beside the door (beta about 0).  It
  reports ``shut`` when the reading is under 60 degrees.  8 s.

The modules hold a :class:`ModelRobot`, never the world: the door's angle and the
true error reach them only as sensor readings.
* door pinger (D.2-D.3): a daemon that asks for the sonars only when its beam,
  widened by the heading uncertainty, clears the door posts dilated by the
  positional uncertainty; it detects a closed door iff beta <= 15 degrees and pings
  once per door.  Under 1 s.

A door is closed for the robot when beta < 60 degrees (Table 7.2).  The robot
starts with its true error equal to its uncertainty (the world is as bad as the
robot believes), and a position fix leaves the true error within the new
uncertainty.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from .asking import AskingModule
from .facts import (APPROACH_DISTANCE, BETA_EST, DOOR_WIDTH, FINDER, ODOMETRY_GROWTH, PINGER,
                    PINGER_HEARS_UP_TO_DEG, door_closed)

#: The beta estimator sees the door, not the wall, while the true position error is under this (C.4, fig. C.8).
SEES_DOOR_BELOW = 0.30
#: The beta estimator's reading is within this many degrees of beta (C.4).
READING_ERROR_DEG = 2.0


@dataclass(frozen=True)
class DoorGeometry:
    """The doorway and the pinger's view of it (D.2, fig. D.1): the robot's a-priori map."""

    width: float = DOOR_WIDTH           # metres between the door posts
    ping_distance: float = 1.20         # metres from the sonar to the doorway
    beam_opening_deg: float = 30.0      # the sonars' opening angle (D.4: +-15 degrees)
    heading_uncertainty_deg: float = 1.0

    def beam_clears(self, uncertainty: float) -> bool:
        """The expanded beam fits between the posts dilated by the positional uncertainty."""
        half = math.radians(self.beam_opening_deg / 2 + self.heading_uncertainty_deg)
        return 2 * self.ping_distance * math.tan(half) + 2 * uncertainty <= self.width


@dataclass
class ModelWorld:
    """The truth of the model world, and the robot's belief about its position.

    Implements :class:`~sensorplan.sim.worlds.DoorScene`.
    """

    beta: float
    uncertainty: float
    seed: int = 0
    #: Degrees, two standard deviations: the pybullet robot's on arrival (HEADING_SIGMA = 1 degree).
    heading_uncertainty: float = 2.0
    geometry: DoorGeometry = DoorGeometry()
    true_error: float = field(init=False)
    pinged: bool = False

    def __post_init__(self) -> None:
        self.true_error = self.uncertainty
        self.rng = np.random.default_rng(self.seed)

    @classmethod
    def at_door(cls, beta: float, uncertainty: float, seed: int = 0) -> "ModelWorld":
        """A robot in room A that will arrive at the door with ``uncertainty`` metres.

        Odometry grows the start's uncertainty to sqrt(start^2 + growth^2); the start
        is chosen so that this is the level asked for (levels under the growth start
        from 0).
        """
        growth = ODOMETRY_GROWTH * APPROACH_DISTANCE
        return cls(beta=beta, uncertainty=math.sqrt(max(uncertainty ** 2 - growth ** 2, 0.0)), seed=seed)

    def arrive(self, uncertainty: float) -> None:
        """The drive to the door is over: the robot's uncertainty, and its true error, are ``uncertainty``."""
        self.uncertainty = uncertainty
        self.true_error = uncertainty

    def modules(self) -> list[AskingModule]:
        """The three purposive modules of chapter 7, each with a view of the robot only."""
        robot = ModelRobot(self)
        return [ModelFinder(robot), ModelBetaEstimator(robot), ModelPinger(robot)]

    def position_error(self) -> float:
        """The true position error, for the experimenter (never for a module)."""
        return self.true_error

    def close(self) -> None:
        """Nothing to release."""

    # -- what the planner sees -----------------------------------------------------------
    def variables(self) -> Mapping[str, float]:
        return {"uncertainty": self.uncertainty, "heading_uncertainty": self.heading_uncertainty}

    def apply(self, changes: Mapping[str, float]) -> None:
        """A module's report changes the robot's state (a position fix sets the uncertainty)."""
        if "uncertainty" in changes:
            self.uncertainty = float(changes["uncertainty"])
            self.true_error = min(self.true_error, self.uncertainty)
        if "heading_uncertainty" in changes:
            self.heading_uncertainty = float(changes["heading_uncertainty"])

    # -- the truth -------------------------------------------------------------------------
    def door_closed(self) -> bool:
        return door_closed(self.beta)


class ModelRobot:
    """What a module of the model world has: the belief, the a-priori map and its sensors' readings.

    Not the truth: the door's angle and the true position error stay in the world,
    and reach a module only through a sensor reading.
    """

    __slots__ = ("_world",)

    def __init__(self, world: ModelWorld) -> None:
        self._world = world

    @property
    def uncertainty(self) -> float:
        """The robot's positional uncertainty in metres (its belief)."""
        return self._world.uncertainty

    @property
    def geometry(self) -> DoorGeometry:
        """The a-priori map of the doorway."""
        return self._world.geometry

    def stripe_reading(self) -> float:
        """The angle in degrees of the longest stripe segment (C.4): the door's, or the wall's beside it."""
        w = self._world
        noise = float(w.rng.uniform(-READING_ERROR_DEG, READING_ERROR_DEG))
        seen = w.beta if w.true_error < SEES_DOOR_BELOW else 0.0
        return max(0.0, seen + noise)

    def ping(self) -> bool:
        """Fire the sonars at the door: True when a closed door echoes (D.3)."""
        w = self._world
        w.pinged = True
        return w.beta <= PINGER_HEARS_UP_TO_DEG


class ModelFinder(AskingModule):
    """The door finder (appendix B): a pose fix within its range."""

    facts = FINDER
    robot: ModelRobot
    RANGE = 0.50   # metres (B.5)
    FIXED = 0.05   # metres: the uncertainty after a fix, under B.5's 10 cm

    def work(self) -> tuple[str, dict[str, float]]:
        if self.robot.uncertainty < self.RANGE:
            return "pos_ok", {"uncertainty": self.FIXED}
        return "pos_bad", {}


class ModelBetaEstimator(AskingModule):
    """The beta estimator (appendix C): the longest stripe's angle, or the wall's."""

    facts = BETA_EST
    robot: ModelRobot

    def work(self) -> tuple[str, dict[str, float]]:
        return ("shut" if door_closed(self.robot.stripe_reading()) else "up"), {}


class ModelPinger(AskingModule):
    """The door pinger (appendix D): a daemon with one ping per door."""

    facts = PINGER
    robot: ModelRobot

    def __init__(self, robot: ModelRobot) -> None:
        super().__init__(robot)
        self.pinged = False

    def wants_sensors(self) -> bool:
        return not self.pinged and self.robot.geometry.beam_clears(self.robot.uncertainty)

    def work(self) -> tuple[str, dict[str, float]]:
        self.pinged = self.done = True
        return ("shut" if self.robot.ping() else "up"), {}
