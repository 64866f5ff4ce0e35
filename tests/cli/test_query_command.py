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
    (["--evidence", "is_night=1"], "'is_night' is a state of variable time, not a variable: write time=is_night"),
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
    assert code == 2 and "time=is_day" in err and "P(e) = 0" in err and "--evidence" in err, err


@pytest.mark.parametrize("command", ["voi", "tree", "lookahead", "sensitivity"])
def test_every_valuing_command_takes_evidence(capsys, command):
    request = ["--request", "pinger_sonars:sonars=1"]
    before = run(capsys, command, *NIGHT, "--task", "night_door", *request)
    after = run(capsys, command, *NIGHT, "--task", "night_door", *request, "--evidence", "time=is_night")
    assert before[0] == after[0] == 0 and before[1] != after[1]


def test_an_option_after_the_variables_is_still_an_option(capsys):
    code, _, err = run(capsys, "query", *NIGHT, "--task", "night_door", "time", "--evidnce", "door=door_open")
    assert code == 2 and "--evidence" in err
