"""sensorplan learn: a study's rows and run logs in, a module file that check accepts out, and every bad input
refused by name with exit 2."""

import json
import os

import pytest

from sensorplan.cli.main import main
from sensorplan.descriptions.loader import library_files

FACTORY = [str(p) for p in library_files("factory")]
LOTTERY = [str(p) for p in library_files("lottery")]
TASK = [*FACTORY, "--task", "inspect_machine"]


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    folder = tmp_path_factory.mktemp("learn") / "s"
    assert main(["study", *TASK, "--runs", "400", "--workers", "1", "-o", str(folder), "--json"]) == 0
    return folder


@pytest.fixture(scope="module")
def logs(tmp_path_factory):
    folder = tmp_path_factory.mktemp("logs")
    paths = []
    for seed in range(6):
        path = folder / f"run{seed}.jsonl"
        assert main(["run", *TASK, "--seed", str(seed), "--log", str(path), "--json"]) == 0
        paths.append(str(path))
    return paths


@pytest.mark.slow
def test_a_study_is_learned_and_the_module_file_written_is_one_check_accepts(capsys, study, tmp_path):
    out_file = tmp_path / "probes.desc"
    code, out, err = run(capsys, "learn", *TASK, "--from", str(study), "--method", "bayes", "-o", str(out_file),
                         "--json")
    assert code == 0, err
    doc = json.loads(out)
    assert (doc["task"], doc["method"], doc["prior_strength"], doc["runs"]) == ("inspect_machine", "bayes", 10.0, 400)
    vibration = next(m for m in doc["models"] if m["model"] == "vibration")
    assert vibration["report_count"] == sum(e["count"] for e in vibration["entries"])
    for e in vibration["entries"]:
        assert e["ci_95"][0] <= e["p"] <= e["ci_95"][1]
    text = out_file.read_text()
    assert "# learned by sensorplan learn --method bayes from 400 runs" in text and "95 % [" in text
    machine, sensors = (p for p in FACTORY if not p.endswith("probes.desc"))
    code, out, err = run(capsys, "check", machine, sensors, str(out_file))
    assert code == 0, err
    # The learned file's tables are what was printed, to every digit.
    entry = vibration["entries"][0]
    assert f'P( {entry["report"]} | {entry["states"]["machine"]} ) = "{entry["p"]!r}"' in text


@pytest.mark.slow
def test_logs_are_learned_like_rows_and_em_needs_no_truth(capsys, logs):
    code, out, err = run(capsys, "learn", *TASK, "--from", *logs, "--json")
    assert code == 0, err
    mle = json.loads(out)
    assert mle["runs"] == 6
    code, out, err = run(capsys, "learn", *TASK, "--from", *logs, "--method", "em")
    assert code == 0, err
    assert "EM:" in out and "converged" in out


@pytest.mark.slow
def test_runs_of_another_task_or_other_files_are_refused_and_named(capsys, study, tmp_path):
    code, _, err = run(capsys, "learn", *LOTTERY, "--task", "lottery", "--from", str(study))
    assert code == 2 and "runs of task inspect_machine, not lottery" in err
    changed = tmp_path / "probes.desc"
    probes = next(p for p in FACTORY if p.endswith("probes.desc"))
    changed.write_text(open(probes).read() + "\n# changed\n")
    files = [p for p in FACTORY if not p.endswith("probes.desc")] + [str(changed)]
    code, _, err = run(capsys, "learn", *files, "--task", "inspect_machine", "--from", str(study))
    assert code == 2 and "other description files" in err


@pytest.mark.slow
@pytest.mark.parametrize("argv, message", [
    (["--method", "mle", "--prior-strength", "5"], "--prior-strength: only --method bayes"),
    (["--method", "bayes", "--prior-strength", "0"], "give an equivalent sample size > 0"),
    (["--method", "bayes", "--prior-strength", "-1"], "give an equivalent sample size > 0"),
    (["--method", "bayes", "--prior-strength", "nan"], "give an equivalent sample size > 0"),
    (["--method", "baye"], "invalid choice"),
    (["--bins", "uncertainty"], "is not VAR=EDGES"),
    (["--bins", "uncertainty=0.5,0.2"], "the edges must increase"),
    (["--bins", "uncertainty=x"], "is not a number"),
    (["--bins", "uncertainty=0.2"], "do not all say the state variable uncertainty"),
    (["--bins", "u=1", "--bins", "u=2"], "binned twice"),
    (["--model", "therm"], "did you mean thermo?"),
])
def test_bad_flags_are_refused_by_name(capsys, study, argv, message):
    code, out, err = run(capsys, "learn", *TASK, "--from", str(study), *argv)
    assert code == 2 and message in err and "Traceback" not in err


@pytest.mark.parametrize("text, message", [
    ("not json\n", ":1:1: not a JSON object"),
    ('{"event": "report", "model": "thermo", "report": 5, "state": {}}\n', ":1:1: the report event's 'report'"),
    ('[1, 2]\n', ":1:1: not a JSON object"),
    ('{"event": "report", "model": "thermo", "report": "runs_hot", "state": {"u": "x"}}\n', "'state' is not"),
    ('{"event": "report", "model": "thermo", "report": "runs_hot", "state": {}}\n', "no outcome event"),
    ("", "no outcome event"),
    ('{"event": "outcome", "task": "inspect_machine", "files": "", "actuator_action": "run", "utility": "x"}\n',
     "'utility' is not a number"),
])
def test_a_bad_log_is_refused_at_its_line(capsys, tmp_path, text, message):
    path = tmp_path / "bad.jsonl"
    path.write_text(text)
    code, _, err = run(capsys, "learn", *TASK, "--from", str(path))
    assert code == 2 and message in err and str(path) in err and "Traceback" not in err


def test_a_report_the_model_lacks_and_a_truth_the_task_lacks_are_refused_with_a_suggestion(capsys, tmp_path):
    from sensorplan.descriptions.loader import load

    digest = load(FACTORY).digest
    outcome = {"event": "outcome", "task": "inspect_machine", "files": digest, "actuator_action": "run",
               "utility": 100.0, "truth": {"machine": "machine_ok"}}
    path = tmp_path / "log.jsonl"
    path.write_text(json.dumps({"event": "report", "model": "thermo", "report": "runs_hott", "state": {}}) + "\n"
                    + json.dumps(outcome) + "\n")
    code, _, err = run(capsys, "learn", *TASK, "--from", str(path))
    assert code == 2 and "reported 'runs_hott'" in err and "did you mean runs_hot?" in err
    path.write_text(json.dumps({"event": "report", "model": "thermo", "report": "runs_hot", "state": {}}) + "\n"
                    + json.dumps({**outcome, "truth": {"machine": "machine_okk"}}) + "\n")
    code, _, err = run(capsys, "learn", *TASK, "--from", str(path))
    assert code == 2 and "machine = 'machine_okk'" in err and "did you mean machine_ok?" in err
    path.write_text(json.dumps({"event": "report", "model": "thermo", "report": "runs_hot", "state": {}}) + "\n"
                    + json.dumps({**outcome, "truth": {}}) + "\n")
    code, _, err = run(capsys, "learn", *TASK, "--from", str(path))
    assert code == 2 and "--method em" in err


def test_a_huge_line_a_fifo_and_a_missing_path_are_refused(capsys, tmp_path):
    huge = tmp_path / "huge.jsonl"
    huge.write_text('{"event": "x", "pad": "' + "a" * (1 << 21) + '"}\n')
    code, _, err = run(capsys, "learn", *TASK, "--from", str(huge))
    assert code == 2 and "a line of over" in err
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    code, _, err = run(capsys, "learn", *TASK, "--from", str(fifo))
    assert code == 2 and "not a regular file" in err
    code, _, err = run(capsys, "learn", *TASK, "--from", str(tmp_path / "nothing.jsonl"))
    assert code == 2 and "cannot be read" in err


def test_a_folder_that_is_no_task_study_is_refused(capsys, tmp_path):
    code, _, err = run(capsys, "learn", *TASK, "--from", "")
    assert code == 2 and "--from '': give a task study's folder" in err
    code, _, err = run(capsys, "learn", *TASK, "--from", str(tmp_path))
    assert code == 2 and "no study here" in err
    (tmp_path / "_study.json").write_text(json.dumps({"world": "door-model", "files": "x", "parameters": []}))
    code, _, err = run(capsys, "learn", *TASK, "--from", str(tmp_path))
    assert code == 2 and "names no task whose runs these are" in err


@pytest.mark.slow
def test_a_door_study_s_rows_are_runs_of_the_door_task_to_learn_from(capsys, tmp_path):
    folder = tmp_path / "door"
    assert main(["study", "--beta", "5,90", "--uncertainty", "small,large", "--runs", "15", "--workers", "1",
                 "-o", str(folder), "--json"]) == 0
    capsys.readouterr()
    code, out, err = run(capsys, "learn", "--task", "door_traverser", "--from", str(folder), "--bins",
                         "uncertainty=0.2", "--json")
    assert code == 0, err
    doc = json.loads(out)
    assert doc["runs"] == 60
    learned = {m["model"]: m for m in doc["models"]}
    assert "beta_est_linestriper" in learned and "pinger_sonars" in learned
    # The model world's pinger never says shut for an open door: learned, that zero is smoothed, and said so.
    pinger = learned["pinger_sonars"]
    shut_open = [e for e in pinger["entries"] if e["report"] == "shut" and e["states"]["door"] == "door_open"
                 and e["bins"]["uncertainty"] == "uncertainty <= 0.2"]
    assert shut_open[0]["count"] == 0 and shut_open[0]["smoothed"] and shut_open[0]["cell_count"] > 0
    code, _, err = run(capsys, "learn", *TASK, "--from", str(folder))
    assert code == 2 and "these are runs of task door_traverser, not inspect_machine" in err


def test_a_perfect_observation_that_reported_is_not_learned_and_the_output_says_so(capsys, tmp_path):
    from sensorplan.descriptions.loader import load
    from sensorplan.learning.learner import learn
    from sensorplan.learning.samples import Runs, reports_table, runs_table

    clinic = [str(p) for p in library_files("clinic")]
    folder = tmp_path / "clinic"
    # The nurse's interview is never worth its cost here: the runs hold the X-ray's reports alone.
    assert main(["study", *clinic, "--task", "clinic", "--request", "xray_film:xray_machine=1", "--request",
                 "interview_nurse:nurse=5", "--runs", "20", "--workers", "1", "-o", str(folder), "--json"]) == 0
    capsys.readouterr()
    code, out, err = run(capsys, "learn", *clinic, "--task", "clinic", "--from", str(folder))
    assert code == 2
    assert "no report of a model of task clinic to learn from (the runs' reports are of xray_film, which " \
           "observes a variable perfectly and is not learned)" in err
    d = load(clinic)
    reports = reports_table([{"run": 0, "model": "xray_film", "report": "xray=yes", "state": {}},
                             {"run": 0, "model": "interview_nurse", "report": "breathless", "state": {}}])
    outcomes = runs_table([{"run": 0, "actuator_action": "treat", "utility": 80.0,
                            "truth": {"dysp": "yes", "xray": "yes"}}])
    learned = learn(d, "clinic", Runs("clinic", d.digest, "by hand", reports, outcomes))
    assert [m.shape.model for m in learned.models] == ["interview_nurse"] and learned.perfect == ("xray_film",)
