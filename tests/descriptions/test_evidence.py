"""Hard and virtual evidence on any variable: the findings, P(e) by the chain rule, and what is refused."""

import itertools

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from sensorplan.descriptions.compile import State, compile_task, with_evidence
from sensorplan.descriptions.errors import DescriptionError, Given
from sensorplan.descriptions.evidence import UnknownState, hard_evidence, virtual_evidence
from sensorplan.descriptions.loader import load_library
from sensorplan.influence import engines

D = load_library("night_door")
GROUPING = D.variables(D.task("night_door"))


def _enumerated(problem, findings):
    """P(e) and P(z_v | e) of every variable by summing the whole joint, independently of any engine."""
    world = problem.variables
    index = {v.name: i for i, v in enumerate(world)}
    total, marginals = 0.0, {v.name: np.zeros(v.card) for v in world}
    for combo in itertools.product(*(range(v.card) for v in world)):
        p = 1.0
        for v in world:
            p *= v.cpt[(combo[index[v.name]], *(combo[index[q]] for q in v.parents))]
        for f in findings:
            p *= f.likelihood[tuple(combo[index[n]] for n in f.variables)]
        total += p
        for v in world:
            marginals[v.name][combo[index[v.name]]] += p
    return total, {n: m / total for n, m in marginals.items()} if total > 0 else {}


def test_hard_evidence_is_one_in_its_state_and_zero_elsewhere():
    f = hard_evidence(GROUPING, "night_door", "time", "is_day")
    assert f.variables == ("time",) and f.likelihood.tolist() == [0.0, 1.0]


def test_unknown_variables_and_states_are_refused_with_the_nearest_name():
    with pytest.raises(UnknownState, match="did you mean time"):
        hard_evidence(GROUPING, "night_door", "tme", "is_day")
    with pytest.raises(UnknownState, match="did you mean is_day"):
        hard_evidence(GROUPING, "night_door", "time", "is_dya")
    with pytest.raises(UnknownState, match="'is_day' is a state of time: write time=is_day"):
        hard_evidence(GROUPING, "night_door", "is_day", "is_day")


@pytest.mark.parametrize("weights, message", [
    ([("door_open", 1.5)], "in \\[0, 1\\]"),
    ([("door_open", float("nan"))], "in \\[0, 1\\]"),
    ([("door_open", -0.1)], "in \\[0, 1\\]"),
    ([("door_open", 0.0), ("door_closed", 0.0)], "every likelihood is 0"),
    ([("door_open", 0.5), ("door_open", 0.5)], "given twice"),
    ([("door_opn", 0.5)], "did you mean door_open"),
])
def test_bad_likelihoods_are_refused(weights, message):
    with pytest.raises(UnknownState, match=message):
        virtual_evidence(GROUPING, "night_door", "door", weights)


def test_the_evidence_probability_is_the_chain_rule_of_p_e():
    seen = hard_evidence(GROUPING, "night_door", "door", "door_open")
    problem = compile_task(D, "night_door").problem.with_findings(seen)
    # P(open) = P(night) 0.2 + P(day) 0.75, with P(night) = 0.35
    assert engines.evidence_probability(problem) == pytest.approx(0.35 * 0.2 + 0.65 * 0.75, abs=1e-15)
    assert engines.beliefs(problem)["time"][0] == pytest.approx(0.35 * 0.2 / 0.5575, abs=1e-15)


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(0.0, 1.0), min_size=2, max_size=2).filter(any),
       st.lists(st.floats(0.0, 1.0), min_size=2, max_size=2).filter(any),
       st.sampled_from(["fast", "pgmpy"]))
def test_p_e_and_posteriors_match_enumeration_on_every_engine(door, time, engine):
    findings = [virtual_evidence(GROUPING, "night_door", "door", list(zip(("door_open", "door_closed"), door))),
                virtual_evidence(GROUPING, "night_door", "time", list(zip(("is_night", "is_day"), time)))]
    bare = compile_task(D, "night_door").problem
    total, marginals = _enumerated(bare, findings)
    problem = bare.with_findings(*findings)
    if total < 1e-12:
        return
    assert engines.evidence_probability(problem, engine) == pytest.approx(total, rel=1e-9, abs=1e-15)
    got = engines.beliefs(problem, engine)
    for name, expected in marginals.items():
        np.testing.assert_allclose(got[name], expected, rtol=1e-9, atol=1e-12)


def test_impossible_evidence_is_refused_naming_the_item_that_made_it_so():
    first = hard_evidence(GROUPING, "night_door", "door", "door_open")
    second = virtual_evidence(GROUPING, "night_door", "door", [("door_closed", 1.0)])
    with pytest.raises(DescriptionError) as caught:
        with_evidence(D, "night_door", State(), [(Given.EVIDENCE, first), (Given.LIKELIHOOD, second)])
    (problem,) = caught.value.problems
    assert problem.where is Given.LIKELIHOOD and "P(e) = 0" in problem.message


def test_evidence_changes_the_value_of_information_as_a_report_would():
    seen = hard_evidence(GROUPING, "night_door", "time", "is_night")
    after = with_evidence(D, "night_door", State(), [(Given.EVIDENCE, seen)])
    # the clock watch tells of the time, which is known now: its report is worth nothing
    from sensorplan.descriptions.model import Request
    request = Request("clock_watch", {"lights": 1.0})
    assert engines.assess(compile_task(D, "night_door", after, [request]).problem, request.label()).evsi == 0.0
