"""The parser reads the paper's three file kinds and keeps every place."""

from pathlib import Path

import pytest

from sensorplan.descriptions.code import library_root
from sensorplan.descriptions.errors import DescriptionError
from sensorplan.descriptions.loader import load, load_library
from sensorplan.descriptions.parser import parse_text

LIBRARY_FILES = sorted(library_root().glob("*/*.desc"))

APPENDIX_A3 = '''
%{

#include <stdio.h>
#include <vwelox.h>

#define FALSE 0
#define TRUE 1

%}

%r shut up pos_ok pos_bad

%%

mmodel "betaest_linestriper" {
    reports { shut up }
    world_states { door_closed door_open }
    probs {
        P( shut | door_closed ) = "Pbetaest(door_closed)"
        P( up | door_closed ) = "1 - Pbetaest(door_closed)"
        P( shut | door_open ) = "Pbetaest(door_open)"
        P( up | door_open ) = "1 - Pbetaest(door_open)"
    }
}

%%

/* the C functions of A.3 are kept here as raw text */
static float Pbetaest(ws)
'''


def test_every_library_file_parses():
    assert {p.parent.name for p in LIBRARY_FILES} == {"clinic", "door", "door_bag", "factory", "lottery", "night_door"}
    for path in LIBRARY_FILES:
        f = parse_text(path.read_text(), str(path))
        assert f.sensors or f.tasks or f.models


@pytest.mark.parametrize("kind", ["clinic", "door", "door_bag", "factory", "lottery"])
def test_every_library_set_validates(kind):
    d = load_library(kind)
    assert d.tasks and d.models and d.sensors


def test_appendix_a3_as_printed_parses_with_its_c_code_kept_as_text():
    f = parse_text(APPENDIX_A3, "a3.desc")
    (m,) = f.models
    assert m.name == "betaest_linestriper"
    assert m.report_names() == ("shut", "up") and m.state_names() == ("door_closed", "door_open")
    assert m.probs[("up", "door_open")].source == "1 - Pbetaest(door_open)"
    assert [n.text for n in f.declarations.reports] == ["shut", "up", "pos_ok", "pos_bad"]
    assert "#include <vwelox.h>" in f.preamble.text
    assert "static float Pbetaest(ws)" in f.functions.text
    assert str(m.probs[("shut", "door_closed")].where) == "a3.desc:20:36"
    assert str(m.where) == "a3.desc:16:8"


def test_whitespace_is_free_and_comments_are_ignored():
    compact = '%aa go abort%ws z1 z2%%task"t"{modules{m}actuator_actions{go abort}world_states{z1 z2}' \
              'delta="1"utilities{U(go,z1)="1"U(go,z2)="0"U(abort,z1)="0"U(abort,z2)="1"}}'
    spread = compact.replace("{", " {\n  # a comment, even with %% or U( x , y ) in it\n ").replace("}", "\n}  # done\n")
    a, b = parse_text(compact, "a.desc").tasks[0], parse_text(spread, "b.desc").tasks[0]
    assert a.utilities.keys() == b.utilities.keys()
    assert a.state_names() == b.state_names() == ("z1", "z2")


def test_comma_and_bar_both_separate_report_and_state():
    text = '%%mmodel "m" { reports { x y } world_states { z } probs { P( x , z ) = "0.3" P( y | z ) = "0.7" } }'
    probs = parse_text(text, "m.desc").models[0].probs
    assert set(probs) == {("x", "z"), ("y", "z")}


def test_priors_block_is_read():
    text = ('%%task "t" { modules { m } actuator_actions { a } world_states { z1 z2 } delta = "1" '
            'utilities { U( a , z1 ) = "1" U( a , z2 ) = "2" } priors { P( z1 ) = "0.2" P( z2 ) = "0.8" } }')
    t = parse_text(text, "t.desc").tasks[0]
    assert {z: e.source for z, e in t.priors.items()} == {"z1": "0.2", "z2": "0.8"}


def test_a_percent_sign_inside_the_functions_section_does_not_end_it():
    text = '%% sensor "s" { 1 "f(stime)" }\n%%\ndef f(t):\n    return t % 7  # %% is text here\n'
    f = parse_text(text, "s.desc")
    assert "return t % 7" in f.functions.text and str(f.functions.where) == "s.desc:2:1"


def test_trusted_functions_are_callable_from_expressions(tmp_path):
    path = tmp_path / "s.desc"
    path.write_text('%% sensor "s" { 2 "double(stime)" }\n%%\ndef double(t):\n    return 2 * t\n')
    d = load([path], trust=True)
    assert d.sensors["s"].cost.evaluate({"stime": 3.0}) == 6.0
    with pytest.raises(DescriptionError, match="pass --trust"):
        load([path])


def test_errors_in_trusted_code_point_at_the_file_line(tmp_path):
    path = tmp_path / "s.desc"
    path.write_text('%% sensor "s" { 2 "stime" }\n%%\n\ndef broken(:\n    pass\n')
    with pytest.raises(DescriptionError) as info:
        load([path], trust=True)
    assert str(info.value).startswith(f"{path}:4:")
    assert "Python syntax error" in str(info.value)


def test_library_files_are_trusted_and_copies_elsewhere_are_not(tmp_path):
    source = library_root() / "door" / "sensors.desc"
    copy = tmp_path / "sensors.desc"
    copy.write_text(source.read_text())
    assert load([source]).sensors["sonars"].tokens == 1
    with pytest.raises(DescriptionError, match="code runs only for trusted files"):
        load([copy])
    assert Path(source).is_file()


MODEL_WITH_ASKS = '''%r a b
%ws x y
%%
sensor "sonars" { 2 "stime" }
sensor "vehicle" { 1 "stime" }
mmodel "m_sonars" {
    reports { a b }
    world_states { x y }
    asks { ASKS }
    probs { P( a | x ) = "0.9" P( b | x ) = "0.1" P( a | y ) = "0.2" P( b | y ) = "0.8" }
}
'''


def test_a_model_says_what_its_module_asks_for_in_the_order_written():
    f = parse_text(MODEL_WITH_ASKS.replace("ASKS", "vehicle = 100 + sonars = 0.5"), "m.desc")
    (model,) = f.models
    assert [(n.text, t, str(n.where)) for n, t in model.asks] == [("vehicle", 100.0, "m.desc:9:12"),
                                                                  ("sonars", 0.5, "m.desc:9:28")]
    request = model.default_request()
    assert request.model == "m_sonars" and list(request.times.items()) == [("vehicle", 100.0), ("sonars", 0.5)]
    assert parse_text(MODEL_WITH_ASKS.replace("    asks { ASKS }\n", ""), "m.desc").models[0].default_request() \
        is None


@pytest.mark.parametrize("asks, message", [
    ("", "m.desc:6:8: mmodel 'm_sonars': 'asks { }' names no sensor; write e.g. asks { sonars = 1 }"),
    ("sonars = 0", "m.desc:9:21: mmodel 'm_sonars': sonars asked for 0 seconds; give a number of seconds above 0 "
                   "and at most 86400"),
    ("sonars = -2", "m.desc:9:21: mmodel 'm_sonars': sonars asked for -2 seconds; give a number of seconds above 0 "
                    "and at most 86400"),
    ("sonars = 1e999", "m.desc:9:21: mmodel 'm_sonars': sonars asked for 1e999 seconds; give a number of seconds "
                       "above 0 and at most 86400"),
    ("sonars = 90000", "m.desc:9:21: mmodel 'm_sonars': sonars asked for 90000 seconds; give a number of seconds "
                       "above 0 and at most 86400"),
    ("sonars = 1 + sonars = 2", "m.desc:9:25: mmodel 'm_sonars': sensor 'sonars' is asked for twice (first at "
                                "m.desc:9:12)"),
    ("sonar = 1", "m.desc:9:12: mmodel 'm_sonars': asks for sensor 'sonar', which no file describes; did you mean "
                  "sonars? (sensors: sonars, vehicle)"),
])
def test_a_bad_asks_is_refused_at_its_place(tmp_path, asks, message):
    path = tmp_path / "m.desc"
    path.write_text(MODEL_WITH_ASKS.replace("ASKS", asks))
    with pytest.raises(DescriptionError) as refused:
        load([path])
    assert str(refused.value).replace(str(tmp_path) + "/", "") == message


def test_a_second_asks_block_is_refused():
    text = MODEL_WITH_ASKS.replace("ASKS", "sonars = 1").replace("    probs", "    asks { vehicle = 2 }\n    probs")
    with pytest.raises(DescriptionError, match=r"m.desc:10:12: mmodel .m_sonars.: a second .asks. block \(the first is at m.desc:9:12\)"):
        parse_text(text, "m.desc")


def test_a_model_says_what_its_work_does_to_the_state_variables_in_the_order_written(tmp_path):
    text = MODEL_WITH_ASKS.replace("ASKS", "sonars = 1").replace(
        "    probs", '    effects { uncertainty = "0.5 * uncertainty" heading = "heading + 1" }\n    probs')
    (tmp_path / "m.desc").write_text(text)
    (model,) = load([tmp_path / "m.desc"]).models.values()
    assert [(n.text, str(n.where).replace(str(tmp_path) + "/", "")) for n, _ in model.effects] == [
        ("uncertainty", "m.desc:10:15"), ("heading", "m.desc:10:49")]
    assert [e.evaluate_in({"uncertainty": 0.4, "heading": 2.0}) for _, e in model.effects] == [0.2, 3.0]
    assert parse_text(MODEL_WITH_ASKS.replace("ASKS", "sonars = 1"), "m.desc").models[0].effects == ()


@pytest.mark.parametrize("effects, message", [
    ('u = "1" u = "2"', "m.desc:10:23: mmodel 'm_sonars': the effect on 'u' is given twice (first at m.desc:10:15)"),
    ('x = "1"', "m.desc:10:15: mmodel 'm_sonars': effects: 'x' is a world state, not a state variable"),
    ('a = "1"', "m.desc:10:15: mmodel 'm_sonars': effects: 'a' is a report, not a state variable"),
    ('u = "prob(x)"', "m.desc:10:20: mmodel 'm_sonars': the effect on 'u' reads a belief (prob); an effect is "
                      "computed from the state variables only"),
    ('u = "__import__(\'os\')"', "m.desc:10:20: "),
    ('u = "1 +"', "m.desc:10:20: "),
])
def test_a_bad_effect_is_refused_at_its_place(tmp_path, effects, message):
    path = tmp_path / "m.desc"
    path.write_text(MODEL_WITH_ASKS.replace("ASKS", "sonars = 1").replace(
        "    probs", f"    effects {{ {effects} }}\n    probs"))
    with pytest.raises(DescriptionError) as refused:
        load([path])
    assert str(refused.value).replace(str(tmp_path) + "/", "").startswith(message), str(refused.value)
