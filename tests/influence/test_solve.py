"""The exact solver against brute-force enumeration of strategies."""

import itertools
import math

import numpy as np
import pytest

from sensorplan.influence import ChanceVariable, Decision, InfluenceDiagram, UtilityTable, decision_tree, solve
from support.random_diagrams import random_case


def _brute_force_meu(diagram: InfluenceDiagram) -> float:
    """Enumerate every deterministic strategy and take the best expected utility."""
    joint = diagram.joint_array()
    utility = diagram.utility_array()
    decisions = diagram.decisions
    chance = list(diagram.chance_variables)
    info = []
    for k, d in enumerate(decisions):
        known = [x for x in chance if x in d.observes] + [e.name for e in decisions[:k]]
        info.append(known)
    domains = []
    for k, d in enumerate(decisions):
        configs = list(itertools.product(*(range(len(diagram.states(n))) for n in info[k])))
        domains.append([dict(zip(configs, choice)) for choice in
                        itertools.product(range(len(d.actions)), repeat=len(configs))])
    best = -np.inf
    for strategy in itertools.product(*domains):
        total = 0.0
        for xs in itertools.product(*(range(len(diagram.states(c))) for c in chance)):
            state = dict(zip(chance, xs))
            chosen = {}
            for k, d in enumerate(decisions):
                key = tuple(state.get(n, chosen.get(n)) for n in info[k])
                chosen[d.name] = strategy[k][key]
            index = tuple(chosen[d.name] for d in decisions) + xs
            total += joint[index] * utility[index]
        best = max(best, total)
    return best


def _strategy_count(d: InfluenceDiagram) -> int:
    count = 1
    for k, dd in enumerate(d.decisions):
        known = [*dd.observes, *(e.name for e in d.decisions[:k])]
        count *= len(dd.actions) ** int(np.prod([len(d.states(x)) for x in known]))
    return count


SMALL = [s for s in range(200) if _strategy_count(random_case(s).diagram) <= 300][:20]


@pytest.mark.parametrize("seed", SMALL)
def test_solver_equals_brute_force_over_all_strategies(seed):
    d = random_case(seed).diagram
    assert solve(d).meu == pytest.approx(_brute_force_meu(d), abs=1e-9)


@pytest.mark.parametrize("seed", range(15))
def test_full_decision_tree_folds_back_to_the_solver_meu(seed):
    d = random_case(seed).diagram
    assert decision_tree(d).nodes[0]["value"] == pytest.approx(solve(d).meu, abs=1e-9)


def test_policy_follows_the_observation():
    mood = ChanceVariable("mood", ("good", "bad"), (), np.array([0.7, 0.3]))
    d = InfluenceDiagram([mood], [Decision("play", ("state", "family"), ("mood",))],
                         [UtilityTable("U", ("play", "mood"), np.array([[50, 50], [106, -90]]))])
    solution = solve(d)
    assert solution.action(d, "play", mood="good") == "family"
    assert solution.action(d, "play", mood="bad") == "state"
    assert solution.policy_axes["play"] == ("mood",)


def test_observing_what_a_decision_influences_is_refused():
    z = ChanceVariable("z", ("0", "1"), ("d",), np.full((2, 2), 0.5))
    with pytest.raises(ValueError, match="influences"):
        InfluenceDiagram([z], [Decision("d", ("a", "b"), ("z",))], [UtilityTable("U", ("d",), np.zeros(2))])


def test_utility_over_unknown_variables_or_of_wrong_shape_is_refused():
    z = ChanceVariable("z", ("0", "1"), (), np.array([0.5, 0.5]))
    with pytest.raises(ValueError, match="unknown parent"):
        InfluenceDiagram([z], [Decision("d", ("a", "b"))], [UtilityTable("U", ("y",), np.zeros(2))])
    with pytest.raises(ValueError, match="shape"):
        InfluenceDiagram([z], [Decision("d", ("a", "b"))], [UtilityTable("U", ("d", "z"), np.zeros((2, 3)))])


@pytest.mark.parametrize("seed", range(6))
def test_a_sparse_diagram_of_40_chance_variables_and_3_decisions_is_solved_as_pyagrum_solves_it(seed):
    from support.pyagrum_bridge import pyagrum_meu
    from support.random_diagrams import sparse_case

    from sensorplan.influence.limits import MAX_TABLE_ENTRIES

    d = sparse_case(seed)
    joint = math.prod(d.network.card(n) for n in (*d.chance_variables, *(x.name for x in d.decisions)))
    assert joint > MAX_TABLE_ENTRIES * 1000  # the joint table could not be built
    assert solve(d).meu == pytest.approx(pyagrum_meu(d), abs=1e-9)


def test_information_is_worth_what_it_is_worth_before_the_decision_it_reaches():
    """Knowing z before the bet (d1) is worth 5; knowing it only before the later, idle choice (d2) nothing."""
    from sensorplan.influence import diagram_evpi, diagram_evsi, optimal_path

    z = ChanceVariable("z", ("good", "bad"), (), np.array([0.5, 0.5]))
    d1, d2 = Decision("d1", ("go", "stay"), ()), Decision("d2", ("x", "y"), ())
    bet = UtilityTable("bet", ("d1", "z"), np.array([[10.0, -10.0], [0.0, 0.0]]))
    diagram = InfluenceDiagram([z], [d1, d2], [bet])
    assert diagram_evpi(diagram, ["z"]) == pytest.approx(5.0)
    assert diagram_evpi(diagram) == pytest.approx(5.0)
    assert diagram_evpi(diagram, ["z"], before="d1") == pytest.approx(5.0)
    assert diagram_evpi(diagram, ["z"], before="d2") == pytest.approx(0.0, abs=1e-12)
    tip = ChanceVariable("tip", ("good", "bad"), ("z",), np.array([[0.8, 0.2], [0.2, 0.8]]))
    # The tip before the bet: go after "good" pays 0.5 (0.8 * 10 - 0.2 * 10) = 3, stay after "bad".
    assert diagram_evsi(diagram, tip) == pytest.approx(3.0)
    assert diagram_evsi(diagram, tip, before="d2") == pytest.approx(0.0, abs=1e-12)
    with_tip = InfluenceDiagram([z, tip], [d1, d2], [bet])  # the tip a variable of the diagram, named
    assert diagram_evsi(with_tip, "tip") == pytest.approx(3.0)
    assert diagram_evsi(with_tip, "tip", before="d2") == pytest.approx(0.0, abs=1e-12)
    tree = decision_tree(diagram)
    assert optimal_path(tree)[:1] == ["go"]  # EU 0 either way: the tie goes to the first listed
    unfolded = decision_tree(diagram)
    for e in unfolded.edges:
        unfolded.edges[e].pop("optimal", None)
    assert optimal_path(unfolded) == []


def test_solving_a_policy_too_large_is_refused_naming_the_decision_and_its_information():
    from sensorplan.influence import TooLarge
    from sensorplan.influence.limits import MAX_TABLE_ENTRIES

    reports = [ChanceVariable(f"x{i}", ("a", "b"), (), np.array([0.5, 0.5])) for i in range(23)]
    utilities = [UtilityTable(f"u{i}", ("d", f"x{i}"), np.array([[1.0, 0.0], [0.0, 1.0]])) for i in range(23)]
    diagram = InfluenceDiagram(reports, [Decision("d", ("go", "stay"), tuple(r.name for r in reports))], utilities)
    with pytest.raises(TooLarge) as refused:
        solve(diagram)
    assert str(refused.value) == (f"solving the influence diagram over x0, x1, x2, x3, x4, x5, x6, x7, ... (24 "
                                  f"variables) needs {2 ** 24} table entries; the limit is {MAX_TABLE_ENTRIES}")
    small = InfluenceDiagram(reports[:3], [Decision("d", ("go", "stay"), ("x0", "x1", "x2"))], utilities[:3])
    solution = solve(small)
    # go pays the count of a's, stay of b's: knowing all three, the majority, E max(#a, #b) = (3 * 2 + 2 * 6) / 8.
    assert solution.meu == pytest.approx(2.25)
    assert solution.policy_axes["d"] == ("x0", "x1", "x2")


def test_an_earlier_decision_cannot_observe_what_a_later_one_influences_and_a_later_may_observe_the_earlier():
    x = ChanceVariable("x", ("0", "1"), ("d1",), np.array([[0.9, 0.2], [0.1, 0.8]]))
    y = ChanceVariable("y", ("0", "1"), ("d2",), np.array([[0.9, 0.2], [0.1, 0.8]]))
    u = UtilityTable("U", ("d2", "x"), np.array([[1.0, 0.0], [0.0, 1.0]]))
    with pytest.raises(ValueError) as refused:
        InfluenceDiagram([x, y], [Decision("d1", ("a", "b"), ("y",)), Decision("d2", ("a", "b"))], [u])
    assert str(refused.value) == "decision 'd1' observes 'y', which it or a later decision influences"
    fine = InfluenceDiagram([x, y], [Decision("d1", ("a", "b")), Decision("d2", ("a", "b"), ("x",))], [u])
    assert solve(fine).meu == pytest.approx(1.0)  # d2 sees x and matches it
    with pytest.raises(ValueError) as refused:
        InfluenceDiagram([x, y], [Decision("d1", ("a", "b"), ("w",)), Decision("d2", ("a", "b"))], [u])
    assert str(refused.value) == "decision 'd1' observes unknown chance variable 'w'"


@pytest.mark.parametrize("actions", [(), ("a", "a")])
def test_a_decision_needs_distinct_actions_and_one_is_enough(actions):
    with pytest.raises(ValueError) as refused:
        Decision("d", actions)
    assert str(refused.value) == "decision 'd': actions must be distinct and non-empty"
    only = Decision("d", ["go"], ["z"])
    assert only.actions == ("go",) and only.observes == ("z",)
    table = UtilityTable("U", ["d"], [1, 2])
    assert table.parents == ("d",) and table.table.dtype == np.float64
