"""``sensorplan query`` and the evidence flags of the valuing commands."""

import json

import pytest

from sensorplan.cli.main import main
from sensorplan.descriptions.loader import library_files

NIGHT = [str(p) for p in library_files("night_door")]


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_query_prints_the_posterior_marginals_and_p_e(capsys):
    code, out, _ = run(capsys, "query", *NIGHT, "--task", "night_door", "--evidence", "door=door_open", "--json")
    doc = json.loads(out)
    assert code == 0 and doc["p_evidence"] == pytest.approx(0.5575, abs=1e-15)
    assert doc["marginals"]["time"]["is_night"] == pytest.approx(0.07 / 0.5575, abs=1e-15)
    assert set(doc["marginals"]) == {"time", "door", "pos"}


@pytest.mark.parametrize("engine", ["fast", "pgmpy"])
def test_query_of_named_variables_after_the_options_gives_only_them_from_the_engine_asked_for(capsys, engine):
    code, out, _ = run(capsys, "query", *NIGHT, "--task", "night_door", "--likelihood", "door=door_open:0.9,"
                       "door_closed:0.2", "--engine", engine, "--json", "time")
    doc = json.loads(out)
    p_e = 0.35 * (0.2 * 0.9 + 0.8 * 0.2) + 0.65 * (0.75 * 0.9 + 0.25 * 0.2)
    assert code == 0 and doc["engine"] == engine and list(doc["marginals"]) == ["time"]
    assert doc["p_evidence"] == pytest.approx(p_e, rel=1e-12)
    assert doc["marginals"]["time"]["is_night"] == pytest.approx(0.35 * (0.2 * 0.9 + 0.8 * 0.2) / p_e, rel=1e-12)


def test_query_text_lists_every_state_with_its_posterior(capsys):
    code, out, _ = run(capsys, "query", *NIGHT, "--task", "night_door", "--evidence", "time=is_night")
    assert code == 0 and "P(e) = 0.35" in out
    assert any(line.split() == ["door", "door_open", "0.200000"] for line in out.splitlines())


@pytest.mark.parametrize("argv, message", [
    (["--evidence", "tme=is_night"], "--evidence 'tme=is_night': task 'night_door' has no variable 'tme'; did you "
                                     "mean time?"),
    (["--evidence", "time=is_nite"], "'is_nite' is not a state of time; did you mean is_night?"),
    (["--evidence", "is_night"], "expected VAR=STATE, e.g. --evidence time=is_night"),
    (["--evidence", "is_night=1"], "has no variable 'is_night'; 'is_night' is a state of time: write time=is_night"),
    (["--evidence", "time=is_night", "--evidence", "time=is_day"], "variable time already has evidence"),
    (["--evidence", "door=door_open", "--likelihood", "door=door_closed:1"], "variable door already has evidence"),
    (["--likelihood", "door=door_open"], "'door_open' should be STATE:P"),
    (["--likelihood", "door=door_open:x"], "'x' is not a number"),
    (["--likelihood", "door=door_open:inf"], "is not a finite number"),
    (["--likelihood", "door=door_open:2"], "expected a probability P(e | state) in [0, 1]"),
    (["--likelihood", "door=door_open:0"], "every likelihood is 0"),
    (["tiem"], "task 'night_door' has no variable 'tiem'; did you mean time?"),
    (["time", "time"], "a variable is named twice"),
    (["--evidence", "x" * 100000 + "=a"], "has no variable"),
])
def test_bad_evidence_and_variables_are_usage_errors_with_suggestions(capsys, argv, message):
    code, _, err = run(capsys, "query", *NIGHT, "--task", "night_door", *argv)
    assert code == 2 and message in err and "Traceback" not in err and len(err) < 2000


@pytest.mark.parametrize("command", ["voi", "tree", "lookahead", "sensitivity", "query"])
def test_impossible_evidence_is_refused_by_every_command_that_takes_it(capsys, command):
    requests = [] if command == "query" else ["--request", "clock_watch:lights=1"]
    code, _, err = run(capsys, command, *NIGHT, "--task", "night_door", "--state", "is_night=1", *requests,
                       "--evidence", "time=is_day")
    assert code == 2 and "time=is_day" in err and "P(e) = 0" in err, err
    assert err.startswith(f"sensorplan {command}: --evidence: "), err  # said as every usage error is


@pytest.mark.parametrize("command", ["voi", "tree", "lookahead", "sensitivity"])
def test_every_valuing_command_takes_evidence(capsys, command):
    request = ["--request", "pinger_sonars:sonars=1"]
    before = run(capsys, command, *NIGHT, "--task", "night_door", *request)
    after = run(capsys, command, *NIGHT, "--task", "night_door", *request, "--evidence", "time=is_night")
    assert before[0] == after[0] == 0 and before[1] != after[1]


def test_an_option_after_the_variables_is_still_an_option(capsys):
    code, _, err = run(capsys, "query", *NIGHT, "--task", "night_door", "time", "--evidnce", "door=door_open")
    assert code == 2 and "--evidence" in err


CLINIC = [str(p) for p in library_files("clinic")]


def test_the_readmes_clinic_walkthrough_gives_its_numbers(capsys):
    code, out, _ = run(capsys, "query", *CLINIC, "--task", "clinic", "--evidence", "xray=yes", "--evidence",
                       "smoke=yes", "--json", "either")
    doc = json.loads(out)
    assert code == 0 and doc["p_evidence"] == pytest.approx(0.0758524, abs=5e-8)
    assert doc["marginals"]["either"]["yes"] == pytest.approx(0.706456, abs=5e-7)
    code, out, _ = run(capsys, "voi", *CLINIC, "--task", "clinic", "--request", "xray_film:xray_machine=1", "--json")
    doc = json.loads(out)
    # P(either) = 0.064828 and P(xray | either) = 0.98, 0.05: treat after a positive film, 80 x 0.064828 x 0.98
    # - 20 x 0.935172 x 0.05
    xray = next(m for m in doc["models"] if m["model"] == "xray_film")
    assert code == 0 and xray["evsi"] == pytest.approx(80 * 0.064828 * 0.98 - 20 * 0.935172 * 0.05, abs=1e-12)


@pytest.mark.parametrize("seed", range(5))
def test_a_run_starts_from_the_evidence_and_its_truth_agrees_with_it(capsys, seed):
    code, out, _ = run(capsys, "run", *CLINIC, "--task", "clinic", "--evidence", "smoke=yes", "--evidence",
                       "xray=yes", "--seed", str(seed), "--json")
    doc = json.loads(out)
    assert code == 0 and doc["truth"]["smoke"] == "yes" and doc["truth"]["xray"] == "yes"
    # P(either | xray, smoke) = 0.706456: treating (80 x 0.706 - 20 x 0.294 = 50.65) beats every request at once
    assert doc["actions"] == [] and doc["actuator_action"] == "treat"
    assert doc["action_values"]["treat"] == pytest.approx(80 * 0.706456 - 20 * 0.293544, abs=1e-4)


def test_evidence_in_a_world_that_draws_its_own_truth_is_refused(capsys):
    code, _, err = run(capsys, "run", *NIGHT, "--task", "night_door", "--world", "door-model", "--evidence",
                       "time=is_night")
    assert code == 2 and "--world model" in err


def test_a_study_draws_its_truth_given_the_evidence_and_compares_lookahead_from_it(capsys, tmp_path):
    import pyarrow.parquet as pq

    code, out, _ = run(capsys, "study", *CLINIC, "--task", "clinic", "--evidence", "smoke=yes", "--runs", "60",
                       "--seed", "3", "--workers", "1", "-o", str(tmp_path / "s"), "--json")
    doc = json.loads(out)
    assert code == 0 and doc["episodes"] == 60
    rows = pq.read_table(tmp_path / "s").to_pylist()
    assert len(rows) == 60 and all("smoke=yes" in r["truth"].split(",") for r in rows)
    assert doc["summary"]["lookahead"]["myopic"] == pytest.approx(7.18318, abs=1e-5)


def test_a_network_task_exports_its_states_by_their_own_names_and_pyagrum_solves_it_as_we_value_it(capsys, tmp_path):
    gum = pytest.importorskip("pyagrum")
    path = tmp_path / "clinic.bif"
    assert run(capsys, "export", *CLINIC, "--task", "clinic", "--format", "bif", "-o", str(path))[0] == 0
    assert "{ yes, no }" in path.read_text() and "asia=yes" not in path.read_text()
    whole = tmp_path / "clinic.bifxml"
    assert run(capsys, "export", *CLINIC, "--task", "clinic", "--request", "xray_film:xray_machine=1", "--format",
               "id-bifxml", "-o", str(whole))[0] == 0
    inference = gum.ShaferShenoyLIMIDInference(gum.loadID(str(whole)))
    inference.makeInference()
    code, out, _ = run(capsys, "voi", *CLINIC, "--task", "clinic", "--request", "xray_film:xray_machine=1", "--json")
    doc = json.loads(out)
    xray = next(m for m in doc["models"] if m["model"] == "xray_film")
    assert inference.MEU()["mean"] == pytest.approx(doc["eu_uninformed"] + xray["evsi"], abs=1e-9)
