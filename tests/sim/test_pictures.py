"""Pictures of the pybullet world: what the line striper sees, and the scene with the path and the map."""

import math

import numpy as np
import pybullet as pb
import pytest

from sensorplan.sim.pictures import camera_image, project, snapshot
from sensorplan.sim.sensors import LineStriper
from sensorplan.sim.world import World


def test_projection_puts_the_cameras_aim_at_the_centre_of_the_image():
    with World.at_door(90.0, 0.05, seed=0) as w:
        striper = LineStriper()
        origin, axes = striper.camera_frame(w.pose)
        view = pb.computeViewMatrix(origin.tolist(), (origin + axes[2]).tolist(), axes[0].tolist())
        projection = pb.computeProjectionMatrixFOV(40.0, 320 / 240, 0.05, 20.0)
        centre, above = project(np.array([origin + 2 * axes[2], origin + 2 * axes[2] + 0.1 * axes[0]]),
                                view, projection, 320, 240)
        assert centre == pytest.approx([160, 120], abs=1e-4)  # float32 matrices
        assert above[1] < centre[1]  # the camera's x axis is "up" in the image


def test_the_camera_picture_shows_the_door_and_wall_and_the_stripes_hits(tmp_path):
    from matplotlib.image import imread

    path = tmp_path / "camera.png"
    with World.at_door(30.0, 0.05, seed=0) as w:
        w.follow([])
        hits = sum(len(p) for p in LineStriper().lit_points(w))
        camera_image(w, path)
    image = imread(path)[:, :, :3]
    lime = np.all(np.abs(image - np.array([0.0, 1.0, 0.0])) < 0.15, axis=2)
    assert hits > 0 and lime.sum() > 20                              # the stripe's hits, drawn
    door = np.all(np.abs(image - np.array([0.60, 0.38, 0.20])) < 0.2, axis=2)
    assert door.sum() > 1000                                         # the door, in its colour
    assert len({tuple(c) for c in (image.reshape(-1, 3) * 20).round().astype(int)}) > 5  # not flat colours


def test_the_snapshot_draws_the_path_driven_and_the_finders_map(tmp_path):
    from sensorplan.sim.modules import finder
    from sensorplan.sim.robot import Robot

    with World.at_door(90.0, 0.3, seed=4) as w:
        door_map, wall = finder.survey(Robot(w))
        assert len(w.trail) > 20 and door_map.counts.sum() > 0
        path = tmp_path / "scene.png"
        snapshot(w, path, door_map=door_map)
        plain = tmp_path / "plain.png"
        snapshot(w, plain)
    assert path.stat().st_size > plain.stat().st_size  # the map is drawn under the scene
    assert math.isfinite(float(np.linalg.norm(w.trail[-1][0] - w.trail[-1][1])))
