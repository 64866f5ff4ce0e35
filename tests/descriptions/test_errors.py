"""Broken description files are refused with FILE:LINE:COL messages a person can act on."""

from pathlib import Path

import pytest

from sensorplan.cli.main import main
from sensorplan.descriptions.errors import DescriptionError
from sensorplan.descriptions.loader import load

BROKEN = Path(__file__).parent / "broken"

GOLDEN = {
    ("syntax.desc",): [
        "syntax.desc:3:1: unexpected 'sensor'; expected '}'",
    ],
    ("unterminated.desc",): [
        "unterminated.desc:2:21: unexpected character '\"' (a quoted string must end on the line it starts); "
        "expected a quoted string (\"...\")",
    ],
    ("no_body_marker.desc",): [
        "no_body_marker.desc:1:1: unexpected 'sensor'; expected one of '%%' (the start of the main body), "
        "a code block (%{ ... %}), a declaration (%aa, %ws or %r)",
    ],
    ("tokens.desc",): [
        "tokens.desc:2:19: sensor 'sonars': the number of tokens must be a positive integer, got 0",
        "tokens.desc:3:19: sensor 'camera': the number of tokens must be a positive integer, got 2.5",
    ],
    ("negative_cost.desc",): [
        "negative_cost.desc:2:22: sensor 'sonars': cost '-2 * stime' is -2 at stime=1; costs must be >= 0",
    ],
    ("empty.desc",): [
        "empty.desc:1:1: the file is empty; expected a sensor, task or module description",
    ],
    ("latin1.desc",): [
        "latin1.desc:2:12: the file is not UTF-8 text (byte 0xe9); save it as UTF-8",
    ],
    ("task_undeclared.desc",): [
        "task_undeclared.desc:4:6: task 't': the utility table is incomplete; missing U( go , door_ajar ), "
        "U( abort , door_ajar )",
        "task_undeclared.desc:6:27: actuator action 'abort' is not declared; add it to a '%aa' line in a preamble",
        "task_undeclared.desc:7:42: world state 'door_ajar' is not declared; add it to a '%ws' line in a preamble",
        "task_undeclared.desc:14:12: U( fly , door_open ): 'fly' is not an actuator action of task 't' "
        "(expected one of: go, abort)",
    ],
    ("task_incomplete.desc",): [
        "task_incomplete.desc:11:12: U( go , door_open ) is given twice (first at task_incomplete.desc:10:12)",
    ],
    ("model_bad.desc",): [
        "model_bad.desc:4:23: report 'maybe' is not declared; add it to a '%r' line in a preamble",
        "model_bad.desc:7:36: P( shut | door_closed ) = 1.4 is not a probability; expected a value in [0, 1]",
        "model_bad.desc:7:36: mmodel 'pinger_sonars': P( . | door_closed ) sums to 2 over the reports shut, up, "
        "maybe; expected 1",
        "model_bad.desc:10:34: mmodel 'pinger_sonars': P( . | door_open ) sums to 0.9 over the reports shut, up, "
        "maybe; expected 1",
    ],
    ("expressions.desc",): [
        "expressions.desc:2:17: attribute access ('.') is not allowed in an expression: 'stime.real'",
        "expressions.desc:3:17: unknown function '__import__'; expected one of: abs, acos, asin, atan, atan2, ceil, "
        "clip, cos, degrees, erf, exp, floor, hypot, log, log10, max, min, piecewise, prob, radians, round, sin, "
        "sqrt, step, tan",
        "expressions.desc:4:17: unknown function 'shell'; expected one of: abs, acos, asin, atan, atan2, ceil, "
        "clip, cos, degrees, erf, exp, floor, hypot, log, log10, max, min, piecewise, prob, radians, round, sin, "
        "sqrt, step, tan",
        "expressions.desc:5:24: invalid expression 'stime +* 2': invalid syntax",
        "expressions.desc:6:17: only numbers are allowed as constants in an expression, got 'text'",
    ],
    ("code.desc",): [
        "code.desc:1:1: this file has Python code in its preamble (%{ ... %}); code runs only for trusted files: "
        "pass --trust if you trust it, or remove the code",
        "code.desc:6:1: this file has Python code in its functions section (after the last %%); code runs only "
        "for trusted files: pass --trust if you trust it, or remove the code",
    ],
    ("task_door.desc", "models_mismatch.desc"): [
        "models_mismatch.desc:5:42: world state 'door_ajar' is not declared; add it to a '%ws' line in a preamble",
        "models_mismatch.desc:5:42: mmodel 'pinger_sonars' speaks of world state 'door_ajar', which task 'door' "
        "does not have; a module's world states must be a subset of its task's (sec. 6.3)",
        "task_door.desc:5:22: task 'door': module 'finder' has no model; expected an mmodel named 'finder' or "
        "'finder_<sensors>'",
    ],
    ("task_door.desc", "models_overlap.desc"): [
        "models_overlap.desc:13:20: mmodel 'pinger_wide' groups world states {pos_cor, door_open} but mmodel "
        "'pinger_sonars' groups {door_open, door_closed}; each model's world_states must be all the values of one "
        "variable, so these must be equal or disjoint",
        "task_door.desc:5:22: task 'door': module 'finder' has no model; expected an mmodel named 'finder' or "
        "'finder_<sensors>'",
    ],
    # Named twice, a file is read once; cross-file checks wait until every file parses.
    ("tokens.desc", "negative_cost.desc", "tokens.desc"): [
        "tokens.desc:2:19: sensor 'sonars': the number of tokens must be a positive integer, got 0",
        "tokens.desc:3:19: sensor 'camera': the number of tokens must be a positive integer, got 2.5",
    ],
    ("sensors_a.desc", "sensors_b.desc"): [
        "sensors_b.desc:3:8: sensor 'sonars' is described twice (first at sensors_a.desc:2:8)",
    ],
    ("priors.desc",): [
        "priors.desc:11:12: P( door_shut ) is given twice (first at priors.desc:10:40)",
    ],
    ("priors_unknown.desc",): [
        "priors_unknown.desc:10:17: P( door_ajar ): 'door_ajar' is not a world state of task 't' "
        "(expected one of: door_open, door_shut)",
    ],
    ("priors_range.desc",): [
        "priors_range.desc:10:32: P( door_open ) = 1.5 is not a probability; expected a value in [0, 1]",
    ],
}


@pytest.mark.parametrize("files", list(GOLDEN), ids=lambda f: "+".join(f))
def test_broken_files_give_the_golden_messages(files, monkeypatch):
    monkeypatch.chdir(BROKEN)
    with pytest.raises(DescriptionError) as info:
        load(list(files))
    assert str(info.value).splitlines() == GOLDEN[files]


@pytest.mark.parametrize("files", list(GOLDEN), ids=lambda f: "+".join(f))
def test_check_command_exits_2_and_prints_the_same_messages(files, monkeypatch, capsys):
    monkeypatch.chdir(BROKEN)
    assert main(["check", *files]) == 2
    out, err = capsys.readouterr()
    assert out == ""
    assert err.splitlines() == GOLDEN[files]
    assert "Traceback" not in err


def test_code_in_an_untrusted_file_never_runs(monkeypatch, tmp_path):
    source = (BROKEN / "code.desc").read_text()
    path = tmp_path / "code.desc"
    path.write_text(source)
    with pytest.raises(DescriptionError):
        load([path])
    assert main(["check", str(path)]) == 2
    assert not path.with_suffix(".ran").exists()
    # Trusted, the same file runs its code (and so would have written the marker above).
    load([path], trust=True)
    assert path.with_suffix(".ran").read_text() == "code ran"


def test_a_missing_file_and_a_directory_are_bad_input(tmp_path, capsys):
    assert main(["check", str(tmp_path / "nope.desc"), str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert f"{tmp_path / 'nope.desc'}: cannot be read: No such file or directory" in err
    assert f"{tmp_path}: is a directory; expected a description file" in err
