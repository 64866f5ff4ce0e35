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
from ..model_world import CLOSED_BELOW_DEG
from ..sensors import LineStriper, SonarRing
from ..world import SetPoint, World
from . import beta_estimator, finder, pinger

#: The beta estimator's set-point (fig. C.3), relative to the doorway's centre, and the
#: point inside the doorway it turns to face.
BETA_SET_POINT = (0.4, -1.2)
BETA_AIM = (-0.1, 0.4)


class SimFinder(AskingModule):
    name, model = "finder", "finder_sonars"
    times = {"vehicle": 100.0, "sonars": 100.0}

    def work(self) -> tuple[str, dict[str, float]]:
        report, shift = finder.find_door(self.world)
        if report == "pos_ok":
            mean = self.world.belief.mean.copy()
            mean[:2] += shift
            cov = np.diag([finder.FIXED_SIGMA ** 2, finder.FIXED_SIGMA ** 2, self.world.belief.cov[2, 2]])
            self.world.pending_fix = (mean, cov)
            return report, {"uncertainty": finder.FIXED_SIGMA}
        return report, {}


class SimBetaEstimator(AskingModule):
    name, model = "beta_est", "beta_est_linestriper"
    times = {"vehicle": 8.0, "sonars": 8.0, "linestriper": 8.0}

    def __init__(self, world: World) -> None:
        super().__init__(world)
        self.striper = LineStriper()

    def work(self) -> tuple[str, dict[str, float]]:
        w = self.world
        home = w.belief.mean.copy()
        x, y = BETA_SET_POINT
        w.follow([SetPoint(x, y, math.atan2(BETA_AIM[1] - y, BETA_AIM[0] - x))])
        beta = beta_estimator.estimate_beta(self.striper.image(w), self.striper, w.belief.mean, w.doorway)
        w.follow([SetPoint(float(home[0]), float(home[1]), float(home[2]))])
        shut = beta is None or beta < CLOSED_BELOW_DEG
        return ("shut" if shut else "up"), {}


class SimPinger(AskingModule):
    name, model = "pinger", "pinger_sonars"
    times = {"sonars": 1.0}

    def __init__(self, world: World) -> None:
        super().__init__(world)
        self.ring = SonarRing()
        self.pinged = False

    def wants_sensors(self) -> bool:
        w = self.world
        return not self.pinged and bool(pinger.clear_sonars(w.belief, self.ring, w.doorway, w.robot.length / 2))

    def work(self) -> tuple[str, dict[str, float]]:
        self.pinged = self.done = True
        return pinger.ping(self.world, self.ring) or "up", {}


def modules(world: World) -> list[AskingModule]:
    return [SimFinder(world), SimBetaEstimator(world), SimPinger(world)]
