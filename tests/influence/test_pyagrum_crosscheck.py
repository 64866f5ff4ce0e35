"""pyAgrum, an independent influence-diagram solver, agrees with ours on random diagrams."""

import pytest

from sensorplan.influence import diagram_evsi, meu, solve, to_influence_diagram
from sensorplan.influence import examples
from support.pyagrum_bridge import pyagrum_meu
from support.random_diagrams import random_case

SEEDS = range(60)


@pytest.mark.parametrize("seed", SEEDS)
def test_meu_and_evsi_agree_with_pyagrum_on_random_diagrams(seed):
    case = random_case(seed)
    d = case.diagram
    assert meu(d) == pytest.approx(pyagrum_meu(d), abs=1e-9)
    informed = d.with_observation([case.report.name], extra=[case.report])
    uninformed = d.with_observation([], extra=[case.report])
    theirs = pyagrum_meu(informed) - pyagrum_meu(uninformed)
    assert diagram_evsi(d, case.report) == pytest.approx(theirs, abs=1e-9)


def test_random_diagrams_cover_several_decisions_and_action_counts():
    cases = [random_case(s).diagram for s in SEEDS]
    assert any(len(d.decisions) == 2 for d in cases)
    assert {len(a.actions) for d in cases for a in d.decisions} == {2, 3, 4}
    assert max(len(d.chance_variables) for d in cases) >= 4


def test_godfather_with_each_informant_agrees_with_pyagrum():
    d = examples.godfather()
    for informant, expected in ((examples.mr_perfect(), 89.2), (examples.mr_loose(), 77.16)):
        informed = d.with_observation([informant.name], extra=[informant])
        assert pyagrum_meu(informed) == pytest.approx(expected, abs=1e-9)
        assert solve(informed).meu == pytest.approx(expected, abs=1e-9)


def test_sensing_problem_as_influence_diagram_agrees_with_pyagrum():
    problem = examples.godfather_problem()
    for observed, expected in (((), 50.0), (("perfect",), 89.2), (("loose",), 77.16)):
        d = to_influence_diagram(problem, observed)
        assert pyagrum_meu(d) == pytest.approx(expected, abs=1e-9)
        assert meu(d) == pytest.approx(expected, abs=1e-9)
