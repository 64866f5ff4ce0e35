"""The model world's rules, as appendices B-D measured them."""

import pytest

from sensorplan.sim.model_world import (DoorGeometry, ModelBetaEstimator, ModelFinder, ModelPinger, ModelRobot,
                                        ModelWorld)


@pytest.mark.parametrize("beta, shut", [(0, True), (10, True), (15, True), (15.1, False), (45, False), (90, False)])
def test_pinger_detects_a_closed_door_iff_beta_is_at_most_15_degrees(beta, shut):
    world = ModelWorld(beta=beta, uncertainty=0.05)
    report, _ = ModelPinger(ModelRobot(world)).work()
    assert report == ("shut" if shut else "up")
    assert world.pinged


def test_pinger_asks_only_when_its_beam_clears_the_dilated_posts_and_once_per_door():
    g = DoorGeometry()
    assert g.beam_clears(0.05) and g.beam_clears(0.10)
    assert not g.beam_clears(0.11) and not g.beam_clears(0.18)
    world = ModelWorld(beta=90, uncertainty=0.05)
    pinger = ModelPinger(ModelRobot(world))
    assert pinger.wants_sensors()
    pinger.work()
    assert not pinger.wants_sensors()
    assert not ModelPinger(ModelRobot(ModelWorld(beta=90, uncertainty=0.18))).wants_sensors()


@pytest.mark.parametrize("beta", [0, 30, 45, 57, 63, 75, 90])
def test_beta_estimator_reads_beta_within_2_degrees_under_30_cm_of_error(beta):
    for seed in range(20):
        report, _ = ModelBetaEstimator(ModelRobot(ModelWorld(beta=beta, uncertainty=0.29, seed=seed))).work()
        assert report == ("shut" if beta < 60 else "up")


def test_beta_estimator_readings_near_60_degrees_fall_either_side():
    reports = {ModelBetaEstimator(ModelRobot(ModelWorld(beta=60, uncertainty=0.1, seed=s))).work()[0] for s in range(40)}
    assert reports == {"shut", "up"}


@pytest.mark.parametrize("beta", [45, 90])
def test_beta_estimator_sees_the_wall_from_30_cm_of_error(beta):
    for seed in range(10):
        report, _ = ModelBetaEstimator(ModelRobot(ModelWorld(beta=beta, uncertainty=0.30, seed=seed))).work()
        assert report == "shut"


def test_finder_fixes_the_position_under_50_cm_and_fails_beyond():
    for u in (0.05, 0.18, 0.40, 0.49):
        world = ModelWorld(beta=90, uncertainty=u)
        report, changes = ModelFinder(ModelRobot(world)).work()
        assert report == "pos_ok" and changes == {"uncertainty": 0.05}
        world.apply(changes)
        assert world.uncertainty == 0.05 and world.true_error <= 0.10
    report, changes = ModelFinder(ModelRobot(ModelWorld(beta=90, uncertainty=0.55))).work()
    assert report == "pos_bad" and changes == {}


def test_a_door_is_closed_for_the_robot_below_60_degrees():
    assert ModelWorld(beta=59.9, uncertainty=0.1).door_closed()
    assert not ModelWorld(beta=60, uncertainty=0.1).door_closed()
