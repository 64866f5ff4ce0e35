"""The camera door detector: the door leaf's plane and angle from a rendered depth image.

A depth camera on the mast (pybullet's renderer, headless) looks ahead; its depth
noise grows with the square of the range, as a stereo or structured-light camera's
does, so it is worse at a distance, and it needs light: in a dimmer scene the
noise grows and pixels go without depth.  Its exposure tells the module how well
the scene is lit, and below :data:`DARK` the module does not ask for the camera at
all (as the pinger does not ask where its beam cannot pass): its model, calibrated
in the lit lab, holds where it asks.  The module lifts each pixel to a 3-D point,
places the points in the doorway's frame by the robot's *belief* about its pose,
keeps those at the leaf's height, and reads beta from the points between the door
posts (:mod:`.leaf`).  Half a second of the camera, nothing else: cheap, but its
frame is the belief's, so a position error becomes an error in beta, and a large
one puts a post or the wall where the leaf should be.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..asking import AskingModule
from ..plugin_api import ModuleContext
from ..quiet_pybullet import pb
from ..robot import Robot
from ..world import World
from .facts import CAMERA
from .leaf import door_report, leaf_angle
from .plugin import pybullet_module



@dataclass(frozen=True)
class DepthCamera:
    """A depth camera on the mast: its image size, field of view (vertical, degrees), range and noise."""

    width: int = 64
    height: int = 48
    fov_deg: float = 58.0
    near: float = 0.1
    far: float = 6.0
    mount_height: float = 0.95
    forward: float = 0.30
    #: The depth's standard deviation is this times the squared depth (metres per square metre), in full light;
    #: it grows as the light falls.
    noise_per_m2: float = 0.01

    def _frame(self, pose: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        x, y, theta = pose
        ahead = np.array([math.cos(theta), math.sin(theta), 0.0])
        right = np.array([math.sin(theta), -math.cos(theta), 0.0])
        eye = np.array([x, y, self.mount_height]) + self.forward * ahead
        return eye, ahead, right

    def read(self, world: World) -> np.ndarray:
        """Depth along the optical axis per pixel (metres, rows top to bottom), ``inf`` where nothing is."""
        eye, ahead, _ = self._frame(world.pose)
        view = pb.computeViewMatrix(eye.tolist(), (eye + ahead).tolist(), [0, 0, 1])
        projection = pb.computeProjectionMatrixFOV(self.fov_deg, self.width / self.height, self.near, self.far)
        image = pb.getCameraImage(self.width, self.height, view, projection, renderer=pb.ER_TINY_RENDERER,
                                  physicsClientId=world.client)
        buffer = np.reshape(np.asarray(image[3], dtype=float), (self.height, self.width))
        depth = self.far * self.near / (self.far - (self.far - self.near) * buffer)
        light = max(world.lighting, 1e-3)
        depth = depth + world.rng.normal(0.0, 1.0, depth.shape) * self.noise_per_m2 * depth ** 2 / light
        unseen = buffer >= 1.0 - 1e-6
        if light < DARK:  # too dim: a share of the pixels find no depth
            unseen = unseen | (world.rng.random(depth.shape) > light / DARK)
        return np.where(unseen, np.inf, depth)

    def points(self, depth: np.ndarray, pose: np.ndarray) -> np.ndarray:
        """The 3-D points of a depth image, as seen from ``pose`` (the robot's belief, for a module)."""
        eye, ahead, right = self._frame(pose)
        tan_v = math.tan(math.radians(self.fov_deg) / 2)
        tan_h = tan_v * self.width / self.height
        u = (2 * (np.arange(self.width) + 0.5) / self.width - 1) * tan_h
        v = (1 - 2 * (np.arange(self.height) + 0.5) / self.height) * tan_v
        uu, vv = np.meshgrid(u, v)
        seen = np.isfinite(depth)
        z = depth[seen]
        return (eye[None, :] + z[:, None] * (ahead[None, :] + uu[seen][:, None] * right[None, :]
                                             + vv[seen][:, None] * np.array([0, 0, 1.0])[None, :]))


#: Below this lighting the camera's pixels start to go without depth, and the module does not ask for it.
DARK = 0.3


@dataclass(frozen=True)
class Exposure:
    """The camera's exposure meter: how well the scene before it is lit, 0 to 1."""

    def read(self, world: World) -> float:
        return float(np.clip(world.lighting, 0.0, 1.0))


#: Heights at which a point is the leaf's, not the floor's (metres).
LEAF_HEIGHTS = (0.3, 1.6)


class CameraDoorDetector(AskingModule):
    """The camera door detector: one depth image, read in the believed pose."""

    facts = CAMERA
    robot: Robot

    def __init__(self, robot: Robot) -> None:
        super().__init__(robot)
        self.camera = DepthCamera()
        self.exposure = Exposure()
        #: The beta it read last (None: no leaf in the doorway), for pictures and calibration.
        self.beta: float | None = None

    def wants_sensors(self) -> bool:
        """Only where the scene is lit well enough for the camera to see depth."""
        return self.robot.read(self.exposure) >= DARK

    def work(self) -> tuple[str, dict[str, float]]:
        points = self.camera.points(self.robot.read(self.camera), self.robot.belief.mean)
        low, high = LEAF_HEIGHTS
        points = points[(points[:, 2] > low) & (points[:, 2] < high)]
        self.beta = leaf_angle(points[:, :2], self.robot.doorway)
        return door_report(self.beta), {}


def camera(context: ModuleContext) -> CameraDoorDetector:
    """The module plug-in ``camera``: the camera door detector, in a pybullet world."""
    return pybullet_module(context, CameraDoorDetector, "a rendered depth image")
