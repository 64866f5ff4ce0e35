"""Folding a decision tree to a size a person reads: to a depth, small chance branches merged, or both.

Folding keeps the values.  A subtree folded at the depth becomes a leaf whose
utility is the subtree's value (its EU, the costs below it subtracted); the
branches of probability below P out of one chance node become one branch of
their summed probability, to a leaf of their probability-weighted mean value
(each less its branch cost).  So the chance node's EU is unchanged (eq. 2.3), and
folding back the folded tree gives every node it keeps its value, the root's
included.  A folded leaf carries ``folded``, the number of nodes it stands for,
and the tree's graph attribute ``folded`` says what was folded, so that every
format (text, DOT, pictures, JSON, GraphML, HTML) shows the same folding.

>>> from sensorplan.influence import examples, fold_back
>>> t = examples.two_lotteries_tree(); _ = fold_back(t)
>>> small = fold(t, depth=1)
>>> fold_back(small), small.graph["folded"]
(206.0, 'folded below depth 1: 4 of 7 nodes not shown')
"""

from __future__ import annotations

import math
from collections.abc import Iterator

import networkx as nx

from .trees import CHANCE, TERMINAL, fold_back

#: Characters of the merged branches' names listed on their summary leaf.
MERGED_NAMES = 40


def _values(tree: nx.DiGraph) -> nx.DiGraph:
    """``tree`` with every node's value: itself when folded back already, else a folded-back copy."""
    if all("value" in data for _, data in tree.nodes(data=True)):
        return tree
    copy = tree.copy()
    fold_back(copy)
    return copy


def _size(tree: nx.DiGraph, node: int) -> int:
    """The nodes of the subtree under ``node``, itself included."""
    return 1 + sum(_size(tree, child) for child in tree.successors(node))


def _check(depth: int | None, collapse_below: float) -> None:
    if depth is not None and (isinstance(depth, bool) or not isinstance(depth, int) or depth < 1):
        raise ValueError(f"the folding depth must be a whole number of at least 1, got {depth!r}")
    if not (isinstance(collapse_below, (int, float)) and 0.0 <= collapse_below < 1.0):
        raise ValueError(f"collapse-below must be a probability in [0, 1), got {collapse_below!r}")


def fold(tree: nx.DiGraph, depth: int | None = None, collapse_below: float = 0.0) -> nx.DiGraph:
    """A copy of ``tree`` folded below ``depth`` (the root is at depth 0; None keeps every level), with the
    branches of probability < ``collapse_below`` out of each chance node merged into one where there are
    two or more.

    The copy's nodes are numbered from 0 in depth-first order.  Its graph attributes are the tree's, with
    ``folded`` (what was folded, or nothing when nothing was) and ``folded_nodes`` (how many of the tree's
    nodes are not shown).

    Examples
    --------
    A chance node of three branches, two of them below 0.2:

    >>> from sensorplan.influence.trees import new_tree, add_chance, add_terminal
    >>> t = new_tree(); c = add_chance(t, "weather")
    >>> for p, u in ((0.8, 10.0), (0.15, 0.0), (0.05, 40.0)):
    ...     _ = add_terminal(t, u, c, branch=f"u={u:g}", probability=p)
    >>> small = fold(t, collapse_below=0.2)
    >>> [(d["label"], round(d["probability"], 2)) for _, _, d in small.edges(data=True)]
    [('u=10', 0.8), ('2 other branches (p < 0.2)', 0.2)]
    >>> round(fold_back(small), 9) == round(fold_back(t), 9)
    True
    """
    _check(depth, collapse_below)
    source = _values(tree)
    out: nx.DiGraph = nx.DiGraph(**{k: v for k, v in source.graph.items() if k not in ("folded", "folded_nodes")})
    hidden = 0
    cut = merges = 0

    def leaf(value: float, label: str, stands_for: int) -> int:
        node = out.number_of_nodes()
        out.add_node(node, kind=TERMINAL, label=label, utility=float(value), value=float(value),
                     folded=int(stands_for))
        return node

    def copy(node: int, level: int) -> int:
        nonlocal hidden, cut, merges
        data = source.nodes[node]
        if data["kind"] != TERMINAL and depth is not None and level >= depth:
            size = _size(source, node)
            hidden += size - 1
            cut += 1
            return leaf(data["value"], f"{data['label']} (folded: {size - 1} nodes)", size - 1)
        new = out.number_of_nodes()
        out.add_node(new, **data)
        edges = list(source.out_edges(node, data=True))
        merged = []
        if data["kind"] == CHANCE and collapse_below > 0:
            merged = [e for e in edges if e[2]["probability"] < collapse_below]
            if len(merged) > 1:  # one small branch alone is shown as it is
                edges = [e for e in edges if e[2]["probability"] >= collapse_below]
            else:
                merged = []
        for _, child, attributes in edges:
            out.add_edge(new, copy(child, level + 1), **attributes)
        if merged:
            p = math.fsum(e[2]["probability"] for e in merged)
            worth = [source.nodes[v]["value"] - e.get("cost", 0.0) for _, v, e in merged]
            value = (math.fsum(e[2]["probability"] * w for e, w in zip(merged, worth)) / p if p > 0
                     else math.fsum(worth) / len(worth))
            stands_for = sum(_size(source, v) for _, v, _ in merged)
            hidden += stands_for - 1
            merges += 1
            names = ", ".join(str(e[2]["label"]) for e in merged)
            names = names if len(names) <= MERGED_NAMES else names[: MERGED_NAMES - 3] + "..."
            noun = "branch" if len(merged) == 1 else "branches"
            summary = leaf(value, f"merged: {names}", stands_for)
            out.add_edge(new, summary, label=f"{len(merged)} other {noun} (p < {collapse_below:g})",
                         probability=p, cost=0.0, merged=len(merged))
        return new

    out.graph["root"] = copy(source.graph["root"], 0)
    total = source.number_of_nodes()
    if hidden:
        how = []
        if cut:
            how.append(f"below depth {depth}")
        if merges:
            how.append(f"chance branches of p < {collapse_below:g} merged")
        out.graph["folded"] = f"folded {' and '.join(how)}: {hidden} of {total} nodes not shown"
        out.graph["folded_nodes"] = hidden
    return out


def levels(tree: nx.DiGraph) -> int:
    """The depth of the tree's deepest node (the root alone: 0)."""
    deepest, stack = 0, [(tree.graph["root"], 0)]
    while stack:
        node, level = stack.pop()
        deepest = max(deepest, level)
        stack.extend((child, level + 1) for child in tree.successors(node))
    return deepest


def shown(tree: nx.DiGraph, depth: int | None, collapse_below: float) -> tuple[int, int]:
    """The leaves and the depth of ``tree`` folded so (:func:`fold`), counted without building it."""
    def count(node: int, level: int) -> tuple[int, int]:
        data = tree.nodes[node]
        children = list(tree.out_edges(node, data=True))
        if not children or (depth is not None and level >= depth):
            return 1, level
        merged = 0
        if data["kind"] == CHANCE and collapse_below > 0:
            merged = sum(1 for e in children if e[2]["probability"] < collapse_below)
            if merged > 1:
                children = [e for e in children if e[2]["probability"] >= collapse_below]
            else:
                merged = 0
        leaves, deepest = (1, level + 1) if merged else (0, level)
        for _, child, _ in children:
            n, d = count(child, level + 1)
            leaves, deepest = leaves + n, max(deepest, d)
        return leaves, deepest

    return count(tree.graph["root"], 0)


def candidates(deepest: int, thresholds: tuple[float, ...] = (0.0, 0.05, 0.1, 0.2)) -> Iterator[
        tuple[int | None, float]]:
    """Foldings of a tree ``deepest`` levels deep (:func:`levels`) from the least to the most: every level
    with ever more branches merged, then a level less."""
    for depth in [None, *range(deepest - 1, 0, -1)]:
        for threshold in thresholds:
            yield depth, threshold
