"""door, table72 and sweep from the command line."""

import json

import pytest

from sensorplan.cli.main import main


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_door_json_has_the_documented_fields(capsys):
    code, out, _ = run(capsys, "door", "--beta", "90", "--uncertainty", "medium", "--json")
    assert code == 0
    doc = json.loads(out)
    assert {"beta", "uncertainty", "world", "cycles", "actions", "actuator_action", "sensing_time"} <= set(doc)
    assert doc["actions"] == ["beta_est", "finder", "pinger"] and doc["actuator_action"] == "go"
    assert doc["uncertainty"] == 0.18 and doc["world"] == "model"
    first = doc["cycles"][0]
    assert {r["module"] for r in first["requests"]} == {"finder", "beta_est"}
    assert all("ratio" in r and "granted" in r for r in first["requests"])


def test_door_account_shows_requests_ratios_grants_reports_and_beliefs(capsys):
    code, out, _ = run(capsys, "door", "--beta", "5", "--uncertainty", "small")
    assert code == 0
    assert "cycle 1" in out and "pinger_sonars" in out and "-> pinger reports shut" in out
    assert "P(door_open)=0" in out
    assert out.rstrip().endswith("ended in aborted")


def test_door_is_run_of_the_door_task_and_scored_as_run_scores(capsys):
    code, out, _ = run(capsys, "door", "--beta", "45", "--uncertainty", "large", "--json")
    doc = json.loads(out)
    assert code == 0 and doc["task"] == "door_traverser" and doc["seed"] == 0
    assert doc["truth"]["door"] == "door_closed"  # 45 degrees is below the 60 of an open door
    assert doc["truth"]["pos"] == ("pos_cor" if doc["final_error"] < 0.10 else "pos_wrong")
    assert doc["actuator_action"] == "abort" and doc["clairvoyant_action"] == "abort" and doc["right"]
    assert doc["utility"] == doc["clairvoyant_utility"] == -5.0  # A.2: U(abort, door_closed) + U(abort, pos_cor)
    assert doc["sensing_cost"] == pytest.approx(sum(r["cost"] for c in doc["cycles"] for r in c["requests"]
                                                    if r["granted"] and not r.get("running")))
    assert doc["tec"] == [{"state": "go-to-door", "event": "at-door"}, {"state": "traverse-door", "event": "abort"},
                          {"state": "aborted"}]
    code, text, _ = run(capsys, "door", "--beta", "45", "--uncertainty", "large")
    assert "truth: door=door_closed, pos=" in text and "clairvoyant: abort, U = -5" in text
    assert "go-to-door: 3 m driven, uncertainty now 0.4 m" in text


def test_door_takes_module_plug_ins_and_semantics_as_run_does(capsys, tmp_path):
    base = ["door", "--beta", "90", "--uncertainty", "medium", "--json"]
    plain = json.loads(run(capsys, *base)[1])
    same = json.loads(run(capsys, *base, "--module", "pinger", "--module", "finder=finder")[1])
    assert same == plain  # the shipped plug-ins are the door world's own modules
    joint = json.loads(run(capsys, *base, "--semantics", "joint")[1])
    assert joint["cycles"][0]["requests"][0]["evsi"] != plain["cycles"][0]["requests"][0]["evsi"]
    code, _, err = run(capsys, *base, "--module", "pingr")
    assert code == 2 and "no module 'pingr'" in err and "pinger" in err
    bad = tmp_path / "bad.py"
    bad.write_text("def broken(context):\n    raise OSError('no sonar ring')\nMODULES = {'broken': broken}\n")
    code, out, err = run(capsys, *base, "--plugin", str(bad), "--module", "pinger=broken")
    assert code == 2 and out == "" and "module plug-in 'broken'" in err and "OSError: no sonar ring" in err
    assert "Traceback" not in err


def test_door_log_is_json_lines(capsys, tmp_path):
    log = tmp_path / "run.jsonl"
    assert run(capsys, "door", "--beta", "45", "--uncertainty", "large", "--log", str(log))[0] == 0
    events = [json.loads(line)["event"] for line in log.read_text().splitlines()]
    assert events[0] == "tec_task" and "actuator_action" in events and events[-2:] == ["tec_done", "outcome"]


def test_door_accepts_metres(capsys):
    code, out, _ = run(capsys, "door", "--beta", "90", "--uncertainty", "0.3", "--json")
    assert code == 0 and json.loads(out)["actions"][0] == "finder"


@pytest.mark.parametrize("argv, message", [
    (["door", "--beta", "90", "--uncertainty", "huge"], "expected small, medium, large or metres"),
    (["door", "--beta", "400", "--uncertainty", "small"], "between 0 and 180"),
    (["door", "--beta", "90", "--uncertainty", "small", "--world", "mars"], "invalid choice"),
    (["door", "--uncertainty", "small"], "required: --beta"),
    (["table72", "--runs", "0"], "at least 1"),
    (["sweep", "--task", "door_traverser", "--var", "uncertainty", "--range", "0:1"], "START:STOP:STEP"),
    (["sweep", "--task", "door_traverser", "--var", "uncertainty", "--range", "1:0:0.1"], "STEP > 0"),
    (["sweep", "--task", "door_traverser", "--var", "uncertainty", "--range", "0:1:0.5", "--plot", "x.svg"],
     "ending in .png"),
    (["sweep", "--task", "door_traverser", "--var", "beta", "--range", "0:1:0.5"], "give the requests"),
])
def test_bad_door_command_lines_exit_2(capsys, argv, message):
    code, out, err = run(capsys, *argv)
    assert code == 2 and message in err and "Traceback" not in err


def test_table72_json_matches_every_row(capsys):
    code, out, _ = run(capsys, "table72", "--json")
    assert code == 0
    doc = json.loads(out)
    assert doc["world"] == "model" and len(doc["rows"]) == 9 and doc["matches"] == 9
    row6 = doc["rows"][5]
    assert row6["paper"] == {"actions": ["beta_est", "finder", "pinger"], "actuator_action": "go"}
    assert row6["sequences"] == {"beta_est,finder,pinger": 1} and row6["actuator_actions"] == {"go": 1}


def test_table72_gives_the_fractions_of_runs_with_the_papers_sequence_and_the_right_action(capsys):
    code, out, _ = run(capsys, "table72", "--runs", "3", "--json")
    rows = json.loads(out)["rows"]
    assert [r["right_action"] for r in rows] == ["abort", "abort", "go"] * 3   # go iff beta >= 60
    assert all(r["paper_sequence_fraction"] == 1.0 and r["right_action_fraction"] == 1.0 for r in rows)
    assert json.loads(out)["right_actions"] == 27
    code, out, _ = run(capsys, "table72", "--runs", "3")
    header, *_ = out.splitlines()
    assert "paper's sequence" in header and "right action" in header
    assert out.count("3/3") >= 27 and "the right actuator action (go if and only if beta >= 60) in 27" in out


def test_table72_with_runs_counts_sequences(capsys):
    code, out, _ = run(capsys, "table72", "--runs", "3", "--seed", "11")
    assert code == 0 and "(3/3)" in out and "9 of 9 rows match" in out


def test_sweep_json_and_plot(capsys, tmp_path):
    png = tmp_path / "f.png"
    code, out, _ = run(capsys, "sweep", "--task", "door_traverser", "--var", "uncertainty", "--range", "0:0.8:0.01",
                       "--plot", str(png), "--json")
    assert code == 0
    doc = json.loads(out)
    assert doc["task"] == "door_traverser" and doc["var"] == "uncertainty" and doc["delta"] == 0.05
    assert len(doc["points"]) == 81
    at = {round(p["value"], 2): p["ratios"] for p in doc["points"]}
    assert "pinger" in at[0.05] and "pinger" not in at[0.3]  # the pinger asks only when its beam clears
    assert at[0.05]["finder"] < 0.05 < at[0.3]["finder"] and at[0.6]["finder"] < 0.05
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_sweep_with_requests_on_another_task(capsys):
    from sensorplan.descriptions.loader import library_files

    lottery = [str(p) for p in library_files("lottery")]
    code, out, _ = run(capsys, "sweep", *lottery, "--task", "lottery", "--var", "mood_good", "--range", "0.5:0.7:0.1",
                       "--request", "loose:phone=2", "--json")
    assert code == 0
    ratios = [p["ratios"]["loose"] for p in json.loads(out)["points"]]

    def loose_evsi(good: float) -> float:  # table 2.1 by hand: happy/angry given good/bad
        joint = {("happy", "good"): 0.8 * good, ("happy", "bad"): 0.1 * (1 - good),
                 ("angry", "good"): 0.2 * good, ("angry", "bad"): 0.9 * (1 - good)}
        informed = sum(max(50.0 * (joint[x, "good"] + joint[x, "bad"]), 106.0 * joint[x, "good"] - 90.0 * joint[x, "bad"])
                       for x in ("happy", "angry"))
        return informed - max(50.0, 106.0 * good - 90.0 * (1 - good))

    assert ratios == pytest.approx([loose_evsi(g) / 2 for g in (0.5, 0.6, 0.7)])
    assert ratios[-1] == pytest.approx(27.16 / 2)
    # stime is given by each request: sweeping it would draw a flat, meaningless line.
    code, _, err = run(capsys, "sweep", *lottery, "--task", "lottery", "--var", "stime", "--range", "1:3:1",
                       "--request", "loose:phone=2")
    assert code == 2 and "--var 'stime': the task reads no such state variable" in err


def test_door_and_table72_run_in_the_pybullet_world(capsys):
    code, out, _ = run(capsys, "door", "--beta", "5", "--uncertainty", "small", "--world", "sim", "--seed", "11",
                       "--json")
    assert code == 0
    doc = json.loads(out)
    assert doc["world"] == "sim" and doc["actions"] == ["pinger"] and doc["actuator_action"] == "abort"
    code, out, _ = run(capsys, "table72", "--world", "sim", "--runs", "2", "--seed", "11", "--json")
    assert code == 0
    doc = json.loads(out)
    assert doc["world"] == "sim" and len(doc["rows"]) == 9
    assert all(sum(r["sequences"].values()) == 2 and sum(r["actuator_actions"].values()) == 2 for r in doc["rows"])


def test_door_draws_the_pybullet_scene_and_the_camera_view(capsys, tmp_path):
    snap, cam = tmp_path / "scene.png", tmp_path / "camera.png"
    code, _, _ = run(capsys, "door", "--beta", "45", "--uncertainty", "small", "--world", "sim",
                     "--snapshot", str(snap), "--camera", str(cam))
    assert code == 0
    for path in (snap, cam):
        assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    code, _, err = run(capsys, "door", "--beta", "45", "--uncertainty", "small", "--snapshot", str(snap))
    assert code == 2 and "add --world sim" in err


@pytest.mark.parametrize("files, task, var, span, requests", [
    ([], "door_traverser", "uncertainty", "0:0.8:0.01", []),
    (None, "lottery", "mood_good", "0:1:0.01", ["--request", "loose:phone=1"]),
])
def test_sweep_prints_round_off_as_zero(capsys, files, task, var, span, requests):
    from sensorplan.descriptions.loader import library_files

    files = [str(p) for p in library_files("lottery")] if files is None else files
    code, out, _ = run(capsys, "sweep", *files, "--task", task, "--var", var, "--range", span, *requests, "--json")
    assert code == 0
    ratios = [r for point in json.loads(out)["points"] for r in point["ratios"].values()]
    assert ratios and all(r == 0.0 or abs(r) > 1e-9 for r in ratios)
    assert 0.0 in ratios  # the worthless points are there, and exactly 0
    _, text, _ = run(capsys, "sweep", *files, "--task", task, "--var", var, "--range", span, *requests)
    assert "e-" not in text
