"""The three modules as purposive modules of the planner, working in the pybullet world.

They deal with the planner as the model world's modules do
(:mod:`sensorplan.sim.asking`); their work when granted: the finder drives its path and fixes the position (the fix
takes effect with its report), the beta estimator drives to its set-point, reads
beta and drives back, the pinger pings once.  Their requests are those of the
shipped descriptions (table 7.1's times).
"""

from __future__ import annotations

import math

import numpy as np

from ..asking import AskingModule
from ..facts import BETA_EST, FINDER, PINGER, door_closed
from ..robot import Robot
from ..sensors import LineStriper, SonarRing
from ..world import SetPoint, reported_uncertainty
from . import beta_estimator, finder, pinger

#: The beta estimator's set-point (fig. C.3), relative to the doorway's centre, and the
#: point inside the doorway it turns to face.
BETA_SET_POINT = (0.4, -1.2)
BETA_AIM = (-0.1, 0.4)


class SimFinder(AskingModule):
    """The door finder in the pybullet world (appendix B): drives, scans, fixes the position.

    ``door_map`` is the door-post map of its last survey (B.2), for pictures.
    """

    facts = FINDER
    robot: Robot

    def __init__(self, robot: Robot) -> None:
        super().__init__(robot)
        self.door_map: finder.DoorPostMap | None = None

    def work(self) -> tuple[str, dict[str, float]]:
        self.door_map, wall = finder.survey(self.robot)
        report, shift = finder.match(self.robot, self.door_map, wall)
        if report == "pos_ok" and shift is not None:
            mean = self.robot.belief.mean.copy()
            mean[:2] += shift
            cov = np.diag([finder.FIXED_SIGMA ** 2, finder.FIXED_SIGMA ** 2, self.robot.belief.cov[2, 2]])
            self.robot.fix_with_report(mean, cov)
            return report, {"uncertainty": reported_uncertainty(finder.FIXED_SIGMA)}
        return report, {}


def read_beta(robot: Robot, striper: LineStriper) -> float | None:
    """Drive to the beta estimator's set-point, read beta (None: nothing seen) and drive back (C.3-C.4)."""
    home = robot.belief.mean.copy()
    x, y = BETA_SET_POINT
    robot.follow([SetPoint(x, y, math.atan2(BETA_AIM[1] - y, BETA_AIM[0] - x))])
    beta = beta_estimator.estimate_beta(robot.stripe_image(striper), striper, robot.belief.mean, robot.doorway)
    robot.follow([SetPoint(float(home[0]), float(home[1]), float(home[2]))])
    return beta


class SimBetaEstimator(AskingModule):
    """The beta estimator in the pybullet world (appendix C): drives to its set-point, reads the stripe."""

    facts = BETA_EST
    robot: Robot

    def __init__(self, robot: Robot) -> None:
        super().__init__(robot)
        self.striper = LineStriper()

    def work(self) -> tuple[str, dict[str, float]]:
        beta = read_beta(self.robot, self.striper)
        return ("shut" if beta is None or door_closed(beta) else "up"), {}


class SimPinger(AskingModule):
    """The door pinger in the pybullet world (appendix D): pings once, when its beam clears the posts."""

    facts = PINGER
    robot: Robot

    def __init__(self, robot: Robot) -> None:
        super().__init__(robot)
        self.ring = SonarRing()
        self.pinged = False

    def wants_sensors(self) -> bool:
        r = self.robot
        return not self.pinged and bool(pinger.clear_sonars(r.belief, self.ring, r.doorway, r.build.length / 2))

    def work(self) -> tuple[str, dict[str, float]]:
        self.pinged = self.done = True
        return pinger.ping(self.robot, self.ring) or "up", {}


def modules(robot: Robot) -> list[AskingModule]:
    """The three purposive modules of chapter 7, each with a view of the robot only."""
    return [SimFinder(robot), SimBetaEstimator(robot), SimPinger(robot)]
