"""The hand rules of ch. 8's rule-based planner: their order, and time counted as the planner's is."""

import pytest

from sensorplan.descriptions.loader import load_library
from sensorplan.sim.asking import LATENCY
from sensorplan.sim.bag.rules import RulePlanner
from sensorplan.sim.facts import MODULES
from sensorplan.sim.study.design import EpisodeSpec, run_episode

DURATION = {m.name: m.duration for m in MODULES}


@pytest.mark.parametrize("beta, uncertainty, first", [(5.0, 0.05, "pinger"), (90.0, 0.40, "finder"),
                                                       (45.0, 0.18, "beta_est"), (90.0, 0.05, "pinger")])
def test_each_module_the_rules_use_costs_its_time_and_the_latency_of_its_answer(beta, uncertainty, first):
    door = load_library("door")
    for seed in range(3):
        row = run_episode(EpisodeSpec(beta, uncertainty, seed), "model", door, planner=RulePlanner)
        used = row["actions"].split(",")
        assert used[0] == first and set(used) <= set(DURATION)
        assert row["sensing_time"] == pytest.approx(sum(LATENCY + DURATION[m] for m in used))


def test_the_rules_pay_what_the_planner_pays_to_use_a_module_and_not_its_waits_for_requests():
    """Close to an open door both ping once: each pays the pinger's time and its answer's latency; the planner
    also waits on its bus for the modules' requests (sec. 5's T), which the rules do not ask for."""
    door = load_library("door")
    ruled = run_episode(EpisodeSpec(5.0, 0.05, 0), "model", door, planner=RulePlanner)
    planned = run_episode(EpisodeSpec(5.0, 0.05, 0), "model", door)
    assert ruled["actions"] == planned["actions"] == "pinger"
    assert ruled["sensing_time"] == pytest.approx(LATENCY + DURATION["pinger"])
    assert planned["sensing_time"] > ruled["sensing_time"]
