"""Other tools read our exports as we solve them: the no-forgetting arcs are written out."""

import re

import pytest

from sensorplan.cli.main import main
from sensorplan.influence import solve
from sensorplan.influence.diagram_io import SUFFIXES, to_bifxml
from support.random_diagrams import random_case

gum = pytest.importorskip("pyagrum")


def multi_decision_cases(count):
    seed = 0
    while count:
        case = random_case(seed)
        seed += 1
        if len(case.diagram.decisions) >= 2:
            count -= 1
            yield case


def test_pyagrums_default_reading_of_128_multi_decision_diagrams_gives_our_meu(tmp_path):
    for k, case in enumerate(multi_decision_cases(128)):
        path = tmp_path / f"d{k}.bifxml"
        path.write_text(to_bifxml(case.diagram))
        inference = gum.ShaferShenoyLIMIDInference(gum.loadID(str(path)))  # no no-forgetting assumption asked for
        inference.makeInference()
        assert inference.MEU()["mean"] == pytest.approx(solve(case.diagram).meu, abs=1e-9), k


def test_a_later_decision_lists_every_earlier_observation_and_decision():
    case = next(c for c in multi_decision_cases(50) if c.diagram.decisions[0].observes)
    text = to_bifxml(case.diagram)
    first, second = case.diagram.decisions[:2]
    block = text.split(f"<DEFINITION>\n\t<FOR>{second.name}</FOR>")[1].split("</DEFINITION>")[0]
    for name in (*first.observes, first.name):
        assert f"<GIVEN>{name}</GIVEN>" in block


@pytest.mark.parametrize("fmt", sorted(SUFFIXES))
def test_an_export_file_named_as_its_readers_do_not_want_is_refused_with_the_name_to_use(tmp_path, capsys, fmt):
    path = tmp_path / "diagram.txt"
    from sensorplan.descriptions.loader import library_files

    code = main(["export", *map(str, library_files("lottery")), "--task", "lottery", "--format", fmt, "-o", str(path)])
    err = capsys.readouterr().err
    assert code == 2 and not path.exists()
    assert f"the readers of {fmt} want a file ending in {SUFFIXES[fmt][0]}" in err
    from sensorplan.descriptions.errors import shown

    assert shown(str(tmp_path / f"diagram{SUFFIXES[fmt][0]}")) in err


def test_the_night_door_exported_as_bifxml_is_solved_by_pyagrum_as_by_us(tmp_path, capsys):
    from sensorplan.descriptions.compile import State, compile_task, model_action
    from sensorplan.descriptions.loader import library_files, load_library
    from sensorplan.influence.sensing import to_influence_diagram as network_diagram

    path = tmp_path / "night.bifxml"
    files = [str(p) for p in library_files("night_door")]
    assert main(["export", *files, "--task", "night_door", "--format", "id-bifxml", "--request",
                 "clock_watch:lights=1", "-o", str(path)]) == 0
    inference = gum.ShaferShenoyLIMIDInference(gum.loadID(str(path)))
    inference.makeInference()
    d = load_library("night_door")
    compiled = compile_task(d, "night_door", State())
    problem = compiled.problem.with_sensing([model_action(d, compiled, m.name) for m in d.models_for(d.task("night_door"))])
    assert inference.MEU()["mean"] == pytest.approx(solve(network_diagram(problem, ["clock_watch"])).meu, abs=1e-9)


def test_the_bifxml_export_is_strict_xml_with_every_variable_typed_and_defined():
    """Read by Python's own strict parser: no stray text anywhere, one VARIABLE and one DEFINITION each."""
    import xml.etree.ElementTree as ET

    from sensorplan.influence import examples

    diagram = examples.godfather()
    text = to_bifxml(diagram, name="godfather & co")
    assert text.startswith('<?xml version="1.0" encoding="UTF-8"?>\n<BIF VERSION="0.3">\n') and text.endswith(
        "</BIF>\n")
    root = ET.fromstring(text.encode())
    assert (root.tag, root.attrib) == ("BIF", {"VERSION": "0.3"})
    for element in root.iter():
        assert not (element.text or "").strip() or element.tag in {"NAME", "OUTCOME", "FOR", "GIVEN", "TABLE"}
        assert not (element.tail or "").strip(), element.tag
    (network,) = root
    assert network.tag == "NETWORK" and network.find("NAME").text == "godfather & co"
    kinds = {v.find("NAME").text: v.attrib["TYPE"] for v in network.iter("VARIABLE")}
    expected = {**{v: "nature" for v in diagram.chance_variables}, **{d.name: "decision" for d in diagram.decisions},
                **{u.name: "utility" for u in diagram.utilities}}
    assert kinds == expected
    for v in network.iter("VARIABLE"):
        name, outcomes = v.find("NAME").text, [o.text for o in v.iter("OUTCOME")]
        if kinds[name] == "nature":
            assert outcomes == list(diagram.network.states(name))
        elif kinds[name] == "utility":
            assert outcomes == ["0"]
    assert sorted(d.find("FOR").text for d in network.iter("DEFINITION")) == sorted(expected)
    prize = next(d for d in network.iter("DEFINITION") if d.find("FOR").text == "prize")
    assert [g.text for g in prize.iter("GIVEN")] == ["lottery", "z"]
    assert [float(x) for x in prize.find("TABLE").text.split()] == diagram.utilities[0].table.ravel().tolist()


def test_each_export_format_is_written_by_its_own_writer():
    from sensorplan.influence import examples
    from sensorplan.influence.diagram_io import FORMATS, bn_text, diagram_text, to_hugin_net

    diagram = examples.godfather()
    assert diagram_text(diagram, "id-bifxml") == to_bifxml(diagram, "sensorplan")
    assert diagram_text(diagram, "id-bifxml", "mine") == to_bifxml(diagram, "mine")
    assert diagram_text(diagram, "id-net") == to_hugin_net(diagram)
    def laid_out(text):  # pgmpy's XDSL writer places the nodes anew each time
        return re.sub(r"<position>[^<]*</position>", "<position/>", text)

    for fmt in set(FORMATS) - {"id-bifxml", "id-net"}:
        assert laid_out(diagram_text(diagram, fmt)) == laid_out(bn_text(diagram.network, fmt)), fmt
    assert len({laid_out(diagram_text(diagram, fmt)) for fmt in FORMATS}) == len(FORMATS)


GODFATHER_NET = (  # fig. 2.6 as Hugin's NET: potential (child | parents), data nested slowest parent first
    'net\n'
    '{\n'
    '}\n'
    '\n'
    'node mood\n'
    '{\n'
    '    label = "mood";\n'
    '    states = ("good" "bad");\n'
    '}\n'
    '\n'
    'node z\n'
    '{\n'
    '    label = "z";\n'
    '    states = ("upper" "lower");\n'
    '}\n'
    '\n'
    'decision lottery\n'
    '{\n'
    '    label = "lottery";\n'
    '    states = ("state" "family");\n'
    '}\n'
    '\n'
    'utility prize\n'
    '{\n'
    '    label = "prize";\n'
    '}\n'
    '\n'
    'potential (mood)\n'
    '{\n'
    '    data = (0.7 0.3);\n'
    '}\n'
    '\n'
    'potential (z | mood lottery)\n'
    '{\n'
    '    data = (((0.5 0.5)\n'
    '             (0.4 0.6))\n'
    '            ((0.5 0.5)\n'
    '             (0.0 1.0)));\n'
    '}\n'
    '\n'
    'potential (lottery)\n'
    '{\n'
    '}\n'
    '\n'
    'potential (prize | lottery z)\n'
    '{\n'
    '    data = ((90.0 10.0)\n'
    '            (400.0 -90.0));\n'
    '}\n'
)


def test_the_godfather_in_hugins_net_format_reads_as_the_papers_tables():
    """The tables of figs. 2.5-2.6: P(z | mood, lottery), with the family lottery's upper prize gone in a bad
    mood, and the prizes less the tickets, U(state) = (90, 10) and U(family) = (400, -90)."""
    from sensorplan.influence import examples
    from sensorplan.influence.diagram_io import diagram_text, to_hugin_net

    assert to_hugin_net(examples.godfather()) == GODFATHER_NET
    assert diagram_text(examples.godfather(), "id-net") == GODFATHER_NET


def test_an_unknown_network_format_is_refused_naming_the_formats():
    from sensorplan.influence import examples
    from sensorplan.influence.diagram_io import BN_FORMATS, bn_text

    with pytest.raises(ValueError) as refused:
        bn_text(examples.godfather().network, "hugin")
    assert str(refused.value) == f"unknown network format 'hugin'; expected one of {BN_FORMATS}"


def _clashing_problem():
    """A problem whose names would clash in a diagram: a variable named like the decision, one named like
    another's utility node, and a report named like a variable."""
    import numpy as np

    from sensorplan.influence.sensing import ChanceVariable, SensingProblem, SensoryAction

    variables = (ChanceVariable.root("door", ("open", "shut"), np.array([0.6, 0.4])),
                 ChanceVariable.root("U_door", ("hi", "lo"), np.array([0.3, 0.7])),
                 ChanceVariable.root("actuator_action", ("p", "q"), np.array([0.5, 0.5])))
    utilities = {"door": np.array([[10.0, -5.0], [0.0, 0.0]]), "U_door": np.array([[1.0, 0.0], [0.0, 2.0]]),
                 "actuator_action": np.array([[0.0, 3.0], [1.0, 0.0]])}
    sensing = (SensoryAction("door", "door", ("saw_open", "saw_shut"), np.array([[0.9, 0.2], [0.1, 0.8]])),)
    return SensingProblem(variables=variables, actions=("go", "stay"), utilities=utilities, sensing=sensing)


def test_names_that_would_clash_make_distinct_nodes_that_every_reader_takes(tmp_path):
    from sensorplan.influence import solve, to_influence_diagram
    from sensorplan.influence.diagram_io import diagram_text

    diagram = to_influence_diagram(_clashing_problem(), ["door"])
    names = [*diagram.chance_variables, *(d.name for d in diagram.decisions), *(u.name for u in diagram.utilities)]
    assert len(set(names)) == len(names) and "door_" in names and "actuator_action_" in names
    assert diagram.decisions[0].observes == ("door_",)
    path = tmp_path / "clash.bifxml"
    path.write_text(diagram_text(diagram, "id-bifxml"))
    inference = gum.ShaferShenoyLIMIDInference(gum.loadID(str(path)))
    inference.makeInference()
    assert inference.MEU()["mean"] == pytest.approx(solve(diagram).meu, abs=1e-9)
    for fmt, ending in (("xmlbif", ".bifxml"), ("bif", ".bif"), ("xdsl", ".xdsl"), ("net", ".net")):
        target = tmp_path / f"chance{ending}"
        target.write_text(diagram_text(diagram, fmt))
        bn = gum.loadBN(str(target))
        assert set(bn.names()) == set(diagram.chance_variables), fmt


def test_xmlbif_may_be_written_as_bifxml_the_name_pyagrum_reads(tmp_path, capsys):
    from sensorplan.descriptions.loader import library_files

    path = tmp_path / "lottery.bifxml"
    code = main(["export", *map(str, library_files("lottery")), "--task", "lottery", "--format", "xmlbif", "-o",
                 str(path)])
    assert code == 0 and gum.loadBN(str(path)).size() >= 1
