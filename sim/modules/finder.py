"""The door finder (appendix B.3-B.4), from sonar scans along a pre-planned path.

The robot drives a pre-planned path in front of the door (B.4, fig. B.3: across
the doorway and back, facing it), scanning its sonars at every step.  Each reading
is an arc of possible reflecting points at its range across the sonar's cone,
placed by the robot's believed pose.  The door-post map is a histogram of 2 cm
cells in which a cell's count goes up only when an arc crosses it from a direction
more than 5 degrees away from those already recorded there (B.3): a corner returns
sound from many directions, a flat surface from one, so the door posts' corners
stand out.

Readings square to the wall beside the doorway give the wall's line segment; the
model has the wall along x, so the segment's slope is the believed heading's
error, which is corrected (B.3: matching line segments to the model walls fixes
the orientation).  The match of the door posts is model driven too (B.3): the posts' front corners, where the model of the
doorway puts them, are slid over the map, and the shift that gathers the most
counts at all of them at once is the error of the believed position.  A match must
be strong enough and inside the search window (the finder's range, 50 cm, B.5);
otherwise the finder reports ``pos_bad`` and leaves the belief alone.
"""

from __future__ import annotations

import math

import numpy as np

from ..sensors import SonarRing
from ..robot import Robot

CELL = 0.02                  # metres
DIRECTIONS_APART = math.radians(5.0)
WINDOW = 0.50                # metres: the shifts searched (B.5's range)
MIN_SCORE = 120              # counts gathered at the corners by a true match (found by experiment)
SWEEP = 0.90                 # metres either side of the start: across the doorway and along the wall
STEP = 0.04                  # metres between scans
FIXED_SIGMA = 0.04           # the uncertainty left after a fix (B.5: under 10 cm)
HEADING_SIGMA = math.radians(1.5)  # the heading's uncertainty after squaring up to the wall
ARC_POINTS = 61


def front_corners(robot: Robot) -> np.ndarray:
    """The door posts' corners facing room A, where the model of the doorway has them."""
    d = robot.doorway
    y = -d.post_depth / 2
    xs = (d.width / 2, d.width / 2 + d.post_width)
    return np.array([[s * x, y] for s in (-1, 1) for x in xs])


class DoorPostMap:
    """The histogram of B.3 (fig. B.2) over the area around the doorway."""

    def __init__(self, low: np.ndarray, high: np.ndarray) -> None:
        self.low = low
        self.shape = tuple((np.ceil((high - low) / CELL)).astype(int) + 1)
        self.counts = np.zeros(self.shape)
        self._seen: dict[tuple[int, int], list[float]] = {}

    def add(self, points: np.ndarray, directions: np.ndarray) -> None:
        index = np.round((points - self.low) / CELL).astype(int)
        inside = np.all((index >= 0) & (index < np.array(self.shape)), axis=1)
        for (i, j), direction in zip(map(tuple, index[inside]), directions[inside]):
            angles = self._seen.setdefault((i, j), [])
            if all(abs(direction - a) > DIRECTIONS_APART for a in angles):
                angles.append(float(direction))
                self.counts[i, j] += 1

    def gathered(self, points: np.ndarray) -> float:
        """Counts within one cell of each point."""
        total = 0.0
        for i, j in np.round((points - self.low) / CELL).astype(int):
            total += self.counts[max(i - 1, 0):i + 2, max(j - 1, 0):j + 2].sum()
        return total


def scan_into(robot: Robot, ring: SonarRing, door_map: DoorPostMap, wall: list[tuple[float, float]]) -> None:
    """One sonar scan: every reading an arc in the map, placed by the believed pose, and
    the readings square to the wall as points of it (for the wall's line segment, B.3)."""
    ranges = robot.sonar_ranges(ring)
    bx, by, bth = robot.belief.mean
    radius = robot.build.length / 2
    half = math.radians(ring.opening_deg) / 2
    spread = np.linspace(-half, half, ARC_POINTS)
    for k, a in enumerate(ring.angles()):
        if ranges[k] >= ring.max_range:
            continue
        axis = bth + a
        origin = np.array([bx + radius * math.cos(axis), by + radius * math.sin(axis)])
        directions = axis + spread
        door_map.add(origin + ranges[k] * np.column_stack([np.cos(directions), np.sin(directions)]), directions)
        if abs(math.remainder(axis - math.pi / 2, 2 * math.pi)) < half:
            # The wall answers only square to it: its point lies straight towards the
            # wall from the sonar, whatever the sonar's own axis within the cone.
            wall.append((float(origin[0]), float(origin[1] + ranges[k])))


def wall_heading_error(robot: Robot, wall: list[tuple[float, float]]) -> float | None:
    """The believed heading's error from the wall's line segment beside the doorway (B.3).

    Driving along a wall that the belief takes to run along x, a heading error tilts
    the measured wall; the fitted slope is the error.  Points in front of the doorway
    (posts, door) are left out, and the worst fifth dropped before the final fit.
    """
    d = robot.doorway
    points = np.array([p for p in wall if abs(p[0]) > d.width / 2 + d.post_width + 0.15]).reshape(-1, 2)
    if len(points) < 6 or np.ptp(points[:, 0]) < 0.4:
        return None
    slope, intercept = np.polyfit(points[:, 0], points[:, 1], 1)
    residual = np.abs(points[:, 1] - (slope * points[:, 0] + intercept))
    points = points[residual <= np.quantile(residual, 0.8) + 1e-12]
    slope, _ = np.polyfit(points[:, 0], points[:, 1], 1)
    error = math.atan(slope)
    return error if abs(error) < math.radians(10) else None


def find_door(robot: Robot, ring: SonarRing = SonarRing()) -> tuple[str, np.ndarray | None]:
    """Drive the path, build the map, match the model: ``("pos_ok", shift)`` or ``("pos_bad", None)``."""
    return match(robot, *survey(robot, ring))


def survey(robot: Robot, ring: SonarRing = SonarRing()) -> tuple[DoorPostMap, list[tuple[float, float]]]:
    """Drive the pre-planned path (B.4), scanning: the door-post map (B.2-B.3) and the wall's points."""
    corners = front_corners(robot)
    margin = WINDOW + 1.0
    door_map = DoorPostMap(corners.min(axis=0) - margin, corners.max(axis=0) + margin)
    wall: list[tuple[float, float]] = []
    x0, _, _ = robot.belief.mean
    # B.4 / fig. B.3: along the wall to one side and to the other and back, then face the
    # doorway; driving parallel to the wall, the side sonars of the 200-degree ring face it.
    for target in (x0 - SWEEP, x0 + SWEEP, x0):
        bx = robot.belief.mean[0]
        if abs(target - bx) < 1e-9:
            continue
        robot.turn_to(0.0 if target > bx else math.pi)
        while abs(target - robot.belief.mean[0]) > 1e-9:
            scan_into(robot, ring, door_map, wall)
            step = min(STEP, abs(target - robot.belief.mean[0]))
            if robot.drive(step) < step - 1e-9:
                break  # the path check stopped the robot: sense from where it is
    robot.turn_to(math.pi / 2)
    scan_into(robot, ring, door_map, wall)
    return door_map, wall


def match(robot: Robot, door_map: DoorPostMap, wall: list[tuple[float, float]]) -> tuple[str, np.ndarray | None]:
    """Square the heading up to the wall, then match the model's post corners to the map (B.3)."""
    corners = front_corners(robot)
    tilt = wall_heading_error(robot, wall)
    if tilt is not None:
        robot.belief.mean[2] -= tilt
        robot.belief.cov[2, 2] = min(robot.belief.cov[2, 2], HEADING_SIGMA ** 2)
    shifts = np.arange(-WINDOW, WINDOW + 1e-9, CELL)
    score, best = max(((door_map.gathered(corners - np.array([tx, ty])), (tx, ty))
                       for tx in shifts for ty in shifts), key=lambda s: s[0])
    at_edge = max(abs(best[0]), abs(best[1])) >= WINDOW - 1e-9
    if score < MIN_SCORE or at_edge:
        return "pos_bad", None
    return "pos_ok", np.array(best)


def fix_position(robot: Robot, shift: np.ndarray) -> None:
    """The believed position moves by the error found, with the small uncertainty of a fix (B.5)."""
    mean = robot.belief.mean.copy()
    mean[:2] += shift
    robot.fix(mean, np.diag([FIXED_SIGMA ** 2, FIXED_SIGMA ** 2, robot.belief.cov[2, 2]]))
