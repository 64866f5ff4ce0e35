"""``sensorplan run``: any task end to end in its model world, and every bad input refused by name."""

import json

import pytest

from sensorplan.cli.main import main
from sensorplan.descriptions import library_files

LOTTERY = [str(p) for p in library_files("lottery")]


def test_run_prints_the_cycles_the_truth_and_what_the_action_was_worth(capsys):
    assert main(["run", *LOTTERY, "--task", "lottery", "--truth", "mood=mood_bad"]) == 0
    out = capsys.readouterr().out
    lines = out.splitlines()
    assert lines[0] == "task lottery in its model world, seed 0; requests perfect:phone=1, loose:phone=1"
    assert "  -> perfect reports says_bad: P(mood_good)=0, P(mood_bad)=1" in lines
    assert "acting now beats every request: L1 (EU(L1)=50, EU(L2)=-90)" in lines
    assert lines[-4:] == ["actions: perfect; sensing time 1.60 s, cost 1",
                          "truth: mood=mood_bad",
                          "utility realised: U(L1) = 50; less Delta x cost: 49",
                          "clairvoyant: L1, U = 50 (the action taken is as good)"]


def test_run_json_carries_the_truth_the_score_and_every_cycle(capsys, tmp_path):
    log = tmp_path / "run.jsonl"
    argv = ["run", *LOTTERY, "--task", "lottery", "--truth", "mood=mood_good", "--request", "loose:phone=1",
            "--seed", "11", "--log", str(log), "--json"]
    assert main(argv) == 0
    doc = json.loads(capsys.readouterr().out)
    assert {"task", "seed", "truth", "cycles", "actions", "actuator_action", "action_values", "sensing_time",
            "sensing_cost", "utility", "delta", "clairvoyant_action", "clairvoyant_utility", "right",
            "end", "tec"} == set(doc)
    assert doc["truth"] == {"mood": "mood_good"} and doc["seed"] == 11 and doc["actions"] == ["loose"]
    assert doc["tec"] == [{"state": "lottery", "event": doc["actuator_action"]}, {"state": "done"}]
    assert doc["cycles"][0]["requests"][0]["evsi"] == pytest.approx(27.16)
    assert doc["utility"] == {"L1": 50.0, "L2": 106.0}[doc["actuator_action"]]
    assert doc["clairvoyant_action"] == "L2" and doc["right"] == (doc["actuator_action"] == "L2")
    events = [json.loads(line) for line in log.read_text().splitlines()]
    assert {"request", "grant", "report"} <= {e["event"] for e in events}
    assert main(argv) == 0 and json.loads(capsys.readouterr().out) == doc  # one seed, one run


def test_run_on_the_door_library_needs_its_state_and_takes_requests(capsys):
    argv = ["run", "--task", "door_traverser", "--request", "beta_est_linestriper:vehicle=8+sonars=8+linestriper=8",
            "--truth", "door=door_open", "--truth", "pos=pos_cor"]
    assert main(argv) == 2
    assert "needs the state variable uncertainty; give --state uncertainty=VALUE" in capsys.readouterr().err
    assert main([*argv, "--state", "uncertainty=0.05", "--state", "heading_uncertainty=2", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["truth"] == {"pos": "pos_cor", "door": "door_open"} and doc["actions"] == ["beta_est"]
    assert doc["clairvoyant_action"] == "go"


@pytest.mark.parametrize("truth, message", [
    (["mood=mod_bad"], "--truth 'mood=mod_bad': 'mod_bad' is not a state of mood; did you mean mood_bad?"),
    (["mod=mood_bad"], "--truth 'mod=mood_bad': task 'lottery' has no variable 'mod'; did you mean mood?"),
    (["mood_bad=x"], "--truth 'mood_bad=x': task 'lottery' has no variable 'mood_bad'; 'mood_bad' is a state of "
                     "mood: write mood=mood_bad"),
    (["weather=rain"], "--truth 'weather=rain': task 'lottery' has no variable 'weather'; the variables are mood"),
    (["mood"], "--truth 'mood': expected VAR=STATE, e.g. --truth mood=mood_good"),
    (["=mood_bad"], "--truth '=mood_bad': expected VAR=STATE, e.g. --truth mood=mood_good"),
    (["mood=mood_bad", "mood=mood_good"], "--truth mood is given twice"),
    (["mood=" + "x" * 5000], "is not a state of mood; its states are mood_good, mood_bad"),
])
def test_a_bad_truth_is_refused_naming_it_with_a_suggestion(capsys, truth, message):
    argv = ["run", *LOTTERY, "--task", "lottery"]
    for t in truth:
        argv += ["--truth", t]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert message in err and len(err) < 400 and "Traceback" not in err


def test_a_truth_the_priors_rule_out_and_a_model_asked_twice_are_refused(capsys, tmp_path):
    for path in LOTTERY:
        text = open(path).read().replace('P( mood_good ) = "0.7"', 'P( mood_good ) = "1.0"').replace(
            'P( mood_bad )  = "0.3"', 'P( mood_bad )  = "0.0"')
        (tmp_path / path.rsplit("/", 1)[1]).write_text(text)
    files = sorted(str(p) for p in tmp_path.glob("*.desc"))
    assert main(["run", *files, "--task", "lottery", "--truth", "mood=mood_bad"]) == 2
    assert capsys.readouterr().err == ("sensorplan run: --truth: the task's priors give the truth mood=mood_bad "
                                       "probability 0\n")
    assert main(["run", *LOTTERY, "--task", "lottery", "--request", "perfect:phone=1",
                 "--request", "perfect:phone=2"]) == 2
    assert "model perfect is asked for twice" in capsys.readouterr().err
    assert main(["run", *LOTTERY, "--task", "lottery", "--request", "nobody:phone=1"]) == 2
    assert "no mmodel named 'nobody'" in capsys.readouterr().err
    assert main(["run", *LOTTERY, "--task", "lotery"]) == 2
    assert "lottery" in capsys.readouterr().err
    assert main(["run", *LOTTERY, "--task", "lottery", "--truht", "mood=mood_bad"]) == 2
    assert "did you mean --truth?" in capsys.readouterr().err


def test_a_failing_log_keeps_the_old_file(capsys, tmp_path):
    log = tmp_path / "kept.jsonl"
    log.write_text("old\n")
    assert main(["run", *LOTTERY, "--task", "lottery", "--state", "bad", "--log", str(log)]) == 2
    assert log.read_text() == "old\n"
    assert main(["run", *LOTTERY, "--task", "lottery", "--log", str(tmp_path / "no" / "such" / "run.jsonl")]) == 2
    assert "--log" in capsys.readouterr().err


def test_a_state_run_cannot_take_is_refused_naming_it(capsys):
    assert main(["run", *LOTTERY, "--task", "lottery", "--state", "mood_good=0.9"]) == 2
    assert capsys.readouterr().err == ("sensorplan run: --state mood_good: a belief in a world state; run draws the "
                                       "truth from the task's priors (fix some with --truth, or change the priors "
                                       "in the task)\n")
    assert main(["run", "--task", "door_traverser", "--state", "uncertanity=0.1"]) == 2
    assert "unknown state 'uncertanity'; did you mean uncertainty?" in capsys.readouterr().err
    assert main(["run", "--task", "door_traverser", "--state", "uncertainty=nan"]) == 2
    assert "not a finite number" in capsys.readouterr().err
