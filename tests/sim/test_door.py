"""The door scenario: Table 7.2 reproduced, and its neighbours behaving alike."""

import pytest

from sensorplan.sim.door import TABLE_72, UNCERTAINTY, module_requests, parse_uncertainty, run_door, table72
from sensorplan.planner.sweeps import frange, sweep
from sensorplan.descriptions.compile import State
from sensorplan.descriptions.loader import load_library


def test_all_nine_rows_of_table_7_2_are_reproduced_in_the_model_world():
    rows = table72("model", runs=1)
    for row, (kind, beta, level, actions, action) in zip(rows, TABLE_72):
        assert row.most_frequent == (actions, action), f"type {kind}: beta {beta}, {level}"
        assert row.match


@pytest.mark.parametrize("level", list(UNCERTAINTY))
@pytest.mark.parametrize("beta, neighbour", [(10, 5), (30, 45), (75, 90)])
def test_door_angles_the_paper_did_not_run_behave_as_their_neighbours(beta, neighbour, level):
    a, b = run_door(beta, UNCERTAINTY[level]), run_door(neighbour, UNCERTAINTY[level])
    assert a.result.actions == b.result.actions
    assert a.result.actuator_action == b.result.actuator_action


def test_the_same_seed_gives_the_same_run_and_the_episode_goes_through_the_task_machine():
    a, b = run_door(90, 0.18, seed=3), run_door(90, 0.18, seed=3)
    assert a.to_json() == b.to_json()
    assert [s for s, _ in a.tec_path] == ["go-to-door", "traverse-door"] and a.exit == "room-B"
    assert run_door(5, 0.05).exit == "aborted"


def test_row_6_ends_with_the_cheap_pinger_after_the_finder():
    e = run_door(90, UNCERTAINTY["medium"])
    assert e.result.actions == ["beta_est", "finder", "pinger"]
    # The finder changed the state it reports on: the uncertainty fell to 5 cm.
    finder_cycle = next(c for c in e.result.cycles if "finder" in c.granted)
    assert finder_cycle.reports[0].changes == {"uncertainty": 0.05}
    assert e.result.sensing_time == pytest.approx(8 + 100 + 0.5 + 3 * 0.3 + 1.0, abs=0.5)


def test_finder_ratio_has_the_shape_of_fig_4_6():
    points = sweep(load_library("door"), "door_traverser", "uncertainty", frange(0, 0.8, 0.01), module_requests,
                   State({"heading_uncertainty": 2.0}))
    delta = points[0].delta
    finder = {round(p.value, 2): p.ratios["finder"] for p in points}
    assert all(r < delta for u, r in finder.items() if u <= 0.06)          # under e_max: below Delta
    assert all(r > delta for u, r in finder.items() if 0.08 <= u <= 0.44)  # its range: above
    assert all(r < delta for u, r in finder.items() if u >= 0.46)          # beyond its range: below


@pytest.mark.parametrize("text, metres", [("small", 0.05), ("medium", 0.18), ("large", 0.40), ("0.3", 0.3)])
def test_uncertainty_levels_are_documented_metres(text, metres):
    assert parse_uncertainty(text) == metres


@pytest.mark.parametrize("text", ["huge", "-1", "nan"])
def test_bad_uncertainty_is_refused(text):
    with pytest.raises(ValueError):
        parse_uncertainty(text)
