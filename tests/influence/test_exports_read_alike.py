"""Other tools read our exports as we solve them: the no-forgetting arcs are written out."""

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
