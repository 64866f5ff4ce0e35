"""The pgmpy adapter: queries by variable elimination agree with the numpy joint."""

import itertools

import numpy as np
import pytest

from sensorplan.influence import ChanceNetwork, ChanceVariable
from sensorplan.influence import examples
from support.random_diagrams import random_case


def _marginal_from_joint(net: ChanceNetwork, variables, evidence):
    names = [*net.interventions, *net.variables]
    joint = net.joint()
    index = tuple(net.states(n).index(evidence[n]) if n in evidence else slice(None) for n in names)
    part = joint[index]
    free = [n for n in names if n not in evidence]
    keep = [free.index(v) for v in variables]
    summed = part.sum(axis=tuple(i for i in range(len(free)) if i not in keep))
    kept_order = sorted(keep)
    summed = np.transpose(summed, [kept_order.index(k) for k in keep])
    return summed / summed.sum()


@pytest.mark.parametrize("seed", range(25))
def test_variable_elimination_agrees_with_numpy_joint_to_1e_12(seed):
    net = random_case(seed).diagram.network
    rng = np.random.default_rng(seed)
    for variables in itertools.combinations(net.variables, min(2, len(net.variables))):
        evidence = {d: net.states(d)[rng.integers(net.card(d))] for d in net.interventions}
        others = [v for v in net.variables if v not in variables]
        if others and rng.random() < 0.5:
            chosen = others[0]
            evidence[chosen] = net.states(chosen)[0]
        try:
            ours = net.query(variables, evidence)
        except ValueError:  # evidence of probability zero
            continue
        assert np.max(np.abs(ours - _marginal_from_joint(net, variables, evidence))) < 1e-12


def test_query_of_loose_report_marginalises_table_2_1():
    net = examples.godfather().with_observation(["loose"], extra=[examples.mr_loose()]).network
    assert net.query(["loose"]) == pytest.approx([0.59, 0.41], abs=1e-12)
    posterior = net.query(["mood"], {"loose": "happy"})
    assert posterior == pytest.approx([0.56 / 0.59, 0.03 / 0.59], abs=1e-12)


def test_query_returns_axes_in_the_order_asked():
    net = examples.godfather().network
    a = net.query(["mood", "z"], {"lottery": "family"})
    b = net.query(["z", "mood"], {"lottery": "family"})
    assert np.allclose(a, b.T, atol=1e-15)
    assert a[1, 0] == pytest.approx(0.0)  # bad mood: the family lottery's upper prize is gone


def test_decision_evidence_sets_the_lottery_of_fig_2_2():
    net = examples.two_lotteries().network
    assert net.query(["z"], {"lottery": "a1"}) == pytest.approx([0.5, 0.5])
    assert net.query(["z"], {"lottery": "a2"}) == pytest.approx([0.4, 0.6])


def test_evidence_of_probability_zero_is_refused():
    certain = ChanceVariable("x", ("a", "b"), (), np.array([1.0, 0.0]))
    child = ChanceVariable("y", ("c", "d"), ("x",), np.array([[0.5, 0.5], [0.5, 0.5]]))
    with pytest.raises(ValueError, match="probability zero"):
        ChanceNetwork([certain, child]).query(["y"], {"x": "b"})


def test_unknown_state_in_evidence_is_refused():
    with pytest.raises(ValueError, match="not a state"):
        examples.godfather().network.query(["z"], {"mood": "grumpy"})


@pytest.mark.parametrize(
    "cpt, message",
    [
        (np.array([0.5, 0.6]), "does not sum to 1"),
        (np.array([1.2, -0.2]), ">= 0"),
        (np.array([0.5, 0.25, 0.25]), "rows"),
        (np.array([np.nan, 1.0]), "finite"),
    ],
)
def test_malformed_tables_are_refused(cpt, message):
    with pytest.raises(ValueError, match=message):
        ChanceVariable("x", ("a", "b"), (), cpt)


def test_cycles_and_unknown_parents_are_refused():
    a = ChanceVariable("a", ("0", "1"), ("b",), np.full((2, 2), 0.5))
    b = ChanceVariable("b", ("0", "1"), ("a",), np.full((2, 2), 0.5))
    with pytest.raises(ValueError, match="cycle"):
        ChanceNetwork([a, b])
    with pytest.raises(ValueError, match="unknown parent"):
        ChanceNetwork([a])


def test_pgmpy_model_is_a_valid_network_with_decisions_as_roots():
    model = examples.godfather().network.to_pgmpy()
    assert model.check_model()
    assert set(model.get_parents("z")) == {"mood", "lottery"}
    assert model.get_cpds("lottery").values.tolist() == [0.5, 0.5]


def test_vectorised_evsi_agrees_with_evsi_from_pgmpy_queries_to_1e_12():
    from sensorplan.influence import assess_all, to_influence_diagram, values

    problem = examples.godfather_problem()
    utility = problem.utilities["mood"]
    for a in assess_all(problem):
        net = to_influence_diagram(problem, [a.name]).network
        p_x = net.query([a.name])  # P(x) by variable elimination
        informed = sum(
            p_x[j] * values.report_values(net.query(["mood"], {a.name: x})[None], utility)[0]  # P(z | x)
            for j, x in enumerate(net.states(a.name))
        )
        baseline = values.eu_uninformed(net.query(["mood"]), utility)  # P(z)
        assert abs(a.evsi - (informed - baseline)) < 1e-12


def test_evidence_impossible_under_the_decision_taken_is_refused_and_possible_under_another():
    """x is surely a after p; seeing b after p is impossible, though pgmpy would answer from y's table alone."""
    x = ChanceVariable("x", ("a", "b"), ("d",), np.array([[1.0, 0.5], [0.0, 0.5]]))
    y = ChanceVariable("y", ("c", "e"), ("x",), np.array([[0.9, 0.2], [0.1, 0.8]]))
    net = ChanceNetwork([x, y], {"d": ("p", "q")})
    with pytest.raises(ValueError, match="probability zero"):
        net.query(["y"], {"d": "p", "x": "b"})
    assert net.query(["y"], {"d": "q", "x": "b"}) == pytest.approx([0.2, 0.8])
    assert net.query(["y"], {"d": "p"}) == pytest.approx([0.9, 0.1])
    assert net.parents("y") == ("x",) and net.parents("d") == ()
