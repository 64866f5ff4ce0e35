"""Whole influence diagrams read back: BIFXML and Hugin NET, ours and pyAgrum's, and what is refused."""

import numpy as np
import pytest

from sensorplan.influence import ChanceVariable, Decision, InfluenceDiagram, UtilityTable, solve
from sensorplan.influence.diagram_io import to_bifxml, to_hugin_net
from sensorplan.influence.diagram_readers import DiagramError, from_bifxml, from_hugin_net
from sensorplan.influence.information import diagram_value, value_of_observing
from support.random_diagrams import random_case


def oil_wildcatter() -> InfluenceDiagram:
    """Raiffa's oil wildcatter: test the ground (10), then drill; the seismic test sounds the oil's structure."""
    oil = ChanceVariable.root("Oil", ("dry", "wet", "soaking"), np.array([0.5, 0.3, 0.2]))
    result = np.zeros((4, 3, 2))  # Result | Oil, Test
    result[:3, :, 0] = np.array([[0.1, 0.3, 0.5], [0.3, 0.4, 0.4], [0.6, 0.3, 0.1]])
    result[3, :, 1] = 1.0
    seismic = ChanceVariable("Result", ("closed", "open", "diffuse", "none"), ("Oil", "Test"), result)
    return InfluenceDiagram(
        [oil, seismic],
        [Decision("Test", ("yes", "no")), Decision("Drill", ("yes", "no"), ("Result",))],
        [UtilityTable("TestCost", ("Test",), np.array([-10.0, 0.0])),
         UtilityTable("Payoff", ("Drill", "Oil"), np.array([[-70.0, 50.0, 200.0], [0.0, 0.0, 0.0]]))])


@pytest.mark.parametrize("write, read", [(to_bifxml, from_bifxml), (to_hugin_net, from_hugin_net)],
                         ids=["bifxml", "net"])
def test_a_hundred_random_diagrams_come_back_with_the_same_meu(write, read):
    for seed in range(100):
        diagram = random_case(seed).diagram
        back = read(write(diagram))
        assert [d.name for d in back.decisions] == [d.name for d in diagram.decisions], seed
        assert solve(back).meu == pytest.approx(solve(diagram).meu, abs=1e-12), seed


@pytest.mark.parametrize("write, read", [(to_bifxml, from_bifxml), (to_hugin_net, from_hugin_net)],
                         ids=["bifxml", "net"])
def test_the_oil_wildcatter_comes_back_worth_22_5(write, read):
    assert solve(oil_wildcatter()).meu == pytest.approx(22.5, abs=1e-12)
    assert solve(read(write(oil_wildcatter()))).meu == pytest.approx(22.5, abs=1e-12)


def test_pyagrums_own_bifxml_of_the_oil_wildcatter_is_read_as_pyagrum_solves_it(tmp_path):
    gum = pytest.importorskip("pyagrum")
    ours = tmp_path / "ours.bifxml"
    ours.write_text(to_bifxml(oil_wildcatter()))
    theirs = gum.loadID(str(ours))
    path = tmp_path / "oil.bifxml"
    theirs.saveBIFXML(str(path))  # as pyAgrum writes it
    inference = gum.ShaferShenoyLIMIDInference(theirs)
    inference.makeInference()
    back = from_bifxml(path.read_text())
    assert solve(back).meu == pytest.approx(inference.MEU()["mean"], abs=1e-9) == pytest.approx(22.5)


def test_the_diagrams_value_of_information_is_the_meu_gained_by_observing():
    value = diagram_value(oil_wildcatter(), {"Oil": 30.0}, delta=1.0)
    assert value.decision == "Test" and value.meu == pytest.approx(22.5)
    # drilling always without a test: 0.5 (-70) + 0.3 (50) + 0.2 (200) = 20; testing first: 22.5
    assert value.options == pytest.approx({"yes": 22.5, "no": 20.0})
    (oil,) = value.observations
    assert oil.node == "Oil" and oil.evsi == pytest.approx(value_of_observing(oil_wildcatter(), ["Oil"]))
    # knowing the oil: drill unless dry, 0.3 x 50 + 0.2 x 200 = 55
    assert oil.evsi == pytest.approx(55 - 22.5) and oil.ratio == pytest.approx(32.5 / 30) and oil.granted
    assert value.evpi == pytest.approx(32.5)


BAD_BIFXML = [
    ("<BIF><NETWORK>", "not well-formed XML"),
    ('<?xml version="1.0"?><!DOCTYPE x [<!ENTITY a "b">]><BIF/>', "declares a document type"),
    ("<FOO/>", "expected <BIF><NETWORK>"),
    ("<BIF><NETWORK><VARIABLE TYPE='nature'><NAME>x</NAME><OUTCOME>a</OUTCOME><OUTCOME>b</OUTCOME></VARIABLE>"
     "<VARIABLE TYPE='decision'><NAME>d</NAME><OUTCOME>p</OUTCOME></VARIABLE>"
     "<VARIABLE TYPE='utility'><NAME>u</NAME><OUTCOME>0</OUTCOME></VARIABLE>"
     "<DEFINITION><FOR>x</FOR><TABLE>0.5 nan</TABLE></DEFINITION><DEFINITION><FOR>d</FOR></DEFINITION>"
     "<DEFINITION><FOR>u</FOR><GIVEN>d</GIVEN><GIVEN>x</GIVEN><TABLE>1 2</TABLE></DEFINITION></NETWORK></BIF>",
     "x's table holds a NaN"),
    ("<BIF><NETWORK><VARIABLE TYPE='nature'><NAME>x</NAME><OUTCOME>a</OUTCOME><OUTCOME>b</OUTCOME></VARIABLE>"
     "<VARIABLE TYPE='utility'><NAME>u</NAME><OUTCOME>0</OUTCOME></VARIABLE>"
     "<DEFINITION><FOR>x</FOR><TABLE>0.5 0.5</TABLE></DEFINITION>"
     "<DEFINITION><FOR>u</FOR><GIVEN>x</GIVEN><TABLE>1 2</TABLE></DEFINITION></NETWORK></BIF>", "has no decision"),
    ("<BIF><NETWORK><VARIABLE TYPE='nature'><NAME>x</NAME><OUTCOME>a</OUTCOME><OUTCOME>b</OUTCOME></VARIABLE>"
     "<DEFINITION><FOR>x</FOR><GIVEN>y</GIVEN><TABLE>0.5 0.5</TABLE></DEFINITION></NETWORK></BIF>",
     "has the parent 'y', which is not a variable"),
    ("<BIF><NETWORK><VARIABLE TYPE='chance'><NAME>x</NAME></VARIABLE></NETWORK></BIF>", "expected nature"),
]


@pytest.mark.parametrize("text, message", BAD_BIFXML)
def test_a_bad_bifxml_is_refused_naming_what_is_wrong(text, message):
    with pytest.raises(DiagramError, match=message):
        from_bifxml(text)


@pytest.mark.parametrize("text, message", [
    ("node x { states = (\"a\" \"b\"); }\npotential (x) { data = (0.5 0.5); }", "has no decision"),
    ("node x { states = (\"a\" \"b\"); ", "expected"),
    ("potential (x) { data = (1); }", "not declared"),
    ("node x { states = " + "(" * 100 + ")" * 100 + "; }", "nested too deeply"),
    ("banana", "unexpected 'banana'"),
    ("node x { states = (\"a\" \"b\"); }\ndecision d { states = (\"p\"); }\nutility u { }\n"
     "potential (x) { data = (0.5 0.5 0.5); }\npotential (d) { }\npotential (u | d x) { data = (1 2); }",
     "x's table has 3 numbers"),
])
def test_a_bad_net_is_refused_naming_what_is_wrong(text, message):
    with pytest.raises(DiagramError, match=message):
        from_hugin_net(text)


def test_voi_reads_a_diagram_file_and_grants_against_delta(tmp_path, capsys):
    import json

    from sensorplan.cli.main import main

    path = tmp_path / "oil.net"
    path.write_text(to_hugin_net(oil_wildcatter()))
    assert main(["voi", str(path), "--cost", "Oil=40", "--delta", "0.5", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["decision"] == "Test" and doc["meu"] == pytest.approx(22.5)
    (oil,) = doc["observations"]
    assert oil["node"] == "Oil" and oil["ratio"] == pytest.approx(32.5 / 40) and oil["granted"] is True
    assert main(["voi", str(path)]) == 0
    assert "EU if always chosen" in capsys.readouterr().out


@pytest.mark.parametrize("argv, message", [
    (["--cost", "Oi=1"], "did you mean Oil?"),
    (["--cost", "Oil=0"], "expected NODE=C with a cost above 0"),
    (["--cost", "Oil=1", "--cost", "Oil=2"], "--cost Oil is given twice"),
    (["--delta", "-1"], "Delta must be a number above 0"),
    (["--task", "t"], "--task: is for description files"),
    (["--cost", "Result=1"], "not a chance node the first decision (Test) could observe"),
])
def test_voi_on_a_diagram_refuses_bad_flags(tmp_path, capsys, argv, message):
    from sensorplan.cli.main import main

    path = tmp_path / "oil.bifxml"
    path.write_text(to_bifxml(oil_wildcatter()))
    assert main(["voi", str(path), *argv]) == 2
    assert message in capsys.readouterr().err


def test_voi_on_a_broken_diagram_file_names_the_file(tmp_path, capsys):
    from sensorplan.cli.main import main

    path = tmp_path / "x.bifxml"
    path.write_text("<BIF><NETWORK>")
    assert main(["voi", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(str(path)) and "not well-formed" in err and "Traceback" not in err


def test_voi_refuses_a_diagram_file_that_is_a_fifo_or_too_large(tmp_path, capsys):
    import os

    from sensorplan.cli.main import main
    from sensorplan.descriptions.networks import MAX_NETWORK_BYTES

    os.mkfifo(tmp_path / "pipe.bifxml")
    assert main(["voi", str(tmp_path / "pipe.bifxml")]) == 2
    assert "FIFO" in capsys.readouterr().err
    with open(tmp_path / "huge.net", "wb") as f:
        f.truncate(MAX_NETWORK_BYTES + 1)
    assert main(["voi", str(tmp_path / "huge.net")]) == 2
    assert "limited to" in capsys.readouterr().err
