"""The pybullet scene: the door's geometry, motion with odometry, truth kept from belief."""

import math

import numpy as np
import pybullet as pb
import pytest

from sensorplan.sim.world import SetPoint, World


@pytest.mark.parametrize("beta", [0, 30, 60, 90])
def test_the_door_swings_on_its_hinge_to_beta(beta):
    with World(beta=beta) as w:
        # A ray straight up the middle of the doorway meets the door (or passes it when open).
        hit = pb.rayTest([0.0, -1.0, 1.0], [0.0, 3.0, 1.0], physicsClientId=w.client)[0]
        hinge_y = w.doorway.post_depth / 2 - w.doorway.door_thickness / 2
        if beta < 90:
            assert hit[0] == w.door
            expected = hinge_y + (w.doorway.width / 2) * math.tan(math.radians(beta)) - w.doorway.door_thickness / 2
            assert hit[3][1] == pytest.approx(expected, abs=0.03)
        else:
            assert hit[0] != w.door


def test_driving_grows_the_belief_covariance_and_the_truth_drifts_from_it():
    with World(beta=45, start=(0.5, -2.5, math.pi / 2), seed=3) as w:
        before = w.belief.uncertainty
        reached = w.follow([SetPoint(0.5, -1.5, math.pi / 2), SetPoint(-0.5, -1.5, math.pi), SetPoint(0.5, -2.0, 0)])
        assert reached == 3
        assert w.belief.uncertainty > before
        assert np.allclose(w.belief.mean[:2], [0.5, -2.0], atol=1e-9)   # the belief follows the commands
        assert not np.allclose(w.pose[:2], w.belief.mean[:2], atol=1e-4)  # the truth does not


def test_the_true_start_is_drawn_from_the_start_covariance_and_the_belief_is_its_mean():
    cov = np.diag([0.04, 0.04, 0.001])
    errors = []
    for seed in range(40):
        with World(beta=0, start=(0.0, -2.0, math.pi / 2), start_cov=cov, seed=seed) as w:
            assert np.array_equal(w.belief.mean, [0.0, -2.0, math.pi / 2])
            errors.append(w.pose[:2] - w.belief.mean[:2])
    assert np.std(np.array(errors)[:, 0]) == pytest.approx(0.2, rel=0.35)


def test_the_path_check_stops_the_robot_at_the_wall():
    with World(beta=0, start=(1.5, -1.5, math.pi / 2)) as w:
        covered = w.drive(3.0)
        assert 0.5 < covered < 1.5
        assert w.pose[1] + w.robot.length / 2 < 0.0  # its front is still in room A
        assert not w.collides(w.pose)


def test_the_world_is_headless_and_every_world_has_its_own_client():
    with World(beta=10) as a, World(beta=80) as b:
        assert a.client != b.client
        assert pb.getConnectionInfo(a.client)["connectionMethod"] == pb.DIRECT


def test_the_world_reports_its_heading_uncertainty_in_degrees_as_two_standard_deviations():
    import math as _math

    from sensorplan.sim.world import HEADING_SIGMA, UNCERTAINTY_SIGMAS, World

    with World.at_door(90.0, 0.18, seed=0) as w:
        state = w.variables()
        assert state["heading_uncertainty"] == pytest.approx(_math.degrees(UNCERTAINTY_SIGMAS * HEADING_SIGMA))
        assert state["uncertainty"] == pytest.approx(0.18)
        w.turn_to(0.0)                       # turning grows the heading's uncertainty
        assert w.variables()["heading_uncertainty"] > state["heading_uncertainty"]


@pytest.mark.slow
def test_every_uncertainty_in_the_sim_is_two_standard_deviations_the_finders_reported_change_too():
    import asyncio

    from sensorplan.planner.log import EventLog
    from sensorplan.sim.door import door_episode
    from sensorplan.sim.world import reported_uncertainty

    log = EventLog()
    episode = asyncio.run(door_episode(90.0, 0.40, "sim", 11, log))
    fixes = [r for r in log.of("report") if r["module"] == "finder" and "uncertainty" in r["changes"]]
    assert fixes, "the finder fixed no position on this seed"
    after = [e for e in log.of("evaluation") if e["t"] >= fixes[0]["t"]]
    # What the finder says the uncertainty is now is what the world then gives the planner.
    assert fixes[0]["changes"]["uncertainty"] == pytest.approx(after[0]["state"]["uncertainty"], abs=1e-9)
    assert fixes[0]["changes"]["uncertainty"] == pytest.approx(reported_uncertainty(0.04))
    assert episode.result.actuator_action == "go"
