"""The touch probe: drive up slowly, reach a rod through the doorway and feel whether the leaf is there.

The robot creeps to just short of the posts, then slides a thin rod out ahead of
its centre, in steps, until it touches something or is fully out.  The rod is as
long as a leaf closed for the robot (beta < 60) is near: touching the leaf means
``shut``, reaching through means ``up``.  Touching before the doorway's plane is a
post or the wall: the robot was off by more than the doorway allows, and it reports
``shut``, as a door it cannot pass.  Then it draws the rod in and backs to where it
was.  Near-certain, and slow (fourteen seconds of the vehicle and the probe).  A
rod pushed into a doorway may meet someone coming through: that risk is priced in
the probe's cost (the ``door_bag`` sensors), as the task's utilities value it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..asking import AskingModule
from ..facts import CLOSED_BELOW_DEG
from ..plugin_api import ModuleContext
from ..quiet_pybullet import pb
from ..robot import Robot
from ..world import SetPoint, World
from .facts import TOUCH
from .leaf import hinge
from .plugin import pybullet_module

#: Where the robot stops to probe: its front this far short of the posts' faces (metres, by its belief).
STAND_OFF = 0.07


@dataclass(frozen=True)
class Rod:
    """The probe's rod: its reach from the robot's front, its thickness, height and step (metres)."""

    reach: float = 1.10
    thickness: float = 0.02
    height: float = 0.50
    step: float = 0.02

    def read(self, world: World) -> float | None:
        """How far the rod slid out before it touched something (None: it went all the way)."""
        x, y, theta = world.pose
        ahead = np.array([math.cos(theta), math.sin(theta), 0.0])
        front = np.array([x, y, self.height]) + world.robot.length / 2 * ahead
        half = self.thickness / 2
        shape = pb.createCollisionShape(pb.GEOM_BOX, halfExtents=[half, half, half], physicsClientId=world.client)
        tip = pb.createMultiBody(0, shape, basePosition=front.tolist(), physicsClientId=world.client)
        try:
            for out in np.arange(self.step, self.reach + 1e-9, self.step):
                pb.resetBasePositionAndOrientation(tip, (front + out * ahead).tolist(), [0, 0, 0, 1],
                                                   physicsClientId=world.client)
                if any(pb.getClosestPoints(tip, o, 0.0, physicsClientId=world.client) for o in world.obstacles):
                    return float(out)
            return None
        finally:
            pb.removeBody(tip, physicsClientId=world.client)


class TouchProbe(AskingModule):
    """The touch probe: creep up, feel through the doorway, back off."""

    facts = TOUCH
    robot: Robot

    def __init__(self, robot: Robot) -> None:
        super().__init__(robot)
        d = robot.doorway
        # from the robot's front to where a leaf at 60 degrees crosses the doorway's centre line
        at_60 = hinge(d)[1] + d.width / 2 * math.tan(math.radians(CLOSED_BELOW_DEG))
        self.rod = Rod(reach=STAND_OFF + d.post_depth / 2 + at_60)
        #: How far the rod went out last (None: all the way), for pictures.
        self.touched: float | None = None

    def work(self) -> tuple[str, dict[str, float]]:
        r = self.robot
        home = r.belief.mean.copy()
        stop = -r.doorway.post_depth / 2 - STAND_OFF - r.build.length / 2
        r.follow([SetPoint(0.0, stop, math.pi / 2)])
        self.touched = r.read(self.rod)
        r.follow([SetPoint(float(home[0]), float(home[1]), float(home[2]), forwards=False)])
        return ("up" if self.touched is None else "shut"), {}


def touch(context: ModuleContext) -> TouchProbe:
    """The module plug-in ``touch``: the touch probe, in a pybullet world."""
    return pybullet_module(context, TouchProbe, "a rod's contact with the scene")
