"""What a module of the pybullet world has: its sensors, odometry, the belief and the a-priori map.

A :class:`Robot` stands between a purposive module and the :class:`~sensorplan.sim.world.World`.
Through it a module reads its sonars and its line striper, drives by set-points,
reads and corrects the pose belief, and knows the doorway's model and its own
dimensions.  The true pose and the door's angle are not there: a module that
reaches for them fails.  A sensor of its own (a plug-in's) is read through
:meth:`Robot.read`: the sensor meets the world, the module only its reading.
"""

from __future__ import annotations

import numpy as np

from typing import Protocol, TypeVar

from .sensors import LineStriper, SonarRing
from .world import DoorwaySpec, PoseBelief, RobotSpec, SetPoint, World

Reading = TypeVar("Reading", covariant=True)


class WorldSensor(Protocol[Reading]):
    """A simulated sensor of the pybullet world: it reads the scene (ray casts, a rendered image, contact) and
    gives what the real sensor would, noise and all."""

    def read(self, world: World) -> Reading:
        """One reading, taken now from the robot's true pose."""


class Robot:
    """A module's view of the robot in a pybullet :class:`World`."""

    __slots__ = ("_world",)

    def __init__(self, world: World) -> None:
        self._world = world

    # -- the a-priori map and the robot's own build ---------------------------------------
    @property
    def doorway(self) -> DoorwaySpec:
        """The model of the doorway (B.2: known "exactly")."""
        return self._world.doorway

    @property
    def build(self) -> RobotSpec:
        """The robot's dimensions and odometry noise figures."""
        return self._world.robot

    # -- the belief -----------------------------------------------------------------------
    @property
    def belief(self) -> PoseBelief:
        """The pose estimate and its covariance (the module may correct them, as the finder does)."""
        return self._world.belief

    def fix(self, mean: np.ndarray, cov: np.ndarray) -> None:
        """Replace the belief at once (B.3's "update vehicle position")."""
        self._world.fix(mean, cov)

    def fix_with_report(self, mean: np.ndarray, cov: np.ndarray) -> None:
        """Replace the belief when the module's report is taken in (the change it reports)."""
        self._world.pending_fix = (np.asarray(mean, dtype=float), np.asarray(cov, dtype=float))

    # -- odometry ------------------------------------------------------------------------
    def turn_to(self, heading: float) -> None:
        self._world.turn_to(heading)

    def drive(self, distance: float) -> float:
        return self._world.drive(distance)

    def follow(self, setpoints: list[SetPoint]) -> int:
        return self._world.follow(setpoints)

    # -- sensors ------------------------------------------------------------------------
    def sonar_ranges(self, ring: SonarRing) -> np.ndarray:
        """One range per sonar of ``ring``, in metres, with noise (B.2)."""
        return ring.scan(self._world)

    def stripe_image(self, striper: LineStriper) -> list[np.ndarray]:
        """The pixels the line striper's planes light, per plane (C.2)."""
        return striper.image(self._world)

    def read(self, sensor: WorldSensor[Reading]) -> Reading:
        """A reading of any other sensor of the robot's (a plug-in's camera, scanner or probe)."""
        return sensor.read(self._world)
