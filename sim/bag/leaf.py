"""The door leaf's angle from points seen in the doorway: what the camera and the laser scanner share.

Points are given in the doorway's frame (x along the wall, y into room B, the
doorway's centre at the origin), as the module places them: by the robot's belief
(the camera) or by the door posts it found (the scanner).  Between the posts only
the leaf can stand, so the points there, at leaf's length from the hinge, are the
leaf's; their median angle about the hinge is beta.  A doorway with none is open:
the leaf has swung out of the way (beyond 90 degrees it is behind the left post).
"""

from __future__ import annotations

import math

import numpy as np

from ..facts import door_closed
from ..world import DoorwaySpec

#: Points nearer the posts than this (metres) are left out: a post seen off by the belief's error.
POST_MARGIN = 0.10
#: The leaf's points needed to judge its angle.
MIN_POINTS = 6


def hinge(doorway: DoorwaySpec) -> np.ndarray:
    """The hinge's place in the doorway's frame: the left post's inner face, mid-leaf."""
    return np.array([-doorway.width / 2, doorway.post_depth / 2 - doorway.door_thickness / 2])


def leaf_angle(points: np.ndarray, doorway: DoorwaySpec) -> float | None:
    """Beta in degrees from (x, y) points in the doorway's frame, None when the doorway holds no leaf.

    >>> d = DoorwaySpec()
    >>> s = np.linspace(0.3, 0.8, 20)[:, None]
    >>> round(leaf_angle(hinge(d) + s * [math.cos(math.radians(40)), math.sin(math.radians(40))], d), 6)
    40.0
    >>> leaf_angle(np.zeros((0, 2)), d) is None
    True
    """
    points = np.asarray(points, dtype=float).reshape(-1, 2)
    h = hinge(doorway)
    inside = (np.abs(points[:, 0]) < doorway.width / 2 - POST_MARGIN) & (points[:, 1] > -doorway.post_depth)
    offset = points[inside] - h
    reach = np.hypot(offset[:, 0], offset[:, 1])
    leaf = offset[(reach > 0.15) & (reach < doorway.width)]
    if len(leaf) < MIN_POINTS:
        return None
    return float(np.median(np.degrees(np.arctan2(leaf[:, 1], leaf[:, 0]))))


def door_report(beta: float | None) -> str:
    """``shut`` for a leaf closed for the robot (beta < 60, Table 7.2), ``up`` for an open one or none."""
    return "up" if beta is None or not door_closed(beta) else "shut"
