"""Calibration in the pybullet world: tables by pgmpy's estimator, written as descriptions."""

import json

from sensorplan.cli.main import main
from sensorplan.descriptions.code import library_root
from sensorplan.descriptions.compile import State, compile_task
from sensorplan.descriptions.loader import library_files, load
from sensorplan.descriptions.model import Request
from sensorplan.sim.calibrate import calibrate


def test_pinger_calibration_never_says_shut_for_an_open_door():
    cal = calibrate("pinger", runs=30, seed=3)
    rows = {(r.bin, r.state): r for r in cal.rows()}
    door_open = rows[(0, "door_open")]
    assert door_open.runs > 0 and door_open.seen == 0.0          # D.3: an open door is never pinged shut
    assert door_open.learned == 0.5 / (door_open.runs + 1)        # learned, a report never seen is smoothed
    closed = rows[(0, "door_closed")]
    assert 0.0 < closed.seen < 1.0 and closed.learned == closed.seen  # only the nearly square doors answer
    assert closed.interval[0] < closed.seen < closed.interval[1]


def test_calibration_is_learn_on_the_runs_it_makes_itself():
    from sensorplan.descriptions import load_library
    from sensorplan.learning.learner import learn
    from sensorplan.sim.calibrate import SPECS, calibration_bins, runs_of

    cal = calibrate("finder", runs=8, seed=4)
    samples = [(x, z, u) for x, z, u in cal.runs]
    again = learn(load_library("door"), "door_traverser", runs_of(SPECS["finder"], samples), "mle",
                  bins=[calibration_bins(SPECS["finder"])], models=["finder_sonars"])
    assert (again.models[0].estimate.table == cal.model.estimate.table).all()
    assert cal.model.reports == len(samples) == sum(r.runs for r in cal.rows())


def test_calibrated_beta_estimator_is_reliable_close_and_a_description_the_planner_uses(tmp_path, capsys):
    out = tmp_path / "modules.desc"
    assert main(["calibrate", "beta_est", "--runs", "30", "--seed", "5", "-o", str(out), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    near = {r["state"]: r for r in doc["rows"] if r["bin"] == "<= 0.2 m"}
    assert near["door_closed"]["p"] > 0.8 and near["door_open"]["p"] < 0.3
    low, high = near["door_closed"]["ci_95"]  # a uniform prior's interval: below 1 even when every run said shut
    assert 0.8 < low < near["door_closed"]["p"] and high > 0.95
    # The written file is the door library's modules.desc with the learned table: it stands in for it.
    door = library_root() / "door"
    assert main(["check", "--trust", str(door / "door_traverser.desc"), str(door / "sensors.desc"), str(out)]) == 0
    capsys.readouterr()
    d = load([door / "door_traverser.desc", door / "sensors.desc", out], trust=True)
    c = compile_task(d, "door_traverser", State({"uncertainty": 0.1, "heading_uncertainty": 2.0}),
                     [Request("beta_est_linestriper", {"vehicle": 8, "sonars": 8, "linestriper": 8})])
    assert c.problem.sensing[0].likelihood[0, 1] == near["door_closed"]["learned"]  # P(shut | door_closed)
    # The other models are the shipped ones, as written.
    shipped = compile_task(load([door / f for f in ("door_traverser.desc", "sensors.desc", "modules.desc")]),
                           "door_traverser", State({"uncertainty": 0.1, "heading_uncertainty": 2.0}),
                           [Request("pinger_sonars", {"sonars": 1})])
    ours = compile_task(d, "door_traverser", State({"uncertainty": 0.1, "heading_uncertainty": 2.0}),
                        [Request("pinger_sonars", {"sonars": 1})])
    assert (shipped.problem.sensing[0].likelihood == ours.problem.sensing[0].likelihood).all()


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


def test_a_bag_module_is_calibrated_as_the_papers_are_and_written_into_the_bags_file(tmp_path, capsys):
    out = tmp_path / "bag_modules.desc"
    assert main(["calibrate", "lidar", "--runs", "12", "--seed", "2", "-o", str(out), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["model"] == "lidar_scanner" and [r["bin"] for r in doc["rows"]][::2] == ["<= 0.2 m", "<= 0.45 m",
                                                                                       "<= 0.8 m"]
    near = {r["state"]: r for r in doc["rows"] if r["bin"] == "<= 0.2 m"}
    assert near["door_closed"]["p"] == 1.0 and near["door_open"]["p"] <= 0.2  # the scan finds the posts itself
    # The file is the bag's bag_modules.desc with the scanner's table learned; it needs no --trust.
    bag = library_root() / "door_bag"
    files = [p for p in library_files("door_bag") if p.name != "bag_modules.desc"] + [out]
    assert main(["check", "--trust", *map(str, files)]) == 0
    assert "# learned by sensorplan learn --method mle" in out.read_text()
    capsys.readouterr()
    d = load(files, trust=True)
    c = compile_task(d, "door_bag", State({"uncertainty": 0.1, "heading_uncertainty": 2.0}),
                     [Request("lidar_scanner", {"lidar": 1, "sonars": 1})])
    assert c.problem.sensing[0].likelihood[0, 1] == near["door_closed"]["learned"]  # P(shut | door_closed)
    assert (bag / "bag_modules.desc").read_text().count("mmodel") == out.read_text().count("mmodel") == 3
