"""A wide decision tree, folded back: one decision of ``actions`` options, each a chance node of
``outcomes`` equally likely leaves worth 0, 1, ..., outcomes - 1."""

from __future__ import annotations

import networkx as nx

from sensorplan.influence.trees import add_chance, add_decision, add_terminal, fold_back, new_tree


def wide_tree(actions: int, outcomes: int) -> nx.DiGraph:
    tree = new_tree("wide")
    root = add_decision(tree, "root")
    for a in range(actions):
        chance = add_chance(tree, f"c{a}", root, branch=f"a{a}")
        for s in range(outcomes):
            add_terminal(tree, float(s), chance, branch=f"s{s}", probability=1 / outcomes)
    fold_back(tree)
    return tree
