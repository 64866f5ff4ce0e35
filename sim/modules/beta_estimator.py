"""The beta estimator's image processing (appendix C.3), from line-striper pixels alone.

Seed points on the centre stripe are found where a column of the image shows
exactly three lit rows (the middle one is the centre stripe); the centre-stripe
points are grown into regions of neighbouring columns whose rows change smoothly;
a line is fitted to each region by linear regression; two points of the line are
triangulated (eqs. C.3-C.6) and the region's door angle follows from eq. C.7.  The
final beta is the one of the region with the largest horizontal extent.  The
module works in its believed pose: errors in it become errors in beta, and from
about 30 cm off the stripe falls on the wall beside the door (C.4).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..sensors import LineStriper
from ..world import DoorwaySpec

COLUMN_BIN = 3.0       # pixels: columns grouped for the three-maxima test
JUMP = 6.0             # pixels: a larger step in rows between neighbouring columns ends a region
MIN_REGION = 8         # points in a region worth a line


@dataclass(frozen=True)
class Segment:
    """One region of the centre stripe: its pixel extent and the beta it gives."""

    columns: float
    beta: float
    ends_world: tuple[tuple[float, float], tuple[float, float]]


def centre_stripe(pixels: np.ndarray, column: float = COLUMN_BIN) -> np.ndarray:
    """The centre stripe's pixels: the middle row where a column has exactly three."""
    if not len(pixels):
        return np.zeros((0, 2))
    bins = np.round(pixels[:, 1] / column).astype(int)
    seeds = []
    for b in np.unique(bins):
        cells = pixels[bins == b]
        if len(cells) == 3:
            seeds.append(cells[np.argsort(cells[:, 0])[1]])
    return np.array(seeds).reshape(-1, 2)


def regions(points: np.ndarray) -> list[np.ndarray]:
    """Centre-stripe points grown into regions along the columns."""
    if not len(points):
        return []
    ordered = points[np.argsort(points[:, 1])]
    cuts = np.flatnonzero((np.abs(np.diff(ordered[:, 0])) > JUMP) | (np.diff(ordered[:, 1]) > 4 * COLUMN_BIN)) + 1
    return [r for r in np.split(ordered, cuts) if len(r) >= MIN_REGION]


def segment_beta(region: np.ndarray, striper: LineStriper, pose: np.ndarray) -> Segment:
    """The door angle of one region, by a line fit, C.3-C.6 for its ends, and C.7."""
    slope, intercept = np.polyfit(region[:, 1], region[:, 0], 1)
    ends_y = np.array([region[:, 1].min(), region[:, 1].max()])
    ends = np.column_stack([intercept + slope * ends_y, ends_y])
    gamma = striper.gammas_deg[len(striper.gammas_deg) // 2]
    (z1, y1), (z2, y2) = striper.horizontal(striper.triangulate(ends, gamma))
    x, y, theta = pose
    ahead, left = np.array([math.cos(theta), math.sin(theta)]), np.array([-math.sin(theta), math.cos(theta)])
    origin = np.array([x, y]) + striper.forward * ahead
    p1, p2 = origin + z1 * ahead + y1 * left, origin + z2 * ahead + y2 * left
    dx, dy = p2 - p1
    # C.7 in the doorway's frame (0 along the wall, 90 square to it); a line has no
    # direction, so the angle is taken in (-45, 135] degrees.
    beta = math.degrees(math.atan2(dy, dx)) % 180.0
    if beta > 135.0:
        beta -= 180.0
    return Segment(float(ends_y[1] - ends_y[0]), beta, (tuple(p1), tuple(p2)))


def in_door_sweep(segment: Segment, doorway: DoorwaySpec) -> bool:
    """Whether a region lies where the door can be, by the model and the believed pose.

    The door sweeps a quarter disc from its hinge into room B; a region on the wall
    beside the doorway lies outside it -- unless the believed pose is so far off
    that the wall appears there, which is how the estimator comes to read the wall.
    """
    hinge = np.array([-doorway.width / 2, doorway.post_depth / 2 - doorway.door_thickness / 2])
    middle = (np.array(segment.ends_world[0]) + np.array(segment.ends_world[1])) / 2
    return bool(np.linalg.norm(middle - hinge) <= doorway.width + 0.1 and middle[1] >= hinge[1] - 0.15
                and middle[0] >= hinge[0] - 0.1)


def estimate_beta(image: list[np.ndarray], striper: LineStriper, believed_pose: np.ndarray,
                  doorway: DoorwaySpec | None = None) -> float | None:
    """Beta (degrees) from the longest centre-stripe region, or None when nothing is seen.

    With the ``doorway``'s model, only regions where the door can be are considered
    (the module's a priori model knowledge, C.3).
    """
    pixels = np.vstack([p for p in image if len(p)]) if any(len(p) for p in image) else np.zeros((0, 2))
    column = striper.column_spacing if striper.fan_deg is not None else COLUMN_BIN
    found = [segment_beta(r, striper, believed_pose) for r in regions(centre_stripe(pixels, column))]
    if doorway is not None:
        found = [s for s in found if in_door_sweep(s, doorway)]
    if not found:
        return None
    return max(found, key=lambda s: s.columns).beta
