"""Sonars and the line striper from ray casts; beta from line-striper pixels (C.2-C.4)."""

import math

import numpy as np
import pytest

from sensorplan.sim.modules.beta_estimator import estimate_beta
from sensorplan.sim.sensors import RAY_BATCH_LIMIT, LineStriper, SonarRing, cast
from sensorplan.sim.world import World
from sensorplan.sim.robot import Robot

#: The beta estimator's set-point of fig. C.3: in front of and to the right of the door,
#: turned so that the stripe falls on the door whatever its angle.
SET_POINT = (0.4, -1.2, math.atan2(0.4 + 1.2, -0.1 - 0.4))


def test_sixteen_sonars_cover_200_degrees_at_the_front():
    angles = np.degrees(SonarRing().angles())
    assert len(angles) == 16 and angles[0] == pytest.approx(-100) and angles[-1] == pytest.approx(100)


def test_a_sonar_facing_the_wall_reads_its_distance():
    with World(beta=0, start=(2.0, -1.2, math.pi / 2), seed=1) as w:
        ranges = SonarRing().scan(w)
        ahead = ranges[7:9].min()  # the two sonars nearest the heading
        # wall face at y = -0.05; sonar on the robot's rim, 0.38 m ahead of its centre
        assert ahead == pytest.approx(1.2 - 0.05 - 0.38, abs=0.05)
        assert ranges.max() <= SonarRing().max_range


def test_ray_batches_beyond_pybullets_limit_are_cut_into_pieces():
    with World(beta=0) as w:
        n = RAY_BATCH_LIMIT + 500
        starts = np.tile([2.0, -1.0, 1.0], (n, 1))
        ends = np.tile([2.0, 1.0, 1.0], (n, 1))
        hit, fraction, _ = cast(w, starts, ends)
        assert len(hit) == n and hit.all() and np.allclose(fraction, fraction[0])


def test_triangulation_recovers_the_lit_points_from_pixels_alone():
    striper = LineStriper()
    gamma = math.radians(12.0)
    z = np.linspace(0.8, 3.0, 9)
    y = np.linspace(-0.4, 0.4, 9)
    x = striper.baseline + z * math.tan(gamma)          # on the light plane (C.2)
    pixels = striper.focal * np.column_stack([x / z, y / z])
    assert np.allclose(striper.triangulate(pixels, 12.0), np.column_stack([x, y, z]), atol=1e-12)


@pytest.mark.parametrize("beta", [0, 15, 30, 45, 60, 75, 90])
def test_beta_is_read_within_2_degrees_from_a_good_position(beta):
    """C.4: from the set-point, beta within +-2 degrees (several noise seeds)."""
    for seed in range(3):
        with World(beta=beta, start=SET_POINT, seed=seed) as w:
            striper = LineStriper()
            estimate = estimate_beta(striper.image(w), striper, w.belief.mean)
            assert estimate == pytest.approx(beta, abs=2.0)


def test_nothing_lit_means_no_estimate():
    striper = LineStriper()
    assert estimate_beta([np.zeros((0, 2))] * 3, striper, np.zeros(3)) is None


PING_POSE = (0.0, -0.7, math.pi / 2)
SMALL = np.diag([0.05 ** 2, 0.05 ** 2, 0.0003])


def test_pinger_asks_only_when_the_expanded_beam_clears_the_dilated_posts():
    from sensorplan.sim.modules.pinger import clear_sonars

    ring = SonarRing()
    for sigma, clear in ((0.0, True), (0.05, True), (0.08, False), (0.18, False)):
        with World(beta=0, start=PING_POSE, start_cov=np.diag([sigma ** 2, sigma ** 2, 0.0003])) as w:
            assert bool(clear_sonars(w.belief, ring, w.doorway, w.robot.length / 2)) is clear


@pytest.mark.parametrize("beta", [0, 5, 10, 15])
def test_pinger_detects_a_closed_door_up_to_15_degrees_from_a_known_pose(beta):
    from sensorplan.sim.modules.pinger import ping

    with World(beta=beta, start=PING_POSE) as w:
        assert ping(Robot(w)) == "shut"


@pytest.mark.parametrize("beta", [25, 30, 45, 60, 75, 90])
def test_pinger_never_takes_an_open_door_or_a_post_for_a_closed_door(beta):
    """D.3, for every true pose within the dilation (two sigma) of the belief."""
    from sensorplan.sim.modules.pinger import ping

    for dx in np.linspace(-0.1, 0.1, 5):
        for dy in (-0.05, 0.0, 0.05):
            with World(beta=beta, start=PING_POSE, start_cov=SMALL) as w:
                w.pose = np.array([dx, PING_POSE[1] + dy, PING_POSE[2]])
                w._place_robot()
                assert ping(Robot(w)) == "up"


@pytest.mark.parametrize("beta", [0, 45, 90])
def test_finder_fixes_the_position_to_under_10_cm_for_start_errors_under_50_cm(beta):
    """B.5, over start errors drawn in every direction within 45 cm."""
    from sensorplan.sim.modules.finder import find_door, fix_position

    rng = np.random.default_rng(beta)
    for _ in range(6):
        angle, size = rng.uniform(0, 2 * math.pi), rng.uniform(0.0, 0.45)
        error = size * np.array([math.cos(angle), math.sin(angle)])
        with World(beta=beta, start=(0.0, -1.2, math.pi / 2), seed=int(rng.integers(1000))) as w:
            w.pose = np.array([error[0], -1.2 + error[1], math.pi / 2])
            w._place_robot()
            report, shift = find_door(Robot(w))
            assert report == "pos_ok"
            fix_position(Robot(w), shift)
            assert np.linalg.norm(w.pose[:2] - w.belief.mean[:2]) < 0.10
            assert w.belief.uncertainty < 0.10


def test_finder_gives_no_useful_fix_beyond_its_range():
    """B.5: beyond 50 cm it fails, or is fooled by other reflectors; it never fixes the position."""
    from sensorplan.sim.modules.finder import find_door, fix_position

    for error in ((0.6, 0.0), (0.0, 0.6), (0.7, 0.1), (-0.65, 0.2)):
        with World(beta=90, start=(0.0, -1.2, math.pi / 2), seed=1) as w:
            w.pose = np.array([error[0], -1.2 + error[1], math.pi / 2])
            w._place_robot()
            report, shift = find_door(Robot(w))
            if report == "pos_ok":
                fix_position(Robot(w), shift)
            assert np.linalg.norm(w.pose[:2] - w.belief.mean[:2]) > 0.09


@pytest.mark.parametrize("beta", [75, 90])
def test_beta_reading_collapses_towards_zero_once_displaced_30_cm_or_more(beta):
    """Fig. C.8: within 10 cm the reading holds; far enough off, the stripe falls on the wall."""
    striper = LineStriper()
    for seed in range(3):
        readings = {}
        for d in (0.0, 0.1, 0.3, 0.4):
            with World(beta=beta, start=SET_POINT, seed=seed) as w:
                w.pose = np.array([SET_POINT[0] + d, SET_POINT[1], w.pose[2]])  # along the door's tangent
                w._place_robot()
                readings[d] = estimate_beta(striper.image(w), striper, w.belief.mean)
        assert readings[0.0] == pytest.approx(beta, abs=2.0)
        assert readings[0.1] == pytest.approx(beta, abs=3.0)
        assert abs(readings[0.4]) < 10.0
        if beta == 90:
            assert abs(readings[0.3]) < 10.0


@pytest.mark.parametrize("heading_error", [-4.0, 3.0, 5.0])
def test_finder_squares_the_heading_up_to_the_wall(heading_error):
    """B.3: the wall's line segment fixes the orientation."""
    from sensorplan.sim.modules.finder import find_door, fix_position

    with World(beta=45, start=(0.0, -0.7, math.pi / 2), seed=3) as w:
        w.pose = np.array([0.1, -0.65, math.pi / 2 + math.radians(heading_error)])
        w._place_robot()
        report, shift = find_door(Robot(w))
        assert report == "pos_ok"
        fix_position(Robot(w), shift)
        assert abs(math.degrees(w.pose[2] - w.belief.mean[2])) < 2.5
        assert np.linalg.norm(w.pose[:2] - w.belief.mean[:2]) < 0.10
