"""--engine on every value command, --report, and networked tasks on the command line."""

import json

import pytest

from sensorplan.cli.main import main
from sensorplan.descriptions.loader import library_files

LOTTERY = [str(p) for p in library_files("lottery")]
NIGHT = [str(p) for p in library_files("night_door")]
NIGHT_REQUESTS = ["--request", "clock_watch:lights=0.2", "--request", "beta_est_linestriper:vehicle=2+linestriper=2",
                  "--request", "pinger_sonars:sonars=0.5"]


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def voi_json(capsys, *argv):
    code, out, err = run(capsys, "voi", *argv, "--json")
    assert code == 0, err
    return json.loads(out)


@pytest.mark.parametrize("semantics", ["paper", "joint"])
def test_voi_gives_the_same_values_with_either_engine_and_says_which_answered(capsys, semantics):
    for files, task, requests in ((LOTTERY, "lottery", ["--request", "loose:phone=1", "--request", "perfect:phone=2"]),
                                  (NIGHT, "night_door", NIGHT_REQUESTS)):
        fast = voi_json(capsys, *files, "--task", task, *requests, "--semantics", semantics, "--engine", "fast")
        slow = voi_json(capsys, *files, "--task", task, *requests, "--semantics", semantics, "--engine", "pgmpy")
        assert (fast["engine"], slow["engine"]) == ("fast", "pgmpy")
        for key in ("evpi", "eu_uninformed"):
            assert fast[key] == pytest.approx(slow[key], abs=1e-9)
        assert [m["evsi"] for m in fast["models"]] == pytest.approx([m["evsi"] for m in slow["models"]], abs=1e-9)
        assert [r["granted"] for r in fast["requests"]] == [r["granted"] for r in slow["requests"]]


def test_auto_is_fast_for_the_papers_structure_and_a_small_network_and_says_why(capsys):
    lottery = voi_json(capsys, *LOTTERY, "--task", "lottery")
    assert lottery["engine"] == "fast" and lottery["engine_reason"] == "the paper's structure: one marginal per variable"
    doc = voi_json(capsys, *NIGHT, "--task", "night_door")
    assert doc["engine"] == "fast"
    assert doc["engine_reason"] == "a network whose dense belief has 8 entries (at most 65536)"
    assert {v["variable"]: v["parents"] for v in doc["variables"]} == {"time": [], "door": ["time"], "pos": []}
    assert {m["model"]: m["variable"] for m in doc["models"]}["beta_est_linestriper"] == "door, pos"
    code, out, _ = run(capsys, "voi", *NIGHT, "--task", "night_door")
    assert code == 0 and "engine fast" in out.splitlines()[0] and "door (depends on time)" in out
    assert out.splitlines()[1] == "auto chose fast: a network whose dense belief has 8 entries (at most 65536)"


def test_a_report_taken_in_moves_the_beliefs_and_is_listed(capsys):
    doc = voi_json(capsys, *NIGHT, "--task", "night_door", "--report", "clock_watch=night_seen")
    assert doc["reports"] == ["clock_watch: night_seen"]
    door = next(v for v in doc["variables"] if v["variable"] == "door")
    assert door["prior"][0] == pytest.approx(0.248973, abs=1e-6)
    lottery = voi_json(capsys, *LOTTERY, "--task", "lottery", "--report", "loose=happy")
    assert lottery["variables"][0]["prior"][0] == pytest.approx(0.56 / 0.59)


@pytest.mark.parametrize("argv, message", [
    (["--report", "clock_watch"], "--report 'clock_watch': expected MODEL=REPORT"),
    (["--report", "clock_wach=night_seen"], "--report: 'clock_wach' is not a model of task 'night_door'; did you "
                                            "mean clock_watch?"),
    (["--report", "clock_watch=night_sen"], "--report: clock_watch: 'night_sen' is not one of its reports; did you "
                                            "mean night_seen?"),
    (["--engine", "numpy"], "argument --engine: invalid choice: 'numpy'"),
    (["--state", "door_open=0.9"], "--state: door_open: variable 'door' has the parents time"),
])
def test_bad_reports_and_engines_are_usage_errors_naming_the_flag(capsys, argv, message):
    code, out, err = run(capsys, "voi", *NIGHT, "--task", "night_door", *argv)
    assert code == 2 and message in err and "Traceback" not in err and not out


def test_a_report_impossible_after_the_others_is_refused(capsys):
    code, _, err = run(capsys, "voi", *LOTTERY, "--task", "lottery", "--report", "perfect=says_good",
                       "--report", "perfect=says_bad")
    assert code == 2 and "--report: perfect: says_bad is impossible under the beliefs before it" in err
    code, _, err = run(capsys, "voi", *NIGHT, "--task", "night_door", "--state", "is_night=1", "--report",
                       "clock_watch=day_seen", "--report", "pinger_sonars=shut", "--report", "pinger_sonars=up",
                       "--report", "beta_est_linestriper=up")
    assert code == 0, err


def test_tree_draws_a_networks_myopic_tree_with_the_ratios_voi_gives(capsys):
    code, out, err = run(capsys, "tree", *NIGHT, "--task", "night_door", *NIGHT_REQUESTS, "--semantics", "joint")
    assert code == 0, err
    doc = voi_json(capsys, *NIGHT, "--task", "night_door", *NIGHT_REQUESTS, "--semantics", "joint")
    for request in doc["requests"]:
        label = f"{request['model']}:" + "+".join(f"{s}={t:g}" for s, t in request["sensors"].items())
        line = next(line for line in out.splitlines() if f"-{label}  " in line)
        assert f"ratio={request['ratio']:.6g}" in line
    assert "door_open, pos_cor" in out


def test_lookahead_plans_on_a_network(capsys):
    code, out, err = run(capsys, "lookahead", *NIGHT, "--task", "night_door", *NIGHT_REQUESTS, "--json")
    assert code == 0, err
    doc = json.loads(out)
    assert doc["optimal"]["value"] >= doc["myopic"]["value"] - 1e-9 and doc["gap"] >= -1e-9


def test_sensitivity_on_a_network_names_its_conditional_priors_and_says_which_engine(capsys):
    code, out, err = run(capsys, "sensitivity", *NIGHT, "--task", "night_door", "--request", "clock_watch:lights=0.2",
                         "--semantics", "joint", "--engine", "pgmpy", "--json")
    assert code == 0, err
    doc = json.loads(out)
    assert doc["engine"] == "pgmpy" and doc["semantics"] == "joint"
    night = next(p for p in doc["parameters"] if p["name"] == "P(is_night)")
    assert [t["decision"] for t in night["thresholds"]] == ["grant:clock_watch", "act_now", "grant:clock_watch"]
    assert any(p["name"] == "P(door_open | is_night)" for p in doc["parameters"])


def test_door_runs_alike_with_either_engine_and_each_cycle_says_which(capsys):
    docs = {}
    for engine in ("fast", "pgmpy"):
        code, out, err = run(capsys, "door", "--beta", "45", "--uncertainty", "medium", "--engine", engine, "--json")
        assert code == 0, err
        docs[engine] = json.loads(out)
    assert {c["engine"] for c in docs["pgmpy"]["cycles"]} == {"pgmpy"}
    assert docs["fast"]["actions"] == docs["pgmpy"]["actions"]
    assert docs["fast"]["actuator_action"] == docs["pgmpy"]["actuator_action"]
    code, out, _ = run(capsys, "door", "--beta", "45", "--uncertainty", "medium", "--engine", "pgmpy")
    assert code == 0 and "engine pgmpy" in out


def test_table72_and_sweep_say_which_engine_answered(capsys):
    code, out, _ = run(capsys, "table72", "--engine", "pgmpy", "--json")
    doc = json.loads(out)
    assert code == 0 and doc["engine"] == "pgmpy" and doc["matches"] == 9
    code, out, _ = run(capsys, "sweep", *NIGHT, "--task", "night_door", "--var", "is_night", "--range", "0:1:0.25",
                       *NIGHT_REQUESTS, "--semantics", "joint", "--engine", "pgmpy", "--json")
    doc = json.loads(out)
    assert code == 0 and doc["engine"] == "pgmpy"
    clock = [p["ratios"]["clock"] for p in doc["points"]]
    assert clock[0] == pytest.approx(0.0) and clock[-1] == pytest.approx(0.0)  # a sure time is not worth reading
    assert max(clock) > 0


def test_a_network_too_large_to_hold_is_refused_not_attempted(capsys, tmp_path):
    from support.wide_tasks import wide_task

    text = wide_task({f"v{i}": [f"only{i}"] for i in range(60)}, {f"only{i}": "1" for i in range(60)}, ["only0"])
    (tmp_path / "many.desc").write_text(text)
    code, _, err = run(capsys, "voi", str(tmp_path / "many.desc"), "--task", "t")
    assert code == 2 and "needs 61 variables; the limit is 48" in err and "Traceback" not in err


def test_sensitivity_finds_the_same_thresholds_and_evsis_with_either_engine(capsys):
    docs = {}
    for engine in ("fast", "pgmpy"):
        code, out, err = run(capsys, "sensitivity", *LOTTERY, "--task", "lottery", "--request", "loose:phone=1",
                             "--request", "perfect:phone=2", "--engine", engine, "--json")
        assert code == 0, err
        docs[engine] = json.loads(out)
    assert (docs["fast"]["engine"], docs["pgmpy"]["engine"]) == ("fast", "pgmpy")
    for a, b in zip(docs["fast"]["parameters"], docs["pgmpy"]["parameters"]):
        assert a["name"] == b["name"]
        assert [(t["decision"], t["from"], t["to"]) for t in a["thresholds"]] == \
               [(t["decision"], t["from"], t["to"]) for t in b["thresholds"]]
        assert [t["at"] for t in a["thresholds"]] == pytest.approx([t["at"] for t in b["thresholds"]], abs=1e-9)
        for model, span in a["evsi"].items():
            assert span == pytest.approx(b["evsi"][model], abs=1e-9)
