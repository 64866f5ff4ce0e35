"""Simulated sensors from pybullet ray casts: the sonar ring and the line striper.

Sonars (B.2, D.2): a ring of 16 over 200 degrees at the front of the robot, each a
30-degree cone cast as a fan of rays; a sonar's range is its nearest hit, with
noise.  Ray batches are cut below pybullet's limit of 16384 rays per call.

Line striper (C.2): a light source below a pinhole CCD camera, at baseline B along
the camera's x axis, projects three horizontal light planes at angles gamma to the
optical axis; the camera is tilted down by phi.  What the camera sees are pixel
coordinates (d_x along its x axis, d_y along its y axis, with noise) of the points
the planes light; the beta estimator recovers 3-D points from those pixels alone
(eqs. C.3-C.6) and the door angle from them (C.7).

Camera frame: z along the optical axis, x "up" in the image's rows, y across its
columns.  Pixels here are d = f * (x/z, y/z), so tan(alpha) = d_x / f: the sign of
eq. C.4 is folded into the pixel axis, and C.3 and C.6 read as printed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from .quiet_pybullet import pb

from .world import World

RAY_BATCH_LIMIT = 16384


def cast(world: World, starts: np.ndarray, ends: np.ndarray, normals: bool = False):
    """(hit?, hit fraction, hit position[, surface normal]) per ray, in batches under pybullet's limit."""
    hit, fraction, position, normal = [], [], [], []
    for i in range(0, len(starts), RAY_BATCH_LIMIT - 1):
        out = pb.rayTestBatch(starts[i:i + RAY_BATCH_LIMIT - 1].tolist(), ends[i:i + RAY_BATCH_LIMIT - 1].tolist(),
                              physicsClientId=world.client)
        for body, _, frac, pos, nrm in out:
            hit.append(body >= 0 and body != world.body)
            fraction.append(frac)
            position.append(pos)
            normal.append(nrm)
    result = (np.array(hit, dtype=bool), np.array(fraction), np.array(position).reshape(-1, 3))
    return (*result, np.array(normal).reshape(-1, 3)) if normals else result


@dataclass(frozen=True)
class SonarRing:
    """The Labmate's sonar ring (B.2, D.2): its layout, cones, range and noise, cast as rays."""

    count: int = 16
    spread_deg: float = 200.0
    opening_deg: float = 30.0
    rays_across: int = 9          # per cone, horizontally
    rays_up: int = 3              # per cone, vertically
    height: float = 0.30
    max_range: float = 5.0
    noise: float = 0.01           # metres
    #: Sound reflects back from a flat surface only near normal incidence (degrees), and
    #: from any direction off a corner (B.3: the door frame is a corner reflector).
    specular_deg: float = 2.5
    corner_radius: float = 0.03

    def angles(self) -> np.ndarray:
        """Each sonar's direction relative to the robot's heading (radians)."""
        half = math.radians(self.spread_deg) / 2
        return np.linspace(-half, half, self.count)

    def rays(self, pose: np.ndarray, robot_radius: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Starts and ends of every ray of every cone, and the sonar each belongs to."""
        x, y, theta = pose
        half = math.radians(self.opening_deg) / 2
        across = np.linspace(-half, half, self.rays_across)
        up = np.linspace(-half / 3, half / 3, self.rays_up)
        starts, ends, owner = [], [], []
        for k, a in enumerate(self.angles()):
            heading = theta + a
            origin = np.array([x + robot_radius * math.cos(heading), y + robot_radius * math.sin(heading), self.height])
            for da in across:
                for de in up:
                    direction = np.array([math.cos(heading + da) * math.cos(de),
                                          math.sin(heading + da) * math.cos(de), math.sin(de)])
                    starts.append(origin)
                    ends.append(origin + self.max_range * direction)
                    owner.append(k)
        return np.array(starts), np.array(ends), np.array(owner)

    def scan(self, world: World) -> np.ndarray:
        """The range of each sonar (metres), ``max_range`` where nothing answers."""
        starts, ends, owner = self.rays(world.pose, world.robot.length / 2)
        hit, fraction, points, normals = cast(world, starts, ends, normals=True)
        direction = (ends - starts) / np.linalg.norm(ends - starts, axis=1, keepdims=True)
        facing = -np.einsum("ij,ij->i", direction, normals)
        specular = facing >= math.cos(math.radians(self.specular_deg))
        corners = world.corners()
        near_corner = np.zeros(len(points), dtype=bool)
        if len(corners):
            gaps = np.linalg.norm(points[:, None, :2] - corners[None, :, :], axis=2)
            near_corner = gaps.min(axis=1) <= self.corner_radius
        hit &= specular | near_corner
        distance = np.where(hit, fraction * self.max_range, np.inf)
        ranges = np.full(self.count, np.inf)
        np.minimum.at(ranges, owner, distance)
        noisy = ranges + world.rng.normal(0, self.noise, self.count)
        return np.where(np.isfinite(ranges), np.clip(noisy, 0.0, self.max_range), self.max_range)


@dataclass(frozen=True)
class LineStriper:
    """The line striper and its camera (fig. C.2); B < 0: the light source is below the camera."""

    focal: float = 500.0                  # pixels
    rows: int = 480                       # image size: d_x in [-rows/2, rows/2]
    columns: int = 640
    baseline: float = -0.15               # B (metres, along the camera x axis)
    gammas_deg: tuple[float, float, float] = (9.0, 12.0, 15.0)   # the three planes; the middle is the centre
    tilt_deg: float = 10.0                # phi: camera pitched down
    height: float = 0.90                  # camera height on the mast
    forward: float = 0.30                 # camera ahead of the robot's centre
    pixel_noise: float = 0.3
    rays_per_stripe: int = 71
    fan_deg: float | None = 22.0          # the light planes' width (None: the camera's whole view)
    max_range: float = 6.0

    def _spread(self) -> np.ndarray:
        """Slopes across the light planes; ray k images in column f * spread[k] at every depth."""
        half = math.atan(self.columns / 2 / self.focal)
        if self.fan_deg is not None:
            half = min(half, math.radians(self.fan_deg) / 2)
        return np.tan(np.linspace(-half, half, self.rays_per_stripe))

    @property
    def column_spacing(self) -> float:
        """Pixels between the image columns of neighbouring light rays."""
        spread = self._spread()
        return float(self.focal * (spread[1] - spread[0]))

    # -- frames -----------------------------------------------------------------------
    def camera_frame(self, pose: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The camera's origin and its axes (rows x, y, z) in world coordinates."""
        x, y, theta = pose
        phi = math.radians(self.tilt_deg)
        ahead = np.array([math.cos(theta), math.sin(theta), 0.0])
        left = np.array([-math.sin(theta), math.cos(theta), 0.0])
        z_axis = math.cos(phi) * ahead - math.sin(phi) * np.array([0, 0, 1.0])
        x_axis = math.sin(phi) * ahead + math.cos(phi) * np.array([0, 0, 1.0])
        origin = np.array([x, y, self.height]) + self.forward * ahead
        return origin, np.vstack([x_axis, left, z_axis])

    def lit_points(self, world: World) -> list[np.ndarray]:
        """The world points each light plane lights that the camera can see (for pictures)."""
        return [points for points, _ in self._seen(world)]

    def image(self, world: World) -> list[np.ndarray]:
        """What the camera sees of each stripe: an (k, 2) array of (d_x, d_y) pixels per plane.

        The beta estimator gets these pooled, without knowing which plane lit which pixel.
        """
        return [pixels for _, pixels in self._seen(world)]

    def _seen(self, world: World) -> list[tuple[np.ndarray, np.ndarray]]:
        """Per light plane: the lit points the camera sees, and their noisy pixels."""
        origin, axes = self.camera_frame(world.pose)
        source = origin + self.baseline * axes[0]
        spread = self._spread()
        seen = []
        for gamma in np.radians(self.gammas_deg):
            directions = (np.tan(gamma) * axes[0][None, :] + spread[:, None] * axes[1][None, :] + axes[2][None, :])
            directions /= np.linalg.norm(directions, axis=1, keepdims=True)
            hit, _, points = cast(world, np.repeat(source[None], len(directions), 0),
                                  source + self.max_range * directions)
            points = points[hit]
            if len(points):
                # The camera sees a lit point only if nothing stands between them.
                toward = points - origin
                clear, _, _ = cast(world, np.repeat(origin[None], len(points), 0), origin + toward * 0.999)
                points = points[~clear]
            local = (points - origin) @ axes.T               # camera coordinates (x, y, z)
            ahead = local[:, 2] > 0.05
            points, local = points[ahead], local[ahead]
            pixels = self.focal * local[:, :2] / local[:, 2:3]
            pixels = pixels + world.rng.normal(0, self.pixel_noise, pixels.shape)
            inside = (np.abs(pixels[:, 0]) <= self.rows / 2) & (np.abs(pixels[:, 1]) <= self.columns / 2)
            seen.append((points[inside], pixels[inside]))
        return seen

    # -- triangulation (C.3-C.6) --------------------------------------------------------
    def triangulate(self, pixels: np.ndarray, gamma_deg: float) -> np.ndarray:
        """Camera-frame points (x, y, z) of one stripe's pixels: z = B / (tan a - tan g), x = d_x z / f."""
        tan_alpha = pixels[:, 0] / self.focal                                   # C.4 (our pixel sign)
        z = self.baseline / (tan_alpha - math.tan(math.radians(gamma_deg)))     # C.3
        return np.column_stack([pixels[:, 0] * z / self.focal, pixels[:, 1] * z / self.focal, z])  # C.6

    def horizontal(self, points: np.ndarray) -> np.ndarray:
        """(Z, Y): depth ahead and offset to the left, in the robot's horizontal frame.

        Undoes the camera's tilt phi exactly; the paper's Z = z cos(phi) is this for
        points near the optical axis.
        """
        phi = math.radians(self.tilt_deg)
        depth = points[:, 2] * math.cos(phi) + points[:, 0] * math.sin(phi)
        return np.column_stack([depth, points[:, 1]])
