"""Door episodes in the pybullet world: the planner with modules working from ray casts."""

import pytest

from sensorplan.sim.door import UNCERTAINTY, run_door


def test_a_closed_door_in_front_of_a_well_placed_robot_is_pinged_shut():
    e = run_door(5, UNCERTAINTY["small"], world="sim", seed=11)
    assert e.result.actions == ["pinger"] and e.result.actuator_action == "abort"
    assert e.exit == "aborted" and e.world == "sim"


def test_an_open_door_at_medium_uncertainty_is_looked_at_by_the_beta_estimator_first():
    e = run_door(90, UNCERTAINTY["medium"], world="sim", seed=12)
    assert e.result.actions[0] == "beta_est"


def test_at_large_uncertainty_the_finder_runs_first_and_its_fix_lowers_the_uncertainty():
    e = run_door(45, UNCERTAINTY["large"], world="sim", seed=14)
    assert e.result.actions[0] == "finder"
    finder_cycle = next(c for c in e.result.cycles if "finder" in c.granted)
    report = finder_cycle.reports[0]
    assert report.report == "pos_ok"
    assert report.changes["uncertainty"] < 0.1
    later = e.result.cycles[e.result.cycles.index(finder_cycle) + 1]
    assert later.state["uncertainty"] < 0.1


@pytest.mark.parametrize("seed", [3, 4])
def test_the_same_seed_gives_the_same_sim_run(seed):
    a = run_door(45, UNCERTAINTY["small"], world="sim", seed=seed).to_json()
    b = run_door(45, UNCERTAINTY["small"], world="sim", seed=seed).to_json()
    assert a == b


@pytest.mark.slow
@pytest.mark.parametrize("seed", [11, 100, 1000, 5000])  # 10 runs per row: the seed sets do not overlap
def test_table_7_2_in_the_pybullet_world_follows_the_paper(seed):
    """The acceptance run: the most frequent sequence is the paper's in at least 8 of
    the 9 rows, and the right actuator action is taken in at least 85 of 90 runs."""
    from sensorplan.sim.door import table72

    rows = table72("sim", runs=10, seed=seed)
    assert sum(r.match for r in rows) >= 8
    assert sum(r.right_action_runs for r in rows) >= 85
    assert all(r.runs == 10 for r in rows)
