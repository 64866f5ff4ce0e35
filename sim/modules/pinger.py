"""The door pinger (appendix D.2), from the sonar ring.

A sonar may ping through the doorway when its beam, widened by the heading
uncertainty, passes between the door posts dilated by the positional uncertainty
(fig. D.1) -- computed from the robot's belief and the model of the doorway, never
from the true pose.  When at least one sonar may, the pinger asks for the sonars,
fires them, and reports ``shut`` if one of those sonars hears a return from the
doorway's distance or nearer, ``up`` otherwise.  A closed door returns sound only
to a sonar within 15 degrees of square to it (D.3-D.4), so an open door stays
silent.  The posts are dilated by two standard deviations (fig. D.1), and a return
counts as the door only from about the doorway's distance: a post's face, which
stands 10 cm proud of the doorway, is never taken for a closed door.
"""

from __future__ import annotations

import math

import numpy as np

from ..sensors import SonarRing
from ..robot import Robot
from ..world import DoorwaySpec, PoseBelief

DILATION_SIGMAS = 2.0
RETURN_BEYOND = 0.15   # metres beyond the doorway's plane still counted as the door
RETURN_BEFORE = 0.06   # metres before it: nearer is a post's face, not the door


def _edges(belief: PoseBelief, ring: SonarRing, radius: float, k: int) -> tuple[np.ndarray, float, float]:
    x, y, theta = belief.mean
    axis = theta + ring.angles()[k]
    origin = np.array([x + radius * math.cos(axis), y + radius * math.sin(axis)])
    half = math.radians(ring.opening_deg) / 2 + DILATION_SIGMAS * belief.heading_uncertainty
    return origin, axis - half, axis + half


def clear_sonars(belief: PoseBelief, ring: SonarRing, doorway: DoorwaySpec, radius: float) -> list[int]:
    """The sonars whose expanded beam passes between the dilated posts (fig. D.1)."""
    grow = DILATION_SIGMAS * belief.uncertainty
    front = -doorway.post_depth / 2 - grow          # the posts' dilated faces toward room A
    inner = doorway.width / 2 - grow                # the dilated opening: |x| < inner
    out = []
    for k in range(ring.count):
        origin, low, high = _edges(belief, ring, radius, k)
        if origin[1] >= front or inner <= 0:
            continue
        ok = True
        for edge in (low, high):
            dy = math.sin(edge)
            if dy <= 1e-9:
                ok = False
                break
            # where the edge ray crosses the dilated posts' front and back faces
            for face in (front, doorway.post_depth / 2 + grow):
                t = (face - origin[1]) / dy
                if abs(origin[0] + t * math.cos(edge)) >= inner:
                    ok = False
        if ok:
            out.append(k)
    return out


def doorway_distance(belief: PoseBelief, ring: SonarRing, radius: float, k: int) -> float:
    """How far along sonar k's axis the doorway's plane lies, by the belief."""
    origin, low, high = _edges(belief, ring, radius, k)
    axis = (low + high) / 2
    return (0.0 - origin[1]) / max(math.sin(axis), 1e-9)


def ping(robot: Robot, ring: SonarRing = SonarRing()) -> str | None:
    """Fire the sonars and judge the door; None when no sonar can see through the doorway."""
    radius = robot.build.length / 2
    sonars = clear_sonars(robot.belief, ring, robot.doorway, radius)
    if not sonars:
        return None
    ranges = robot.sonar_ranges(ring)
    for k in sonars:
        expected = doorway_distance(robot.belief, ring, radius, k)
        if expected - RETURN_BEFORE <= ranges[k] <= expected + RETURN_BEYOND:
            return "shut"
    return "up"
