"""--learn, --forget, --prior-strength, --bins, --learn-state, --wear, --age and --oracle on run, door and study:
the state file carried from run to run, and every bad input refused by name with exit 2."""

import json

import pytest

from sensorplan.cli.main import main
from sensorplan.descriptions.loader import library_files

FACTORY = [str(p) for p in library_files("factory")]
TASK = ["run", *FACTORY, "--task", "inspect_machine"]


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_the_learning_state_is_carried_from_run_to_run_and_says_how_many_episodes_it_holds(capsys, tmp_path):
    state = tmp_path / "state.json"
    for seed in range(3):
        code, out, err = run(capsys, *TASK, "--seed", str(seed), "--learn", "--forget", "0.9", "--learn-state",
                             str(state), "--json")
        assert code == 0, err
        doc = json.loads(out)
        assert doc["learning"]["episodes"] == seed + 1
        assert json.loads(state.read_text())["episodes"] == seed + 1
    thermo = doc["learning"]["models"][0]
    assert thermo["model"] == "thermo" and len(thermo["table"]) == 2
    assert all(abs(sum(column) - 1) < 1e-12 for column in zip(*thermo["table"]))
    code, out, err = run(capsys, *TASK, "--seed", "3", "--learn", "--learn-state", str(state))
    assert code == 0 and f"learned: thermo, vibration, inspector from 4 episodes (forget 0.9" in out
    assert f"kept in {state}" in out


def test_without_learn_the_json_has_no_learning_and_with_it_the_first_run_plans_as_the_files_say(capsys):
    plain = json.loads(run(capsys, *TASK, "--seed", "5", "--json")[1])
    learning = json.loads(run(capsys, *TASK, "--seed", "5", "--learn", "--json")[1])
    assert "learning" not in plain
    assert learning.pop("learning")["episodes"] == 1
    assert learning == plain


def test_the_door_learns_per_bin_of_the_state_its_tables_read(capsys, tmp_path):
    state = tmp_path / "door.json"
    code, out, err = run(capsys, "door", "--beta", "90", "--uncertainty", "small", "--learn", "--bins",
                         "uncertainty=0.1,0.3", "--bins", "heading_uncertainty=2", "--learn-state", str(state))
    assert code == 0, err
    saved = json.loads(state.read_text())
    assert saved["task"] == "door_traverser" and saved["episodes"] == 1
    assert [b["variable"] for b in saved["models"][0]["bins"]] == ["uncertainty", "heading_uncertainty"]
    code, out, err = run(capsys, "door", "--beta", "90", "--uncertainty", "small", "--learn", "--bins",
                         "uncertainty=0.2", "--bins", "heading_uncertainty=2", "--learn-state", str(state))
    assert code == 2 and "learned with --bins uncertainty=0.1,0.3, heading_uncertainty=2.0" in err


def test_a_worn_sensor_s_age_comes_from_the_state_file_unless_given(capsys, tmp_path):
    state = tmp_path / "s.json"
    argv = [*TASK, "--request", "thermo:arm=1+thermometer=2", "--truth", "machine=machine_ok", "--wear",
            "thermo:1", "--learn", "--learn-state", str(state), "--json"]
    young = json.loads(run(capsys, *argv, "--seed", "1")[1])  # age 0: unworn
    assert young["cycles"][0]["reports"][0]["report"] == "runs_cool"
    reports = set()
    for seed in range(2, 12):  # age 1 and on: fully worn, each report drawn uniformly
        doc = json.loads(run(capsys, *argv, "--seed", str(seed))[1])
        reports.add(doc["cycles"][0]["reports"][0]["report"])
    assert reports == {"runs_hot", "runs_cool"}
    assert json.loads(state.read_text())["episodes"] == 11


@pytest.mark.parametrize("extra, message", [
    (["--forget", "0.9"], "--forget: is for learning while working; add --learn"),
    (["--prior-strength", "5"], "--prior-strength: is for learning while working; add --learn"),
    (["--bins", "x=1"], "--bins: is for learning while working; add --learn"),
    (["--learn-state", "s.json"], "--learn-state: is for learning while working; add --learn"),
    (["--learn", "--forget", "0"], "--forget: '0': give a number in (0, 1]"),
    (["--learn", "--forget", "1.01"], "--forget: '1.01': give a number in (0, 1]"),
    (["--learn", "--forget", "nan"], "--forget: 'nan': give a number in (0, 1]"),
    (["--learn", "--forget", "often"], "--forget: 'often' is not a number"),
    (["--learn", "--prior-strength", "0"], "--prior-strength: '0': give an equivalent sample size > 0"),
    (["--learn", "--prior-strength", "-3"], "--prior-strength: '-3': give an equivalent sample size > 0"),
    (["--learn", "--bins", "machine"], "--bins: 'machine' is not VAR=EDGES"),
    (["--learn", "--bins", "uncertainty=1"], "--bins: task inspect_machine has no state variable 'uncertainty'"),
    (["--learn", "--bins", "x=1", "--bins", "x=2"], "--bins: a state variable is binned twice"),
    (["--wear", "termo:0.1"], "--wear: task inspect_machine has no model 'termo'; did you mean thermo"),
    (["--wear", "thermo"], "--wear: 'thermo' is not MODEL:RATE"),
    (["--wear", "thermo:3"], "--wear: thermo: the rate 3.0 is not from 0 to 1"),
    (["--wear", "thermo:0.1", "--wear", "thermo:0.2"], "--wear: model thermo is worn twice"),
    (["--age", "3"], "--age: the age wears the sensors; add --wear MODEL:RATE"),
    (["--wear", "thermo:0.1", "--age", "-1"], "--age: -1: give 0 to"),
    (["--oracle"], "--oracle: the oracle knows the worn tables; add --wear MODEL:RATE"),
    (["--oracle", "--wear", "thermo:0.1", "--learn"], "--oracle: an oracle knows the true tables, it does not"),
    (["--lern"], "unrecognized argument '--lern'; did you mean --learn?"),
    (["--learn", "--learn-state", "/no/such/folder/s.json"], "--learn-state"),
])
def test_a_bad_learning_or_wear_option_is_refused_by_name_with_exit_2(capsys, tmp_path, monkeypatch, extra, message):
    monkeypatch.chdir(tmp_path)
    code, out, err = run(capsys, *TASK, *extra)
    assert code == 2, (out, err)
    assert message in err and "Traceback" not in err
    assert not (tmp_path / "s.json").exists()


def test_a_table_that_reads_an_unbinned_state_variable_names_the_flag_to_give(capsys):
    code, out, err = run(capsys, "door", "--beta", "90", "--uncertainty", "small", "--learn")
    assert code == 2
    assert "model finder_sonars's table reads the state variable uncertainty; bin it (--bins uncertainty=EDGES)" in err


@pytest.mark.parametrize("content, message", [
    ("{not json", ":1:2: not a learning state file"),
    ('{"kind": "sensorplan learning state", "version": 1, "task": "lottery"}', "of task 'lottery'"),
])
def test_a_damaged_state_file_is_refused_at_its_place_and_left_as_it_was(capsys, tmp_path, content, message):
    state = tmp_path / "s.json"
    state.write_text(content)
    code, out, err = run(capsys, *TASK, "--learn", "--learn-state", str(state))
    assert code == 2 and f"{state}" in err and message in err
    assert state.read_text() == content


@pytest.mark.parametrize("extra, message", [
    (["--learn", "--workers", "2"], "--workers: a learning study's episodes each learn from the ones before"),
    (["--last", "50"], "--last 50: more than the 10 episodes of each point"),
])
def test_a_study_refuses_what_a_learning_chain_cannot_do(capsys, tmp_path, extra, message):
    code, out, err = run(capsys, "study", *FACTORY, "--task", "inspect_machine", "--runs", "10", "-o",
                         str(tmp_path / "d"), *extra)
    assert code == 2 and message in err


@pytest.mark.parametrize("flag", [["--learn"], ["--wear", "pinger_sonars:0.1"], ["--last", "3"]])
def test_the_door_grid_study_refuses_learning_and_wear_naming_the_task_study(capsys, tmp_path, flag):
    code, out, err = run(capsys, "study", "--beta", "90", "--uncertainty", "small", "-o", str(tmp_path / "d"), *flag)
    assert code == 2 and f"{flag[0]}: is for a study of a task (--task NAME)" in err


@pytest.mark.parametrize("extra, message", [
    (["--planners", "fixed,lerning"], "--planners: 'lerning' is not a planner; did you mean learning? (a task's: "
                                      "fixed, learning, oracle; the door's bag of tricks: bag-of-tricks or some of "
                                      "paper, bag, without-finder"),
    (["--planners", "fixed,fixed"], "--planners: 'fixed,fixed': a planner is named twice"),
    (["--planners", "fixed,oracle"], "--planners: the oracle knows the worn tables; add --wear MODEL:RATE"),
    (["--planners", "fixed,learning", "--learn"], "--learn: --planners names the planners to compare; drop --learn"),
    (["--planners", "fixed", "--forget", "0.9"], "--forget: is for learning while working; add --learn"),
])
def test_a_bad_comparison_of_planners_is_refused_by_name(capsys, tmp_path, extra, message):
    code, out, err = run(capsys, "study", *FACTORY, "--task", "inspect_machine", "--runs", "10", "-o",
                         str(tmp_path / "d"), *extra)
    assert code == 2 and message in err, err
    assert not (tmp_path / "d").exists()


def test_planners_compared_run_in_folders_of_their_own_on_the_same_truths(capsys, tmp_path):
    folder = tmp_path / "cmp"
    code, out, err = run(capsys, "study", *FACTORY, "--task", "inspect_machine", "--runs", "40", "--wear",
                         "vibration:0.05", "--planners", "oracle,fixed,learning", "--forget", "0.9", "--last", "10",
                         "-o", str(folder), "--plot", str(tmp_path / "p.png"), "--json")
    assert code == 0, err
    doc = json.loads(out)
    assert [p["planner"] for p in doc["planners"]] == ["oracle", "fixed", "learning"]
    assert doc["learning"]["forget"] == 0.9 and doc["wear"] == {"vibration": 0.05}
    for p in doc["planners"]:
        assert p["dir"] == str(folder / p["planner"]) and (folder / p["planner"] / "_study.json").exists()
        assert (p["episodes"], p["ran"], p["last"]["episodes"], p["last"]["summary"]["episodes"]) == (40, 40, 10, 10)
    assert (tmp_path / "p.png").stat().st_size > 10_000
    again = [*FACTORY, "--task", "inspect_machine", "--runs", "40", "--wear", "vibration:0.05", "--planners",
             "oracle,fixed,learning", "--forget", "0.9", "-o", str(folder)]
    code, out, err = run(capsys, "study", *again)
    assert code == 0 and "oracle    all" in out and "fixed     all" in out and "learning  all" in out
    code, out, err = run(capsys, "study", *again, "--json")
    kept = json.loads(out)["planners"]
    assert [(p["ran"], p["kept_before"]) for p in kept] == [(0, 40)] * 3  # each planner's rows kept, none run again
    assert [p["summary"] for p in kept] == [p["summary"] for p in doc["planners"]]


def test_a_learning_study_writes_what_its_robot_learned_for_a_run_to_go_on_from(capsys, tmp_path):
    import numpy as np

    from sensorplan.descriptions import load_library
    from sensorplan.descriptions.compile import TaskCompiler
    from sensorplan.learning.online import Observed, observed, start
    from sensorplan.sim.lifelong import Lifelong
    from sensorplan.sim.task_episode import run_task
    from sensorplan.sim.wear import Wear

    state = tmp_path / "robot.json"
    code, out, err = run(capsys, "study", *FACTORY, "--task", "inspect_machine", "--runs", "30", "--learn",
                         "--forget", "0.9", "--wear", "thermo:0.02", "--learn-state", str(state), "-o",
                         str(tmp_path / "d"))
    assert code == 0, err
    saved = json.loads(state.read_text())
    # The same robot, episode by episode, by hand.
    d = load_library("factory")
    requests = [m.default_request() for m in d.models.values()]
    tracking = start(d, "inspect_machine", {}, 10.0, 0.9)
    compiler = TaskCompiler(d, "inspect_machine")
    for k in range(30):
        episode = run_task(d, "inspect_machine", requests, seed=k,
                           lifelong=Lifelong(tracking, (Wear("thermo", 0.02),), k))
        tracking = observed(tracking, compiler, Observed.of(episode.result, episode.utility))
    assert saved["episodes"] == 30
    for m, by_hand in zip(saved["models"], tracking.models):
        np.testing.assert_allclose(m["counts"], by_hand.counts, rtol=1e-12)
    code, out, err = run(capsys, *TASK, "--learn", "--learn-state", str(state), "--seed", "30")
    assert code == 0 and "from 31 episodes (forget 0.9" in out


@pytest.mark.parametrize("command", [["run", *FACTORY, "--task", "inspect_machine", "--learn"],
                                     ["learn", *FACTORY, "--task", "inspect_machine", "--from", "nothing.jsonl"]])
def test_bins_past_the_limit_are_refused_before_any_table_is_read(capsys, tmp_path, monkeypatch, command):
    monkeypatch.chdir(tmp_path)
    edges = ",".join(str(k) for k in range(5000))
    start = __import__("time").perf_counter()
    code, out, err = run(capsys, *command, "--bins", f"x={edges}")
    assert code == 2 and "bin cells over x; at most 4096" in err
    assert __import__("time").perf_counter() - start < 30
