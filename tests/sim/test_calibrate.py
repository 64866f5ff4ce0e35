"""Calibration in the pybullet world: tables by pgmpy's estimator, written as descriptions."""

import json

from sensorplan.cli.main import main
from sensorplan.descriptions.code import library_root
from sensorplan.descriptions.compile import State, compile_task
from sensorplan.descriptions.loader import load
from sensorplan.descriptions.model import Request
from sensorplan.sim.calibrate import calibrate


def test_pinger_calibration_never_says_shut_for_an_open_door():
    cal = calibrate("pinger", runs=30, seed=3)
    rows = {(b, z): (n, p) for b, z, n, p, _ in cal.rows()}
    n_open, p_open = rows[(0, "door_open")]
    assert n_open > 0 and p_open == 0.0          # D.3: an open door is never pinged shut
    assert 0.0 < rows[(0, "door_closed")][1] < 1.0  # only the nearly square doors answer


def test_calibrated_beta_estimator_is_reliable_close_and_a_description_the_planner_uses(tmp_path, capsys):
    out = tmp_path / "beta.desc"
    assert main(["calibrate", "beta_est", "--runs", "30", "--seed", "5", "-o", str(out), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    near = {r["state"]: r["p"] for r in doc["rows"] if r["bin"] == "<= 0.2 m"}
    assert near["door_closed"] > 0.8 and near["door_open"] < 0.3
    # The written model replaces the shipped one beside the task, sensors and other models.
    door = library_root() / "door"
    others = tmp_path / "others.desc"
    others.write_text('%r shut up pos_ok pos_bad\n%%\n' + '''
mmodel "finder_sonars" { reports { pos_ok pos_bad } world_states { pos_cor pos_wrong }
    probs { P( pos_ok | pos_cor ) = "0.85" P( pos_bad | pos_cor ) = "0.15"
            P( pos_ok | pos_wrong ) = "0.1" P( pos_bad | pos_wrong ) = "0.9" } }
mmodel "pinger_sonars" { reports { shut up } world_states { door_closed door_open }
    probs { P( shut | door_closed ) = "0.4" P( up | door_closed ) = "0.6"
            P( shut | door_open ) = "0" P( up | door_open ) = "1" } }
''')
    d = load([door / "door_traverser.desc", door / "sensors.desc", others, out])
    c = compile_task(d, "door_traverser", State({"uncertainty": 0.1, "heading_uncertainty": 2.0}),
                     [Request("beta_est_linestriper", {"vehicle": 8, "sonars": 8, "linestriper": 8})])
    # P(shut | door_closed), rounded to 4 decimals in the file
    assert abs(c.problem.sensing[0].likelihood[0, 1] - near["door_closed"]) < 1e-4


def test_the_command_line_lists_every_calibratable_module():
    from sensorplan.cli.calibrate_command import MODULES
    from sensorplan.sim.calibrate import SPECS

    assert set(MODULES) == set(SPECS)


def test_the_shipped_tables_beside_a_calibration_are_the_papers():
    from sensorplan.sim.calibrate import SPECS, shipped_table

    assert shipped_table(SPECS["pinger"]) == {("door_closed", 0): 0.4, ("door_open", 0): 0.0}          # D.1
    assert shipped_table(SPECS["beta_est"]) == {("door_closed", 0): 0.95, ("door_open", 0): 0.02,      # C.1
                                                ("door_closed", 1): 0.95, ("door_open", 1): 0.95}
    finder = shipped_table(SPECS["finder"])
    assert finder[("pos_cor", 0)] == finder[("pos_cor", 1)] == 0.85                                      # B.1
    assert finder[("pos_wrong", 0)] < 0.05 < 0.9 < finder[("pos_wrong", 1)]                               # fig. B.4's shape


def test_the_pinger_is_also_calibrated_at_the_closed_doors_table_7_2_tried(capsys):
    assert main(["calibrate", "pinger", "--runs", "20", "--seed", "2", "--json"]) == 0
    angles = {a["beta"]: a for a in json.loads(capsys.readouterr().out)["angles"]}
    assert set(angles) == {"5", "45", "tried"}
    assert angles["5"]["p"] > 0.8          # square to the sonars: the door answers (D.3)
    assert angles["45"]["p"] == 0.0        # beyond 15 degrees a closed door is silent
    assert angles["tried"]["samples"] == angles["5"]["samples"] + angles["45"]["samples"]
