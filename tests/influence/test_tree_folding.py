"""Folding a decision tree: every value kept, the leaves counted before building, and bad arguments refused."""

import math

import pytest
from hypothesis import given, settings, strategies as st

from sensorplan.influence import fold_back, render, tree_folding
from sensorplan.influence.examples import figure_tree
from sensorplan.influence.trees import (CHANCE, DECISION, TERMINAL, add_chance, add_decision, add_terminal,
                                        new_tree, optimal_path)


@st.composite
def trees(draw):
    """A random decision tree of up to four levels, its chance branches' probabilities summing to 1."""
    tree = new_tree("random")

    def grow(parent, branch, probability, level):
        kind = draw(st.sampled_from([DECISION, CHANCE, TERMINAL] if level < 4 else [TERMINAL]))
        cost = draw(st.sampled_from([0.0, 0.0, 1.5]))
        if kind == TERMINAL:
            return add_terminal(tree, draw(st.floats(-100, 100)), parent, branch=branch, probability=probability,
                                cost=cost)
        add = add_decision if kind == DECISION else add_chance
        node = add(tree, f"{kind}{level}", parent, branch=branch, probability=probability, cost=cost)
        n = draw(st.integers(1, 4))
        weights = [draw(st.floats(0.01, 1.0)) for _ in range(n)]
        for k, w in enumerate(weights):
            grow(node, f"b{k}", w / math.fsum(weights) if kind == CHANCE else None, level + 1)
        return node

    root = add_decision(tree, "root")
    for k in range(draw(st.integers(1, 3))):
        grow(root, f"r{k}", None, 1)
    fold_back(tree)
    return tree


def leaves_and_depth(tree):
    leaves = sum(1 for n in tree if tree.out_degree(n) == 0)
    return leaves, tree_folding.levels(tree)


@settings(max_examples=150, deadline=None)
@given(trees(), st.one_of(st.none(), st.integers(1, 5)), st.sampled_from([0.0, 0.1, 0.3, 0.6]))
def test_folding_keeps_the_root_value_and_the_chosen_path_and_counts_what_it_hides(tree, depth, threshold):
    small = tree_folding.fold(tree, depth, threshold)
    assert fold_back(small.copy()) == pytest.approx(tree.nodes[tree.graph["root"]]["value"], abs=1e-9)
    kept = optimal_path(small)
    assert kept == optimal_path(tree)[: len(kept)]
    hidden = small.graph.get("folded_nodes", 0)
    assert small.number_of_nodes() + hidden == tree.number_of_nodes()
    assert ("folded" in small.graph) == (hidden > 0)
    assert tree_folding.shown(tree, depth, threshold) == leaves_and_depth(small)
    if depth is not None:
        assert tree_folding.levels(small) <= depth


@settings(max_examples=60, deadline=None)
@given(trees(), st.integers(1, 5), st.sampled_from([0.1, 0.3]))
def test_every_folded_leaf_stands_for_the_nodes_it_replaced(tree, depth, threshold):
    small = tree_folding.fold(tree, depth, threshold)
    stands = sum(d.get("folded", 0) for _, d in small.nodes(data=True))
    merged = sum(1 for _, _, d in small.edges(data=True) if "merged" in d)
    assert stands - merged == small.graph.get("folded_nodes", 0)


def test_merged_branches_keep_their_chance_nodes_eu_and_name_what_they_hold():
    tree = new_tree()
    chance = add_chance(tree, "weather")
    for p, u, name in ((0.7, 10.0, "sun"), (0.2, 4.0, "cloud"), (0.06, -50.0, "storm"), (0.04, 80.0, "hail")):
        add_terminal(tree, u, chance, branch=name, probability=p)
    before = fold_back(tree)
    small = tree_folding.fold(tree, collapse_below=0.1)
    summary = [d for _, d in small.nodes(data=True) if d.get("folded")]
    assert len(summary) == 1 and summary[0]["label"] == "merged: storm, hail"
    assert summary[0]["utility"] == pytest.approx((0.06 * -50 + 0.04 * 80) / 0.1)
    edge = next(d for _, _, d in small.edges(data=True) if d.get("merged"))
    assert edge["label"] == "2 other branches (p < 0.1)" and edge["probability"] == pytest.approx(0.1)
    assert fold_back(small) == pytest.approx(before)


def test_one_small_branch_alone_is_not_merged():
    tree = new_tree()
    chance = add_chance(tree, "coin")
    add_terminal(tree, 1.0, chance, branch="heads", probability=0.95)
    add_terminal(tree, 2.0, chance, branch="edge", probability=0.05)
    small = tree_folding.fold(tree, collapse_below=0.1)
    assert "folded" not in small.graph
    assert [d["label"] for _, _, d in small.edges(data=True)] == ["heads", "edge"]


def test_a_myopic_tree_folded_to_its_requests_keeps_the_ratio_rule_and_its_choice():
    from tests.influence.test_render import _door_tree

    tree = _door_tree()
    small = tree_folding.fold(tree, depth=1)
    root = small.nodes[small.graph["root"]]
    assert root["rule"] == "ratio" and small.out_degree(small.graph["root"]) == tree.out_degree(tree.graph["root"])
    fold_back(small)
    assert optimal_path(small) == optimal_path(tree)[:1]
    assert root["score"] == pytest.approx(tree.nodes[tree.graph["root"]]["score"])


@pytest.mark.parametrize("depth", [0, -1, 1.5, True, "2"])
def test_a_depth_below_1_or_not_whole_is_refused(depth):
    with pytest.raises(ValueError, match="folding depth"):
        tree_folding.fold(figure_tree("2.2"), depth=depth)


@pytest.mark.parametrize("threshold", [-0.1, 1.0, 2.0, float("nan"), float("inf")])
def test_a_collapse_threshold_outside_0_to_1_is_refused(threshold):
    with pytest.raises(ValueError, match="collapse-below"):
        tree_folding.fold(figure_tree("2.2"), collapse_below=threshold)


def test_a_tree_that_fits_is_drawn_whole_and_a_large_one_is_folded_to_about_2000_pixels():
    small = figure_tree("2.6")
    assert render.fitted(small) is small
    from tests.influence.test_render import _door_tree

    big = _door_tree()
    assert max(render.picture_size(big)) > render.FIT_PIXELS
    fitted = render.fitted(big)
    assert max(render.picture_size(fitted)) <= render.FIT_PIXELS
    assert fitted.graph["folded"].startswith("folded ")
    assert fold_back(fitted.copy()) == pytest.approx(big.nodes[big.graph["root"]]["value"])
