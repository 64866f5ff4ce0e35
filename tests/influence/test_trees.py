"""Decision trees: building, folding back, the myopic tree of fig. 3.1 / 4.4."""

import numpy as np
import pytest

from sensorplan.influence import (
    SensingProblem,
    SensoryAction,
    ChanceVariable,
    add_chance,
    add_decision,
    add_terminal,
    assess_all,
    fold_back,
    myopic_tree,
    new_tree,
    optimal_path,
    uninformed,
)
from sensorplan.influence import examples
from sensorplan.influence.trees import compose, decision_tree


def door_like_problem(delta: float = 0.05) -> SensingProblem:
    """Two variables, as in the door task: position and door, with A.2's utilities."""
    pos = ChanceVariable.root("pos", ("pos_cor", "pos_wrong"), np.array([0.5, 0.5]))
    door = ChanceVariable.root("door", ("door_open", "door_closed"), np.array([0.5, 0.5]))
    utilities = {"pos": np.array([[40.0, -80.0], [-20.0, 10.0]]),
                 "door": np.array([[15.0, -30.0], [-15.0, 15.0]])}
    sensing = (
        SensoryAction("pinger", "door", ("shut", "up"), np.array([[0.4, 0.0], [0.6, 1.0]]), (1.0,)),
        SensoryAction("beta_est", "door", ("shut", "up"), np.array([[0.95, 0.02], [0.05, 0.98]]), (8.0, 1.0)),
        SensoryAction("finder", "pos", ("pos_ok", "pos_bad"), np.array([[0.85, 0.3], [0.15, 0.7]]), (100.0,)),
    )
    return SensingProblem((pos, door), ("go", "abort"), utilities, sensing, delta)


def test_hand_built_tree_refuses_impossible_shapes():
    t = new_tree()
    root = add_decision(t, "d")
    with pytest.raises(ValueError, match="already has a root"):
        add_decision(t, "again")
    with pytest.raises(ValueError, match="no probability"):
        add_terminal(t, 1.0, root, branch="a", probability=0.5)
    c = add_chance(t, "c", root, branch="a")
    with pytest.raises(ValueError, match="needs a probability"):
        add_terminal(t, 1.0, c, branch="x")
    leaf = add_terminal(t, 1.0, c, branch="x", probability=0.7)
    with pytest.raises(ValueError, match="no branches"):
        add_terminal(t, 1.0, leaf, branch="y")
    with pytest.raises(ValueError, match="sum to"):
        fold_back(t)


def test_chance_values_average_and_decisions_take_the_best_branch_net_of_cost():
    t = new_tree()
    root = add_decision(t, "d")
    c = add_chance(t, "c", root, branch="risky", cost=5.0)
    add_terminal(t, 100.0, c, branch="win", probability=0.25)
    add_terminal(t, 0.0, c, branch="lose", probability=0.75)
    add_terminal(t, 22.0, root, branch="safe")
    # Risky averages 25 but costs 5: 20 < 22.
    assert fold_back(t) == pytest.approx(22.0)
    assert t.nodes[c]["value"] == pytest.approx(25.0)
    assert optimal_path(t) == ["safe"]


def test_myopic_tree_root_ranks_requests_by_ratio_against_delta():
    problem = door_like_problem()
    tree = myopic_tree(problem)
    root = tree.graph["root"]
    scores = {tree.edges[e]["label"]: tree.edges[e]["score"] for e in tree.out_edges(root)}
    expected = {a.name: a.ratio for a in assess_all(problem)}
    assert scores["A0"] == pytest.approx(0.05)
    for name, ratio in expected.items():
        assert scores[name] == pytest.approx(ratio)
    best = max(scores, key=scores.get)
    assert optimal_path(tree)[0] == best
    assert tree.nodes[root]["score"] == pytest.approx(scores[best])


def test_myopic_tree_acts_now_when_no_ratio_beats_delta():
    problem = door_like_problem(delta=1e6)
    tree = myopic_tree(problem)
    action, value = uninformed(problem)
    assert optimal_path(tree) == ["A0", action]
    assert tree.nodes[tree.graph["root"]]["value"] == pytest.approx(value)


def test_paper_tree_branches_carry_their_own_variable_and_joint_all():
    problem = door_like_problem()
    for semantics, states_per_pinger_leaf in (("paper", 2), ("joint", 4)):
        tree = myopic_tree(problem, semantics)
        root = tree.graph["root"]
        pinger = next(v for _, v, l in tree.out_edges(root, data="label") if l == "pinger")
        act = next(iter(tree.successors(pinger)))
        state = next(iter(tree.successors(act)))
        assert tree.out_degree(state) == states_per_pinger_leaf
        a = {x.name: x for x in assess_all(problem, semantics)}["pinger"]
        assert tree.nodes[pinger]["value"] == pytest.approx(a.eu_informed)
    a0_state_nodes = [v for v in tree.successors(next(iter(tree.successors(root))))]
    assert all(tree.out_degree(v) == 4 for v in a0_state_nodes)


def test_myopic_tree_cost_criterion_subtracts_cost_eq_3_3():
    problem = examples.godfather_problem(cost_perfect=45.0, cost_loose=20.0)
    tree = myopic_tree(problem, criterion="cost")
    # Perfect: 89.2 - 45 = 44.2; Loose: 77.16 - 20 = 57.16; acting now: 50.
    assert fold_back(tree) == pytest.approx(57.16)
    assert optimal_path(tree)[0] == "loose"


def test_bad_semantics_or_criterion_is_refused():
    with pytest.raises(ValueError, match="semantics"):
        myopic_tree(door_like_problem(), "exact")
    with pytest.raises(ValueError, match="criterion"):
        myopic_tree(door_like_problem(), criterion="speed")


def test_compose_puts_trees_under_a_new_decision():
    a, b = examples.two_lotteries_tree(), examples.ticket_costs_tree()
    joined = compose("which figure", {"2.2": a, "2.4": b}, costs={"2.2": 150.0})
    assert joined.number_of_nodes() == a.number_of_nodes() + b.number_of_nodes() + 1
    assert fold_back(joined) == pytest.approx(106.0)  # 206 - 150 < 106
    assert optimal_path(joined)[0] == "2.4"


def test_full_tree_branch_probabilities_are_conditionals_along_the_path():
    d = examples.godfather().with_observation(["loose"], extra=[examples.mr_loose()])
    tree = decision_tree(d)
    root = tree.graph["root"]
    assert tree.nodes[root]["label"] == "loose"
    p = {l: pr for _, _, l, pr in ((*e, tree.edges[e]["label"], tree.edges[e]["probability"])
                                 for e in tree.out_edges(root))}
    assert p == pytest.approx({"happy": 0.59, "angry": 0.41})
    happy = next(v for _, v, l in tree.out_edges(root, data="label") if l == "happy")
    family = next(v for _, v, l in tree.out_edges(happy, data="label") if l == "family")
    mood = {tree.edges[e]["label"]: tree.edges[e]["probability"] for e in tree.out_edges(family)}
    assert mood["good"] == pytest.approx(0.56 / 0.59)


def test_a_tree_built_wrong_is_refused_word_for_word_and_a_chance_branch_pays_its_cost():
    def refused(call, *args, **kwargs):
        with pytest.raises(ValueError) as caught:
            call(*args, **kwargs)
        return str(caught.value)

    t = new_tree("mine")
    assert t.graph == {"name": "mine", "root": -1}
    root = add_decision(t, "d")
    assert refused(add_decision, t, "again") == "the tree already has a root; give a parent"
    assert refused(add_terminal, t, 1.0, root, branch="a", probability=0.5) == \
        "a branch out of a decision node has no probability"
    c = add_chance(t, "c", root)  # no branch name: the edge's label is empty
    assert t.edges[root, c] == {"label": "", "cost": 0.0}
    assert refused(add_terminal, t, 1.0, c, branch="x") == "a branch out of a chance node needs a probability"
    leaf = add_terminal(t, 10.0, c, branch="x", probability=0.5, cost=1.0)
    assert refused(add_terminal, t, 1.0, leaf, branch="y") == "a terminal node has no branches"
    add_terminal(t, 20.0, c, branch="y", probability=0.5, cost=3.0)
    # A chance branch's cost comes off its value before averaging: 0.5 (10 - 1) + 0.5 (20 - 3).
    assert fold_back(t) == pytest.approx(13.0)
    bare = new_tree()
    add_chance(bare, "alone")
    assert refused(fold_back, bare) == "node 0 (alone) has no branches"
    odd = new_tree()
    top = add_decision(odd, "d")
    end = add_terminal(odd, 1.0, top, branch="a")
    odd.add_edge(end, add_terminal(odd, 2.0, top, branch="b"), label="", cost=0.0)
    assert refused(fold_back, odd) == "node 1: a terminal node has branches"
