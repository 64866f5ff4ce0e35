"""The corridor study: corridors over seeds, each door scored by itself and summed up by the uncertainty on
arrival."""

import json
import math

import pytest

from support.cli import run_cli as run
from sensorplan.descriptions.loader import load_library
from sensorplan.sim.study.corridor_study import CorridorStudy, bands, door_rows


@pytest.mark.slow
def test_a_corridor_row_scores_each_door_against_its_own_state():
    study = CorridorStudy(doors=3, runs=2, seed=11)
    rows = study.rows(list(study.episodes()), load_library("door_bag"), "auto")
    assert [r["seed"] for r in rows] == [11, 12] and all(r["doors"] == 3 for r in rows)
    for row in rows:
        detail = json.loads(row["detail"])
        assert row["right"] == sum(d["right"] for d in detail)
        assert row["sensing_time"] == pytest.approx(sum(d["sensing_time"] for d in detail))
        for d in detail:
            assert d["right"] == (d["actuator_action"] == ("abort" if d["door"] == "door_closed" else "go"))
    # the rules, on the paper's three modules only
    ruled = CorridorStudy(doors=3, runs=2, seed=11, modules=("finder", "beta_est", "pinger"), rules=True)
    for d in door_rows(ruled.rows(list(ruled.episodes()), load_library("door_bag"), "auto")):
        assert set(d["actions"].split(",")) - {""} <= {"finder", "beta_est", "pinger"}


def test_the_bands_count_every_door_once_and_all_of_them_last():
    detail = [{"uncertainty": u, "door": "door_open", "actions": a, "actuator_action": "go", "right": r,
               "sensing_time": t} for u, a, r, t in ((0.05, ["camera", "lidar"], True, 1.5),
                                                     (0.15, ["lidar"], False, 1.0), (0.5, [], True, 0.0),
                                                     (0.1, ["camera"], True, 0.5))]
    rows = [{"seed": 1, "doors": 4, "right": 3, "sensing_time": 3.0, "wall_time": 0.0, "detail": json.dumps(detail)}]
    found = bands(rows)
    assert [b.label() for b in found] == ["<= 0.1 m", "0.1-0.2 m", "0.2-0.4 m", "> 0.4 m", "all"]
    assert [b.cell.episodes for b in found] == [2, 1, 0, 1, 4] and [b.cell.right for b in found] == [2, 0, 0, 1, 3]
    assert found[0].cell.first == "camera" and found[0].cell.chosen == {"camera": 1.0, "lidar": 0.5}
    assert found[-1].cell.sensing_time == pytest.approx(0.75) and math.isnan(found[2].cell.sensing_time)
    assert found[2].to_json()["right_rate"] is None and found[0].to_json()["uncertainty_up_to"] == 0.1


@pytest.mark.slow
def test_the_corridor_study_compares_the_planners_door_by_door(capsys, tmp_path):
    code, out, err = run(capsys, "study", "--world", "corridor", "--doors", "2", "--runs", "2", "--seed", "5",
                         "--planners", "paper,bag", "--workers", "1", "-o", str(tmp_path / "c"), "--json")
    assert code == 0, err
    doc = json.loads(out)
    assert doc["doors"] == 2 and doc["corridors"] == 2
    assert [p["planner"] for p in doc["planners"]] == ["paper", "bag"]
    assert all(p["doors"] == 4 and sum(b["doors"] for b in p["bands"]) == 4 for p in doc["planners"])
    assert doc["comparison"] is not None and (tmp_path / "c" / "bag").is_dir()


@pytest.mark.parametrize("argv, message", [
    (["--world", "corridor", "--beta", "5"], "--beta: the corridor draws its doors"),
    (["--world", "corridor", "--planners", "fixed"], "the corridor study compares the bag's planners"),
    (["--world", "sim", "--doors", "3", "--beta", "5", "--uncertainty", "small"], "--doors: is the corridor's"),
    (["--world", "corridr", "--beta", "5", "--uncertainty", "small"], "did you mean corridor?"),
])
def test_bad_corridor_study_flags_are_usage_errors(capsys, tmp_path, argv, message):
    code, _, err = run(capsys, "study", *argv, "-o", str(tmp_path / "c"))
    assert code == 2 and message in err, err
