"""The laser scanner: a planar lidar by ray casts, finding the door posts and the leaf between them.

The scanner sits on the sonars' mast and turns with it, so it cannot work while
the sonars do: it asks for the mast's token (``sonars``) with its own.  Its ranges
are a centimetre good out to 8 m, far better than the sonars' cones.  The module
finds the wall and the two door posts standing proud of it in the scan itself, so
the doorway's frame comes from what it sees, not from the belief: the position's
error does not move the leaf.  Only the heading's small error turns it.  One second.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..asking import AskingModule
from ..plugin_api import ModuleContext
from ..robot import Robot
from ..sensors import cast
from ..world import DoorwaySpec, World
from .facts import LIDAR
from .leaf import door_report, leaf_angle
from .plugin import pybullet_module



@dataclass(frozen=True)
class Scanner:
    """A planar laser scanner: its field (degrees), beams, height on the mast, range and noise (metres)."""

    field_deg: float = 270.0
    beams: int = 541
    height: float = 0.45
    forward: float = 0.25
    max_range: float = 8.0
    noise: float = 0.01

    def angles(self) -> np.ndarray:
        """Each beam's direction relative to the heading (radians, left positive)."""
        half = math.radians(self.field_deg) / 2
        return np.linspace(-half, half, self.beams)

    def read(self, world: World) -> np.ndarray:
        """One range per beam (metres from the scanner), ``inf`` where nothing answers."""
        x, y, theta = world.pose
        origin = np.array([x + self.forward * math.cos(theta), y + self.forward * math.sin(theta), self.height])
        heading = theta + self.angles()
        ends = origin + self.max_range * np.column_stack([np.cos(heading), np.sin(heading), np.zeros(self.beams)])
        hit, fraction, _ = cast(world, np.repeat(origin[None], self.beams, 0), ends)
        ranges = fraction * self.max_range + world.rng.normal(0.0, self.noise, self.beams)
        return np.where(hit, ranges, np.inf)


def doorway_points(ranges: np.ndarray, scanner: Scanner, doorway: DoorwaySpec) -> np.ndarray | None:
    """The scan's points in the doorway's frame, placed by the wall and the posts found in the scan (None when
    the posts are not both seen).

    In the scanner's frame (f ahead, l to the left) the wall is the line fitted to
    the points well to the sides, and the posts are what stands 2-8 cm proud of it
    within the doorway's reach; the posts' inner edges place the doorway's centre.
    """
    seen = np.isfinite(ranges)
    a = scanner.angles()[seen]
    f, l = ranges[seen] * np.cos(a), ranges[seen] * np.sin(a)
    beside = doorway.width / 2 + doorway.post_width + 0.25
    side = (f > 0.1) & (np.abs(l) > beside) & (np.abs(l) < beside + 1.5)
    if side.sum() < 8:
        return None
    # the wall's line f = c + s l, fitted: the heading's error tilts it
    (s, c), *_ = np.linalg.lstsq(np.column_stack([l[side], np.ones(side.sum())]), f[side], rcond=None)
    norm = math.hypot(1.0, s)
    along = (l + (f - c) * s) / norm                     # along the wall, to the left
    off = (f - c - s * l) / norm                          # from the wall's face, away from the robot
    proud = doorway.post_depth / 2 - doorway.wall_thickness / 2
    posts = (off > -proud - 0.03) & (off < -proud / 2) & (np.abs(along) < 1.0)
    left, right = posts & (along > 0), posts & (along < 0)
    if not left.any() or not right.any():
        return None
    centre = (float(along[left].min()) + float(along[right].max())) / 2
    # the doorway's frame: x along the wall to the robot's right (room A faces +y), y into room B
    x = -(along - centre)
    y = off - doorway.wall_thickness / 2
    return np.column_stack([x, y])


class LaserScanner(AskingModule):
    """The laser scanner: one scan, read in the frame of the posts it finds."""

    facts = LIDAR
    robot: Robot

    def __init__(self, robot: Robot) -> None:
        super().__init__(robot)
        self.scanner = Scanner()
        #: The beta it read last (None: no leaf, or no doorway found), for pictures and calibration.
        self.beta: float | None = None

    def work(self) -> tuple[str, dict[str, float]]:
        points = doorway_points(self.robot.read(self.scanner), self.scanner, self.robot.doorway)
        if points is None:
            self.beta = None
            return "shut", {}  # no doorway where it should be: the wall, as a closed door looks
        self.beta = leaf_angle(points, self.robot.doorway)
        return door_report(self.beta), {}


def lidar(context: ModuleContext) -> LaserScanner:
    """The module plug-in ``lidar``: the laser scanner, in a pybullet world."""
    return pybullet_module(context, LaserScanner, "a planar laser scan")
