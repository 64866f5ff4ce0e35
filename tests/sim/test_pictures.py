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


def test_the_scene_has_a_legend_for_every_mark_a_title_and_a_frame_that_holds_the_whole_drive():
    from sensorplan.sim.pictures import MARGIN, scene_figure

    with World.at_door(60.0, 0.1, seed=2) as w:
        w.follow([])
        far = (np.array([0.3, -4.2, 0.0]), np.array([0.5, -4.0, 0.0]))
        w.trail.insert(0, far)  # a drive that started 4 m from the wall
        fig = scene_figure(w, title="beta = 60 deg: pinger -> go; ended in room-B")
    (ax,) = fig.axes
    labels = {t.get_text() for t in ax.get_legend().get_texts()}
    assert {"sonar cones to their echoes (faint: none)", "robot (truth)", "robot (belief)", "2-sigma uncertainty",
            "door, beta = 60 deg", "start (truth)", "path (truth)", "path (belief)"} <= labels
    assert ax.get_title(loc="left") == "beta = 60 deg: pinger -> go; ended in room-B"
    low, high = ax.get_ylim()
    assert low <= -4.2 - MARGIN + 1e-9 and high >= 1.5


def test_the_camera_picture_reads_the_leaf_and_says_beta_as_read_beside_the_truth():
    from sensorplan.sim.pictures import camera_figure, leaf_as_read

    with World.at_door(30.0, 0.02, seed=1) as w:
        w.follow([])
        leaf = leaf_as_read(w)
        fig = camera_figure(w)
    assert leaf is not None and abs(leaf.beta - 30.0) < 8.0
    heading = fig.texts[0].get_text()
    assert f"beta as read {leaf.beta:.0f} deg" in heading and "true beta 30 deg" in heading
    (ax,) = fig.axes
    assert {t.get_text() for t in ax.get_legend().get_texts()} == {"stripe hits (three light planes)",
                                                                   "door leaf as read (C.3)"}
