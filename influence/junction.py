"""A junction tree of a network's variables, calibrated for several evidence cases at once.

The value of observing any node O before a decision whose utility depends on one
hypothesis variable H needs only P(O, H | e) (sec. 3.3, eq. 4.2 with a report about
O): sum_x max_a sum_h P(x | o) P(o, h | e) U(a, h).  Fixing H to each of its
states is |H| evidence cases; calibrated together, as a leading batch axis of
every clique's table, one collect and one distribute pass give P(C, H = h, e) for
every clique C and every h, and so P(O, H, e) for every node O at once.

The tree is built the usual way: the moral graph, an elimination order that adds
the least fill-in (ties: the smallest clique), the cliques of that order, and a
spanning tree of the cliques of maximal separators.  Each table P(v | parents)
and each finding's likelihood is multiplied into one clique that holds its
variables.  Messages are Shafer-Shenoy's, so that no table is divided.

>>> import numpy as np
>>> from sensorplan.influence.chance import ChanceVariable
>>> rain = ChanceVariable.root("rain", ("yes", "no"), np.array([0.2, 0.8]))
>>> wet = ChanceVariable("wet", ("yes", "no"), ("rain",), np.array([[0.9, 0.1], [0.1, 0.9]]))
>>> pairs = pair_marginals(build((rain, wet)), (rain, wet), "rain", ())
>>> pairs["wet"].round(6).tolist()  # P(wet, rain)
[[0.18, 0.08], [0.02, 0.72]]
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from .chance import ChanceVariable
from .limits import check_size
from .sensing import Finding


@dataclass(frozen=True)
class JunctionTree:
    """Cliques (variable names), the tree's edges, and the clique each table and finding goes into."""

    cliques: tuple[tuple[str, ...], ...]
    #: Each clique's neighbours in the tree.
    neighbours: tuple[tuple[int, ...], ...]
    #: variable -> the clique its table P(v | parents) is multiplied into.
    home: Mapping[str, int]
    #: variable -> the smallest clique that holds it, for its marginals.
    holder: Mapping[str, int]


def _elimination_cliques(variables: Sequence[ChanceVariable],
                         together: Sequence[Sequence[str]]) -> list[tuple[str, ...]]:
    cards = {v.name: v.card for v in variables}
    graph: dict[str, set[str]] = {v.name: set() for v in variables}
    # Moralise: a variable with its parents, and the parents with each other; so too each set of variables
    # a finding is about, so that one clique holds it.
    for family in [[v.name, *v.parents] for v in variables] + [list(t) for t in together]:
        for a in family:
            graph[a].update(b for b in family if b != a)
    cliques: list[tuple[str, ...]] = []

    def cost(n: str) -> tuple[int, int, str]:
        near = graph[n]
        fill = sum(1 for a in near for b in near if a < b and b not in graph[a])
        return fill, math.prod(cards[m] for m in near) * cards[n], n

    costs = {n: cost(n) for n in graph}
    while costs:
        chosen = min(costs, key=costs.__getitem__)
        near = graph.pop(chosen)
        for a in near:
            graph[a].discard(chosen)
            graph[a].update(near - {a})
        clique = tuple(sorted(near | {chosen}))
        if not any(set(clique) <= set(c) for c in cliques):
            cliques = [c for c in cliques if not set(c) <= set(clique)] + [clique]
        del costs[chosen]
        # Only the eliminated node's neighbours, and theirs, can have a new cost.
        for n in {m for a in near for m in graph[a]} | near:
            costs[n] = cost(n)
    return cliques


def build(variables: Sequence[ChanceVariable], together: Sequence[Sequence[str]] = ()) -> JunctionTree:
    """The junction tree of ``variables`` (a network: every parent among them), with each set of variables in
    ``together`` (what a finding speaks of) inside one clique."""
    cliques = _elimination_cliques(variables, together)
    sets = [set(c) for c in cliques]
    # Kruskal's algorithm on separator sizes: a spanning tree of maximal separators is a junction tree
    # (pieces of the network that share no variable are joined by empty separators).
    neighbours: list[list[int]] = [[] for _ in cliques]
    pairs = sorted(((len(sets[i] & sets[j]), i, j) for i in range(len(cliques)) for j in range(i + 1, len(cliques))),
                   key=lambda p: (-p[0], p[1], p[2]))
    root = list(range(len(cliques)))

    def find(k: int) -> int:
        while root[k] != k:
            root[k] = root[root[k]]
            k = root[k]
        return k

    for _, i, j in pairs:
        a, b = find(i), find(j)
        if a != b:
            root[a] = b
            neighbours[i].append(j)
            neighbours[j].append(i)
    cards = {v.name: v.card for v in variables}

    def size(k: int) -> int:
        return math.prod(cards[n] for n in cliques[k])

    home, holder = {}, {}
    for v in variables:
        family = {v.name, *v.parents}
        home[v.name] = min((k for k, s in enumerate(sets) if family <= s), key=size)
        holder[v.name] = min((k for k, s in enumerate(sets) if v.name in s), key=size)
    return JunctionTree(tuple(cliques), tuple(tuple(n) for n in neighbours), home, holder)


def _aligned(table: np.ndarray, names: Sequence[str], target: Sequence[str]) -> np.ndarray:
    """``table`` over ``names`` as an array that broadcasts against one over ``target`` (a superset)."""
    order = sorted(range(len(names)), key=lambda k: target.index(names[k]))
    moved = np.transpose(table, order) if order != list(range(len(names))) else table
    shape = [1] * len(target)
    for k in order:
        shape[target.index(names[k])] = table.shape[k]
    return moved.reshape(shape)


def _summed(table: np.ndarray, names: Sequence[str], keep: Sequence[str]) -> np.ndarray:
    """``table`` over ``names`` summed down to ``keep``, its axes in ``keep``'s order."""
    axes = tuple(k for k, n in enumerate(names) if n not in keep)
    reduced = table.sum(axis=axes) if axes else table
    left = [n for n in names if n in keep]
    return np.transpose(reduced, [left.index(n) for n in keep]) if left != list(keep) else reduced


def _potentials(tree: JunctionTree, variables: Sequence[ChanceVariable], hypothesis: str | None,
                findings: Sequence[Finding]) -> list[np.ndarray]:
    """Each clique's table, with the batch axis first: the product of its tables, its findings, and (for
    the clique of the hypothesis) the indicator of each batch's state."""
    by_name = {v.name: v for v in variables}
    batch = by_name[hypothesis].card if hypothesis is not None else 1
    out = [np.ones((batch, *(by_name[n].card for n in clique))) for clique in tree.cliques]
    for v in variables:
        k = tree.home[v.name]
        out[k] = out[k] * _aligned(v.cpt, (v.name, *v.parents), ("#", *tree.cliques[k]))
    for f in findings:
        into = min((k for k, c in enumerate(tree.cliques) if set(f.variables) <= set(c)), default=None)
        if into is None:
            raise ValueError(f"the finding {f.name} is about {', '.join(f.variables)}, which no clique holds")
        out[into] = out[into] * _aligned(f.likelihood, f.variables, ("#", *tree.cliques[into]))
    if hypothesis is not None:
        k = tree.holder[hypothesis]
        out[k] = out[k] * _aligned(np.eye(batch), ("#", hypothesis), ("#", *tree.cliques[k]))
    return out


def calibrated(tree: JunctionTree, variables: Sequence[ChanceVariable], hypothesis: str | None = None,
               findings: Sequence[Finding] = ()) -> list[np.ndarray]:
    """Each clique's belief P(C, [H = h,] e), batch axis first (one case without a hypothesis)."""
    cards = {v.name: v.card for v in variables}
    batch = cards[hypothesis] if hypothesis is not None else 1
    largest = max(math.prod(cards[n] for n in c) for c in tree.cliques) * batch
    check_size("the junction tree's largest clique", ["batch", *max(tree.cliques, key=len)], largest)
    potentials = _potentials(tree, variables, hypothesis, findings)
    axes = [("#", *c) for c in tree.cliques]
    messages: dict[tuple[int, int], np.ndarray] = {}

    def separator(i: int, j: int) -> tuple[str, ...]:
        return ("#", *(n for n in tree.cliques[i] if n in tree.cliques[j]))

    def product(i: int, without: int) -> np.ndarray:
        table = potentials[i]
        for k in tree.neighbours[i]:
            if k != without:
                table = table * _aligned(messages[(k, i)], separator(k, i), axes[i])
        return table

    stack = [(0, -1)]
    seen = {0}
    visit: list[tuple[int, int]] = []
    while stack:
        node, parent = stack.pop()
        visit.append((node, parent))
        for k in tree.neighbours[node]:
            if k not in seen:
                seen.add(k)
                stack.append((k, node))
    order = [(n, p) for n, p in reversed(visit) if p >= 0]  # (child, parent), children first
    for child, parent in order:  # collect
        messages[(child, parent)] = _summed(product(child, parent), axes[child], separator(child, parent))
    for child, parent in reversed(order):  # distribute
        messages[(parent, child)] = _summed(product(parent, child), axes[parent], separator(parent, child))
    return [product(i, -1) for i in range(len(tree.cliques))]


def pair_marginals(tree: JunctionTree, variables: Sequence[ChanceVariable], hypothesis: str,
                   findings: Sequence[Finding]) -> dict[str, np.ndarray]:
    """P(O, H, e) of every variable O, shape (|O|, |H|), from one calibration of |H| cases."""
    beliefs = calibrated(tree, variables, hypothesis, findings)
    out = {}
    for v in variables:
        k = tree.holder[v.name]
        out[v.name] = _summed(beliefs[k], ("#", *tree.cliques[k]), ("#", v.name)).T
    return out


def marginals(tree: JunctionTree, variables: Sequence[ChanceVariable],
              findings: Sequence[Finding]) -> tuple[dict[str, np.ndarray], float]:
    """P(v | e) of every variable and P(e), from one calibration."""
    beliefs = calibrated(tree, variables, None, findings)
    p_e = float(beliefs[0].sum())
    if not p_e > 0:
        raise ValueError("the reports taken in are impossible together under the task's network")
    out = {}
    for v in variables:
        k = tree.holder[v.name]
        out[v.name] = _summed(beliefs[k], ("#", *tree.cliques[k]), ("#", v.name))[0] / p_e
    return out, p_e
