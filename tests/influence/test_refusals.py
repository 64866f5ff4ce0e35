"""The Python API refuses nonsense at construction, and a useless sensor is worth exactly 0."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sensorplan.influence import ChanceVariable, SensingProblem, SensoryAction, assess
from sensorplan.influence.values import evsi, evsi_batch

BAD = [math.nan, math.inf, -math.inf]


@pytest.mark.parametrize("bad", BAD)
def test_a_prior_with_nan_or_inf_is_refused(bad):
    with pytest.raises(ValueError, match="variable 'mood': the prior has a NaN or infinite entry"):
        ChanceVariable.root("mood", ("good", "bad"), np.array([bad, 0.3]))


@pytest.mark.parametrize("bad", BAD)
def test_utilities_costs_likelihoods_and_delta_with_nan_or_inf_are_refused(bad):
    mood = ChanceVariable.root("mood", ("good", "bad"), np.array([0.7, 0.3]))
    good = np.array([[50.0, 50.0], [106.0, -90.0]])
    with pytest.raises(ValueError, match="variable 'mood': the utilities have a NaN or infinite entry"):
        SensingProblem((mood,), ("L1", "L2"), {"mood": np.array([[bad, 50.0], [106.0, -90.0]])})
    with pytest.raises(ValueError, match="delta must be a finite number"):
        SensingProblem((mood,), ("L1", "L2"), {"mood": good}, delta=bad)
    with pytest.raises(ValueError, match="sensory action 'loose': the costs must be finite numbers"):
        SensoryAction("loose", "mood", ("happy", "angry"), np.array([[0.8, 0.1], [0.2, 0.9]]), (bad,))
    with pytest.raises(ValueError, match="sensory action 'loose': the likelihood has a NaN or infinite entry"):
        SensoryAction("loose", "mood", ("happy", "angry"), np.array([[bad, 0.1], [0.2, 0.9]]))


def test_a_useless_sensor_is_worth_exactly_zero_at_any_utility_scale():
    prior = np.array([0.3, 0.7])
    useless = np.array([[0.4, 0.4], [0.6, 0.6]])
    utility = np.array([[1.3e12, -7.1e11], [-2.2e12, 9.9e11]])
    assert evsi(prior, useless, utility) == 0.0
    mood = ChanceVariable.root("mood", ("good", "bad"), prior)
    problem = SensingProblem((mood,), ("a", "b"), {"mood": utility},
                             (SensoryAction("useless", "mood", ("x", "y"), useless),))
    assert assess(problem, "useless").evsi == 0.0


@settings(max_examples=200, deadline=None)
@given(p=st.floats(0.01, 0.99), column=st.floats(0.0, 1.0), scale=st.sampled_from([1e-6, 1.0, 1e6, 1e12, 1e15]),
       u=st.lists(st.floats(-1.0, 1.0), min_size=4, max_size=4))
def test_a_report_independent_of_the_state_is_worth_exactly_zero(p, column, scale, u):
    likelihood = np.array([[column, column], [1 - column, 1 - column]])
    utility = scale * np.array(u).reshape(2, 2)
    assert evsi_batch(np.array([p, 1 - p]), likelihood[None], utility)[0] == 0.0


def test_an_informative_sensor_keeps_its_value():
    prior = np.array([0.7, 0.3])
    loose = np.array([[0.8, 0.1], [0.2, 0.9]])
    utility = 1e12 * np.array([[50.0, 50.0], [106.0, -90.0]])
    assert evsi(prior, loose, utility) == pytest.approx(27.16e12)


def test_a_refusal_for_size_names_what_over_which_variables_how_much_and_the_limit():
    from sensorplan.influence import TooLarge, decision_tree, to_influence_diagram
    from sensorplan.influence.limits import MAX_TREE_NODES, check_size

    with pytest.raises(TooLarge) as refused:
        check_size("the joint EVPI", [f"v{i}" for i in range(8)], 300, 256)
    assert str(refused.value) == "the joint EVPI over v0, v1, v2, v3, v4, v5, v6, v7 needs 300 table entries; " \
                                 "the limit is 256"
    assert (refused.value.names, refused.value.size, refused.value.limit) == (tuple(f"v{i}" for i in range(8)),
                                                                              300, 256)
    with pytest.raises(TooLarge) as refused:
        check_size("the joint EVPI", [f"v{i}" for i in range(9)], 300, 256)
    assert str(refused.value) == ("the joint EVPI over v0, v1, v2, v3, v4, v5, v6, v7, ... (9 variables) needs 300 "
                                  "table entries; the limit is 256")
    check_size("the joint EVPI", ["v0"], 256, 256)  # at the limit: allowed

    variables = tuple(ChanceVariable.root(f"v{i}", ("a", "b"), np.array([0.5, 0.5])) for i in range(15))
    problem = SensingProblem(variables, ("go", "abort"), {v.name: np.array([[1.0, -1.0], [0.0, 0.0]])
                                                          for v in variables})
    diagram = to_influence_diagram(problem)
    names = [d.name for d in diagram.decisions] + list(diagram.chance_variables)
    with pytest.raises(TooLarge) as refused:
        decision_tree(diagram)  # 2 actions x 2^15 states: twice 65,536 nodes
    assert str(refused.value) == (f"the decision tree over {', '.join(names[:8])}, ... (16 variables) needs "
                                  f"131072 nodes; the limit is {MAX_TREE_NODES}")


def test_an_unknown_figure_is_refused_naming_the_figures_there_are():
    from sensorplan.influence import examples

    with pytest.raises(KeyError) as refused:
        examples.figure_tree("9.9")
    assert refused.value.args[0] == "no tree for fig. 9.9; choose from 2.2, 2.3, 2.4, 2.5, 2.6, 2.7"


def test_a_joint_belief_too_large_for_the_fast_engine_is_refused_by_name():
    from sensorplan.influence import TooLarge
    from sensorplan.influence.engines import posterior
    from sensorplan.influence.limits import MAX_TABLE_ENTRIES

    variables = tuple(ChanceVariable.root(f"v{i}", ("a", "b"), np.array([0.5, 0.5])) for i in range(30))
    problem = SensingProblem(variables, ("go", "abort"), {})
    with pytest.raises(TooLarge) as refused:
        posterior(problem, [v.name for v in variables], "fast")
    assert str(refused.value) == (f"the joint belief over v0, v1, v2, v3, v4, v5, v6, v7, ... (30 variables) needs "
                                  f"{2 ** 30} table entries; the limit is {MAX_TABLE_ENTRIES}")
    assert posterior(problem, ["v0", "v1"], "fast").tolist() == [[0.25, 0.25], [0.25, 0.25]]


def test_a_sensory_action_with_no_sensor_costs_nothing_under_either_rule():
    from sensorplan.influence.values import CostRule

    mood = ChanceVariable.root("mood", ("good", "bad"), np.array([0.7, 0.3]))
    free = SensoryAction("free", "mood", ("x", "y"), np.eye(2), ())
    for rule in CostRule:
        problem = SensingProblem((mood,), ("L1", "L2"), {}, (free,), cost_rule=rule)
        assert problem.action_costs().tolist() == [0.0] and problem.action_cost("free") == 0.0


def test_the_fast_engine_refuses_a_joint_evpi_or_a_joint_evsi_too_large_naming_its_size():
    from sensorplan.influence import TooLarge
    from sensorplan.influence.engines import evpi, together_evsi
    from sensorplan.influence.limits import MAX_TABLE_ENTRIES

    def binary(k, sensing=False):
        variables = tuple(ChanceVariable.root(f"v{i}", ("a", "b"), np.array([0.5, 0.5])) for i in range(k))
        seen = tuple(SensoryAction(f"s{i}", f"v{i}", ("x", "y"), np.eye(2)) for i in range(k)) if sensing else ()
        return SensingProblem(variables, ("go", "abort"), {v.name: np.array([[1.0, -1.0], [0.0, 0.0]])
                                                           for v in variables}, seen)

    with pytest.raises(TooLarge) as refused:
        evpi(binary(24), None, "joint", "fast")  # 2 actions x 2^24 states
    assert str(refused.value) == (f"the joint EVPI over v0, v1, v2, v3, v4, v5, v6, v7, ... (24 variables) needs "
                                  f"{2 * 2 ** 24} table entries; the limit is {MAX_TABLE_ENTRIES}")
    with pytest.raises(TooLarge) as refused:
        together_evsi(binary(12, True), [f"s{i}" for i in range(12)], "fast")  # 2^12 reports x 2^12 states
    assert str(refused.value) == (f"the EVSI of requests together over v0, v1, v2, v3, v4, v5, v6, v7, ... (24 names) "
                                  f"needs {2 ** 24} table entries; the limit is {MAX_TABLE_ENTRIES}")
    # Brute force: knowing every v_i, go pays the sum of +-1 when it is positive; acting now pays 0.
    assert evpi(binary(10), None, "joint", "fast") == pytest.approx(
        sum(max(sum(1 if (c >> i) & 1 else -1 for i in range(10)), 0) for c in range(2 ** 10)) / 2 ** 10)


def test_on_a_network_a_plan_or_a_joint_evsi_too_large_is_refused_by_the_size_of_its_beliefs():
    from sensorplan.influence import TooLarge
    from sensorplan.influence.engines import together_evsi
    from sensorplan.influence.lookahead import MAX_BELIEFS, optimal_plan
    from sensorplan.influence.limits import MAX_TABLE_ENTRIES

    chain = [ChanceVariable.root("v0", ("a", "b"), np.array([0.5, 0.5]))]
    for i in range(1, 12):  # 2^12 joint states
        chain.append(ChanceVariable(f"v{i}", ("a", "b"), (f"v{i - 1}",), np.array([[0.9, 0.2], [0.1, 0.8]])))
    reports = ("w", "x", "y", "z")
    sensing = tuple(SensoryAction(f"r{i}", f"v{i}", reports, np.full((4, 2), 0.25)) for i in range(8))
    problem = SensingProblem(tuple(chain), ("go", "stop"), {"v0": np.eye(2)}, sensing)
    assert not problem.independent
    with pytest.raises(TooLarge) as refused:
        optimal_plan(problem)  # 5^8 sets of reports seen: too many beliefs, whatever their size
    assert str(refused.value) == (f"a sensing plan to horizon 8 over r0, r1, r2, r3, r4, r5, r6, r7 needs {5 ** 8} "
                                  f"beliefs; the limit is {MAX_BELIEFS}")
    six = SensingProblem(tuple(chain), ("go", "stop"), {"v0": np.eye(2)}, sensing[:6])
    assert 5 ** 6 <= MAX_BELIEFS < 5 ** 6 * 2 ** 12 // 64
    with pytest.raises(TooLarge) as refused:
        optimal_plan(six)  # 5^6 sets of reports seen, few enough, but each a belief of 2^12 entries
    assert str(refused.value) == (f"a sensing plan to horizon 6 over the network's joint belief over r0, r1, r2, r3, "
                                  f"r4, r5 needs {5 ** 6 * 2 ** 12} belief entries; the limit is {64 * MAX_BELIEFS}")
    with pytest.raises(TooLarge) as refused:
        together_evsi(problem, [s.name for s in sensing], "fast")  # 4^8 joint reports x 2^12 states
    assert str(refused.value) == (f"the EVSI of requests together over r0, r1, r2, r3, r4, r5, r6, r7, ... (9 names) "
                                  f"needs {4 ** 8 * 2 ** 12} table entries; the limit is {MAX_TABLE_ENTRIES}")
    assert optimal_plan(problem, horizon=1).first is None  # the reports say nothing


def test_a_finding_over_two_variables_leaves_the_papers_structure():
    from sensorplan.influence.engines import beliefs
    from sensorplan.influence.sensing import Finding

    z = ChanceVariable.root("z", ("a", "b"), np.array([0.5, 0.5]))
    w = ChanceVariable.root("w", ("c", "d"), np.array([0.5, 0.5]))
    problem = SensingProblem((z, w), ("p", "q"), {"z": np.eye(2)})
    assert problem.independent
    same = Finding("z and w agree", ("z", "w"), np.eye(2))  # seen: z = a with w = c, or z = b with w = d
    told = problem.with_findings(same, Finding("w is c", ("w",), np.array([1.0, 0.0])))
    assert not told.independent
    assert beliefs(told, "fast")["z"].tolist() == pytest.approx([1.0, 0.0])
    assert problem.with_findings(Finding("w is c", ("w",), np.array([1.0, 0.0]))).independent


def test_a_sensing_problem_built_wrong_is_refused_word_for_word():
    z = ChanceVariable.root("z", ("a", "b"), np.array([0.5, 0.5]))
    see = SensoryAction("see", "z", ("x", "y"), np.eye(2))

    def refused(*args, **kwargs):
        with pytest.raises(ValueError) as caught:
            SensingProblem(*args, **kwargs)
        return str(caught.value)

    assert refused((), ("p",), {}) == "variable names must be unique and there must be at least one"
    assert refused((z, z), ("p",), {}) == "variable names must be unique and there must be at least one"
    assert refused((z,), (), {}) == "actuator actions must be distinct and non-empty"
    assert refused((z,), ("p", "p"), {}) == "actuator actions must be distinct and non-empty"
    assert refused((z,), ("p",), {"w": np.zeros((1, 2)), "v": np.zeros((1, 2))}) == \
        "utilities for unknown variables ['v', 'w']"
    assert refused((z,), ("p",), {}, (see, see)) == "sensory action 'see' is listed twice"
    assert refused((z,), ("p",), {}, (SensoryAction("far", "w", ("x", "y"), np.eye(2)),)) == \
        "'far' speaks of unknown variable 'w'"
    problem = SensingProblem((z,), ("p",), {}, (see,))
    with pytest.raises(KeyError) as missing:
        problem.variable("w")
    assert missing.value.args == ("w",)
    with pytest.raises(KeyError) as missing:
        problem.sensory_action("look")
    assert missing.value.args == ("look",)
    assert problem.utility_scale() == 0.0  # no utilities: zeros


def test_a_network_listed_children_first_is_taken_in_its_parents_order_and_a_cycle_is_refused():
    from sensorplan.influence.engines import beliefs

    child = ChanceVariable("w", ("c", "d"), ("z",), np.array([[0.9, 0.2], [0.1, 0.8]]))
    grandchild = ChanceVariable("v", ("e", "f"), ("w",), np.array([[1.0, 0.0], [0.0, 1.0]]))
    root = ChanceVariable.root("z", ("a", "b"), np.array([0.25, 0.75]))
    problem = SensingProblem((grandchild, child, root), ("p",), {})
    p_w = [0.25 * 0.9 + 0.75 * 0.2, 0.25 * 0.1 + 0.75 * 0.8]
    for engine in ("fast", "pgmpy"):
        got = beliefs(problem, engine)
        assert got["w"].tolist() == pytest.approx(p_w) and got["v"].tolist() == pytest.approx(p_w)
    loop = ChanceVariable("z", ("a", "b"), ("v",), np.array([[0.5, 0.5], [0.5, 0.5]]))
    with pytest.raises(ValueError) as refused:
        SensingProblem((grandchild, child, loop), ("p",), {})
    assert str(refused.value) == "the variables' parents make a cycle"
