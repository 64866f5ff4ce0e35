"""The bag's three door modules in the pybullet world: each judges the door from its own sensor's data."""

import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from sensorplan.sim.bag.camera import CameraDoorDetector, camera
from sensorplan.sim.bag.facts import BAG, CAMERA, LIDAR, TOUCH
from sensorplan.sim.bag.leaf import door_report, hinge, leaf_angle
from sensorplan.sim.bag.lidar import LaserScanner
from sensorplan.sim.bag.touch import TouchProbe
from sensorplan.sim.model_world import ModelRobot, ModelWorld
from sensorplan.sim.plugin_api import ModuleContext
from sensorplan.sim.robot import Robot
from sensorplan.sim.world import DoorwaySpec, World

BETAS = (5.0, 30.0, 45.0, 75.0, 90.0, 150.0)


def reports(cls, beta, uncertainty, seeds=range(3)):
    out = []
    for seed in seeds:
        world = World.at_door(beta, uncertainty, seed, shared=True)
        out.append(cls(Robot(world)).work())
    return out


@given(st.floats(2.0, 70.0), st.floats(0.2, 0.3), st.floats(0.8, 0.85))
@settings(max_examples=60, deadline=None)
def test_the_leaf_angle_is_read_back_from_points_on_the_leaf(beta, near, far):
    d = DoorwaySpec()
    along = np.linspace(near, far, 30)[:, None]
    points = hinge(d) + along * [math.cos(math.radians(beta)), math.sin(math.radians(beta))]
    assert leaf_angle(points, d) == pytest.approx(beta, abs=1e-9)


def test_a_doorway_with_no_leaf_in_it_is_open_and_posts_alone_are_not_a_leaf():
    d = DoorwaySpec()
    posts = np.array([[s * (d.width / 2 + 0.02), y] for s in (-1, 1) for y in np.linspace(-0.1, 0.1, 20)])
    assert leaf_angle(posts, d) is None and door_report(None) == "up"
    assert door_report(59.9) == "shut" and door_report(60.0) == "up"


@pytest.mark.slow
@pytest.mark.parametrize("beta", BETAS)
def test_each_module_reads_the_door_right_from_a_good_position(beta):
    right = "shut" if beta < 60 else "up"
    for cls in (CameraDoorDetector, LaserScanner, TouchProbe):
        assert [r for r, _ in reports(cls, beta, 0.05)] == [right] * 3, cls.__name__
        assert all(changes == {} for _, changes in reports(cls, beta, 0.05, [7]))  # no position fix


@pytest.mark.slow
def test_the_camera_reads_in_the_belief_so_a_large_error_fools_it_and_the_lidar_finds_the_posts_itself():
    seeds = range(20)
    camera_wrong = sum(r == "up" for r, _ in reports(CameraDoorDetector, 50.0, 0.45, seeds))
    lidar_wrong = sum(r == "up" for r, _ in reports(LaserScanner, 50.0, 0.35, seeds))
    assert camera_wrong >= 3 and lidar_wrong == 0


@pytest.mark.slow
def test_the_touch_probe_backs_off_to_where_it_was_and_its_rod_stops_at_a_closed_leaf():
    world = World.at_door(20.0, 0.05, 3, shared=True)
    robot = Robot(world)
    home = robot.belief.mean.copy()
    probe = TouchProbe(robot)
    assert probe.work() == ("shut", {})
    assert np.allclose(robot.belief.mean[:2], home[:2], atol=0.02)
    assert 0.2 < probe.touched < probe.rod.reach
    world.next_door(120.0, 0.05)
    assert probe.work() == ("up", {}) and probe.touched is None


def test_the_bag_asks_as_its_facts_say_and_the_lidar_asks_for_the_sonars_mast():
    assert [m.name for m in BAG] == ["camera", "lidar", "touch"]
    assert "sonars" in LIDAR.times and set(CAMERA.times) == {"depthcam"} and "vehicle" in TOUCH.times
    assert TOUCH.duration > 8.0 > LIDAR.duration > CAMERA.duration  # slower than the beta estimator


def test_a_bag_module_refuses_a_world_without_its_sensor():
    with pytest.raises(TypeError, match="module camera reads a rendered depth image.*ModelRobot"):
        camera(ModuleContext("camera", (), ModelRobot(ModelWorld(90.0, 0.05))))


def test_the_camera_asks_only_where_the_doorway_is_lit():
    world = World.at_door(30.0, 0.05, 1, shared=True)
    detector = CameraDoorDetector(Robot(world))
    assert detector.wants_sensors()
    world.next_door(30.0, 0.05, lighting=0.1)
    assert not detector.wants_sensors()
