"""Every mistake on the command line is named, with a suggestion, and exits 2."""

import json

import pytest

from sensorplan.cli.main import main
from sensorplan.descriptions.loader import library_files

LOTTERY = [str(p) for p in library_files("lottery")]
DOOR = ["--task", "door_traverser"]


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


@pytest.mark.parametrize("command", ["voi", "tree", "export"])
@pytest.mark.parametrize("state, message", [
    ("door_opn=0.9", "unknown state 'door_opn'; did you mean door_open?"),
    ("__class__=3", "unknown state '__class__'"),
    ("nosuchvar=1", "unknown state 'nosuchvar'"),
    ("uncertanty=0.1", "did you mean uncertainty?"),
    ("uncertainty=-1", "uncertainty = -1 is out of range; expected 0 to 100 metres"),
    ("uncertainty=1e300", "out of range"),
    ("door_open=1.5", "door_open=1.5 is not a probability"),
])
def test_an_unknown_or_out_of_range_state_is_refused_by_every_command(capsys, command, state, message):
    extra = ["--format", "xmlbif"] if command == "export" else []
    code, out, err = run(capsys, command, *DOOR, "--state", state, *extra)
    assert code == 2 and out == ""
    assert err.startswith(f"sensorplan {command}: --state: ") and message in err


def test_door_and_voi_share_one_check_of_the_uncertainty(capsys):
    code, _, door_err = run(capsys, "door", "--beta", "90", "--uncertainty", "-1")
    assert code == 2
    code, _, voi_err = run(capsys, "voi", *DOOR, "--state", "uncertainty=-1")
    assert code == 2
    assert "uncertainty = -1 is out of range; expected 0 to 100 metres" in door_err
    assert "uncertainty = -1 is out of range; expected 0 to 100 metres" in voi_err


@pytest.mark.parametrize("argv, message", [
    (["voi", "--taks", "door_traverser"], "unrecognized argument '--taks'; did you mean --task?"),
    (["door", "--beta", "90", "--uncertainty", "small", "--sed", "3"], "did you mean --seed?"),
    (["sweep", "--task", "door_traverser", "--vra", "uncertainty", "--range", "0:1:0.1"], "did you mean --var?"),
    (["check", "--jsno", "x.desc"], "did you mean --json?"),
    (["voi", "--task", "t", "--zzzz"], "'voi' takes --cost, --delta, --engine, --evidence, --grant-rule, --help, --json, --likelihood, --report"),
])
def test_a_misspelled_option_suggests_the_nearest(capsys, argv, message):
    code, _, err = run(capsys, *argv)
    assert code == 2 and message in err


@pytest.mark.parametrize("argv, message", [
    (["tree", "--task", "t", "--dept", "2"], "unrecognized argument '--dept'; did you mean --depth? (an option is spelled in full)"),
    (["voi", "--ta", "door_traverser"], "unrecognized argument '--ta'; did you mean --task? (an option is spelled in full)"),
    (["voi", "--task=door_traverser", "--eng=fast"], "unrecognized argument '--eng'; did you mean --engine?"),
    (["study", "--task", "t", "--r", "3"], "unrecognized argument '--r'"),
    (["--vers"], "unrecognized argument '--vers'; did you mean --version? (an option is spelled in full)"),
    (["--verbose", "voi"], "unrecognized argument '--verbose'; did you mean --version?"),
])
def test_an_option_cut_short_is_refused_with_its_full_spelling(capsys, argv, message):
    """An abbreviation's meaning would change the day a second option begins the same way."""
    code, _, err = run(capsys, *argv)
    assert code == 2 and message in err and "Traceback" not in err


@pytest.mark.parametrize("argv, message", [
    (["door", "--beta", "90", "--uncertainty", "small", "--world", "sim", "--seed", "-1"],
     "argument --seed: -1 is out of range; give a seed from 0 to 4294967295"),
    (["table72", "--seed", "x"], "argument --seed: 'x' is not a whole number"),
    (["calibrate", "pinger", "--runs", "-5"], "argument --runs: -5 is out of range; give at least 1"),
    (["door", "--beta", "90", "--uncertainty", "1e300"], "--uncertainty '1e300': uncertainty = 1e+300 is out of range"),
    (["door", "--beta", "nan", "--uncertainty", "small"], "between 0 and 180"),
    (["sweep", *DOOR, "--var", "uncertainty", "--range", "0:inf:1"], "must be finite numbers"),
    (["sweep", *DOOR, "--var", "uncertainty", "--range", "0:1000000000:1"], "1000000001 points; at most 100000"),
    (["sweep", *DOOR, "--var", "uncertainty", "--range", "0:1e300:1e-300"], "points; at most 100000"),
    (["sweep", *DOOR, "--var", "uncertainty", "--range", "0:200:1"], "uncertainty = 200 is out of range"),
    (["sweep", *DOOR, "--var", "beta", "--range", "0:1:0.5", "--request", "pinger_sonars:sonars=1"],
     "--var 'beta': the task reads no such state variable"),
    (["sweep", *DOOR, "--var", "uncertanty", "--range", "0:1:0.5", "--request", "pinger_sonars:sonars=1"],
     "did you mean uncertainty?"),
    (["sweep", *DOOR, "--var", "door_open", "--range", "0:2:0.5", "--request", "pinger_sonars:sonars=1"],
     "its belief sweeps within [0, 1]"),
])
def test_bad_numbers_exit_2_with_a_message(capsys, argv, message):
    code, _, err = run(capsys, *argv)
    assert code == 2 and message in err and "Traceback" not in err and "internal error" not in err


def test_sweeping_a_belief_moves_the_belief(capsys):
    code, out, _ = run(capsys, "sweep", *LOTTERY, "--task", "lottery", "--var", "mood_good", "--range", "0:1:0.5",
                       "--request", "perfect:phone=1", "--json")
    assert code == 0
    ratios = [p["ratios"]["perfect"] for p in json.loads(out)["points"]]
    # Knowing the mood is worth nothing when it is certain.
    assert ratios[0] == pytest.approx(0.0, abs=1e-12) and ratios[2] == pytest.approx(0.0, abs=1e-12)
    assert ratios[1] > 0


def test_a_cost_near_zero_is_refused_naming_the_request(tmp_path, capsys):
    tiny = tmp_path / "tiny.desc"
    tiny.write_text('%%\nsensor "tiny" { 1 "1e-320" }\n')
    for extra in ([], ["--json"]):
        code, out, err = run(capsys, "voi", *LOTTERY, str(tiny), "--task", "lottery",
                             "--request", "loose:tiny=1", *extra)
        assert code == 2 and out == ""
        assert err.startswith("sensorplan voi: --request: loose:tiny=1: the ratio EVSI / cost (eq. 4.4) = 27.16 / ")
        assert "is not a finite number" in err
    code, _, err = run(capsys, "sweep", *LOTTERY, str(tiny), "--task", "lottery", "--var", "mood_good",
                       "--range", "0.5:0.7:0.1", "--request", "loose:tiny=1", "--json")
    assert code == 2 and "is not a finite number" in err
