"""A junction tree of a network's variables, calibrated once for every state of a hypothesis.

The value of observing any node O before a decision whose utility depends on one
hypothesis variable H needs only P(O, H | e) (sec. 3.3, eq. 4.2 with a report about
O): sum_x max_a sum_h P(x | o) P(o, h | e) U(a, h).  Rooted at a clique that holds
H, one collect pass (no H axis: nothing below the root depends on H's state) and
one distribute pass whose messages keep H as an axis give P(C, H, e) for every
clique C, and so P(O, H, e) for every node O at once.  This is the |H| evidence
cases H = h calibrated as one batch, without the cases' diagonal in the cliques
that hold H.

The tree is built the usual way: the moral graph, an elimination order that adds
the least fill-in (ties: the smallest clique), the maximal cliques of that order,
and a spanning tree of the cliques of maximal separators.  Each table P(v | parents) and each finding's
likelihood is multiplied into one clique that holds its variables.  Messages are
Shafer-Shenoy's, so that no table is divided, and each is one ``numpy.einsum``
over its clique's table and the messages into it.

>>> import numpy as np
>>> from sensorplan.influence.chance import ChanceVariable
>>> rain = ChanceVariable.root("rain", ("yes", "no"), np.array([0.2, 0.8]))
>>> wet = ChanceVariable("wet", ("yes", "no"), ("rain",), np.array([[0.9, 0.1], [0.1, 0.9]]))
>>> pairs = pair_marginals(build((rain, wet)), (rain, wet), "rain", ())
>>> pairs["wet"].round(6).tolist()  # P(wet, rain)
[[0.18, 0.08], [0.02, 0.72]]
"""

from __future__ import annotations

import functools
import heapq
import math
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

import numpy as np

from . import chance, dense
from .chance import ChanceVariable, Structure
from .limits import MAX_TABLE_ENTRIES, check_size
from .sensing import Finding

try:  # numpy's own contraction, without ``numpy.einsum``'s checks of its arguments (a third of a message's time)
    from numpy._core.multiarray import c_einsum as _einsum
except ImportError:  # pragma: no cover - another numpy's layout: the public function, which calls it
    _einsum = np.einsum


@dataclass(frozen=True, eq=False)
class JunctionTree:
    """Cliques (variable names, in the network's order), the tree's edges, and where each table goes."""

    cliques: tuple[tuple[str, ...], ...]
    #: Each clique's neighbours in the tree.
    neighbours: tuple[tuple[int, ...], ...]
    #: variable -> a clique that holds its family, which its table P(v | parents) is multiplied into.
    home: Mapping[str, int]
    #: variable -> the smallest clique that holds it, for its marginals.
    holder: Mapping[str, int]
    #: The network's structure the tree is of: (name, states, parents) per variable, in order.
    structure: Structure


def _bits(mask: int) -> Iterator[int]:
    """The positions of the set bits of ``mask``, lowest first."""
    while mask:
        low = mask & -mask
        yield low.bit_length() - 1
        mask ^= low


def _eliminated(cards: Sequence[int], adjacent: list[int]) -> tuple[list[int], list[int], list[list[int]]]:
    """The elimination order of least fill-in (ties: the smallest clique, then the first variable), and each
    variable's clique when it is eliminated, as a bit mask over the variables and as their numbers in
    order.  ``adjacent`` is the moral graph as each variable's neighbours' mask; each neighbourhood is kept
    as a set too, to walk it."""
    near_sets = [set(_bits(m)) for m in adjacent]

    def cost(v: int) -> tuple[int, int, int]:
        mask, fill, weight = adjacent[v], 0, cards[v]
        for a in near_sets[v]:
            fill += (mask & ~adjacent[a]).bit_count() - 1  # a is in its own neighbours' mask, not its own
            weight *= cards[a]
        return fill // 2, weight, v

    current = [cost(v) for v in range(len(cards))]
    heap = list(current)
    heapq.heapify(heap)
    order: list[int] = []
    cliques = [0] * len(cards)
    members: list[list[int]] = [[] for _ in cards]
    gone = 0
    while heap:
        entry = heapq.heappop(heap)
        v = entry[2]
        if gone >> v & 1 or current[v] != entry:
            continue
        near, mask = near_sets[v], adjacent[v]
        cliques[v] = mask | 1 << v
        members[v] = sorted((*near, v))
        order.append(v)
        gone |= 1 << v
        touched = mask
        for a in near:
            others = near_sets[a]
            others |= near
            others.discard(a)
            others.discard(v)
            adjacent[a] = (adjacent[a] | mask) & ~(1 << a | 1 << v)
            touched |= adjacent[a]
        # A neighbour's neighbourhood changed; a node beside two of them may have lost fill-in.
        for u in _bits(touched & ~gone):
            if mask >> u & 1 or (adjacent[u] & mask).bit_count() >= 2:
                new = cost(u)
                if new != current[u]:
                    current[u] = new
                    heapq.heappush(heap, new)
    return order, cliques, members


def build(variables: Sequence[ChanceVariable], together: Sequence[Sequence[str]] = ()) -> JunctionTree:
    """The junction tree of ``variables`` (a network: every parent among them), with each set of variables in
    ``together`` (what a finding speaks of) inside one clique.

    A tree depends only on the network's structure (names, states' counts, parents) and on ``together``,
    not on its tables: the planner values the same network cycle after cycle, so the trees of the last
    :data:`TREES_KEPT` structures are kept, by structure, for the process.
    """
    return _built(chance.structure(variables), tuple(tuple(t) for t in together))


#: Junction trees kept by network structure (:func:`build`): a planner has a network or a few.
TREES_KEPT = 16


@functools.lru_cache(maxsize=TREES_KEPT)
def _built(structure: Structure,
           together: tuple[tuple[str, ...], ...]) -> JunctionTree:
    """The junction tree of a network's ``structure`` ((name, states, parents) per variable): :func:`build`."""
    names = [name for name, _, _ in structure]
    index = {n: i for i, n in enumerate(names)}
    cards = [card for _, card, _ in structure]
    adjacent = [0] * len(names)
    # Moralise: a variable with its parents, and the parents with each other; so too each set of variables
    # a finding is about, so that one clique holds it.
    for family in [[name, *parents] for name, _, parents in structure] + [list(t) for t in together]:
        mask = 0
        for n in family:
            mask |= 1 << index[n]
        for n in family:
            adjacent[index[n]] |= mask & ~(1 << index[n])
    order, masks, members = _eliminated(cards, adjacent)
    position = [0] * len(order)
    for k, v in enumerate(order):
        position[v] = k
    # A variable's clique is not maximal exactly when it is the clique of a variable eliminated just before
    # it, less that variable (the elimination tree: each clique's parent is its first-eliminated neighbour).
    inside = set()
    for v in order:
        if len(members[v]) > 1:
            parent = min((a for a in members[v] if a != v), key=position.__getitem__)
            if masks[parent] & ~masks[v] == 0:
                inside.add(parent)
    chosen = [v for v in order if v not in inside]
    kept = [masks[v] for v in chosen]
    sizes = [math.prod([cards[a] for a in members[v]]) for v in chosen]
    holding: list[list[int]] = [[] for _ in names]
    for k, v in enumerate(chosen):
        for a in members[v]:
            holding[a].append(k)
    # Kruskal's algorithm on separator sizes: a spanning tree of maximal separators is a junction tree.  Of
    # equal separators the smaller cliques are joined first, so that a large clique has few neighbours
    # (a clique's messages cost its size times its neighbours); pieces that share no variable are joined
    # by empty separators last.
    pairs = {(i, j) for ks in holding for x, i in enumerate(ks) for j in ks[x + 1:]}
    ranked = sorted(((-(kept[i] & kept[j]).bit_count(), sizes[i] + sizes[j], i, j) for i, j in pairs))
    ranked += [(0, sizes[0] + sizes[j], 0, j) for j in range(1, len(kept))]
    root = list(range(len(kept)))

    def find(k: int) -> int:
        while root[k] != k:
            root[k] = root[root[k]]
            k = root[k]
        return k

    neighbours: list[list[int]] = [[] for _ in kept]
    edges = 0
    for _, _, i, j in ranked:
        if edges == len(kept) - 1:
            break
        a, b = find(i), find(j)
        if a != b:
            root[a] = b
            neighbours[i].append(j)
            neighbours[j].append(i)
            edges += 1
    home = {}
    for name, _, parents in structure:
        wanted = 0
        for n in (name, *parents):
            wanted |= 1 << index[n]
        home[name] = min((k for k in holding[index[name]] if wanted & ~kept[k] == 0), key=sizes.__getitem__)
    holder = {n: min(holding[i], key=sizes.__getitem__) for i, n in enumerate(names)}
    return JunctionTree(tuple(tuple(names[a] for a in members[v]) for v in chosen),
                        tuple(tuple(sorted(n)) for n in neighbours), MappingProxyType(home),
                        MappingProxyType(holder), structure)


#: A clique's tables are multiplied once into one table when it has at least this many entries; a smaller
#: clique's tables join each of its contractions instead (fewer calls, where the calls cost the most).
POTENTIAL_ENTRIES = 1024


@dataclass(frozen=True)
class Calibration:
    """A calibrated tree: each clique's tables and the messages into it, from which any clique's belief
    P(C [, H], e) is one contraction (:meth:`belief`).

    Each clique numbers its scope's variables from 0 for ``numpy.einsum`` (the plan's ``local``); its
    tables and the messages into it are kept with their labels in that numbering, ready to contract.
    """

    tree: JunctionTree
    #: What the calibration did that depends on no table (:class:`_Plan`).
    plan: "_Plan"
    #: Each clique's tables, table and labels in turn: their product is its potential.
    factors: tuple[tuple[Any, ...], ...]
    #: (from, to) -> the message and its labels in the receiver's numbering.
    messages: Mapping[tuple[int, int], tuple[np.ndarray, list[int]]]

    @property
    def hypothesis(self) -> int | None:
        """The hypothesis's number, or None."""
        return self.plan.hypothesis

    def contract(self, clique: int, without: int, out: Sequence[int]) -> np.ndarray:
        """The clique's tables times the messages into it (but from ``without``), summed down to ``out``
        (numbers in the network's order)."""
        local = self.plan.local[clique]
        return self.contract_local(clique, without, [local[a] for a in out])

    def contract_local(self, clique: int, without: int, out: list[int]) -> np.ndarray:
        """:meth:`contract` with ``out`` in the clique's own numbering."""
        args = list(self.factors[clique])
        for k in self.plan.inputs[clique]:
            if k != without:
                args += self.messages[(k, clique)]
        return _einsum(*args, out)

    def belief(self, clique: int, keep: Sequence[int] | None = None) -> np.ndarray:
        """P(C, e) (with H as a last axis when the clique lacks it), or summed down to ``keep``."""
        return self.contract(clique, -1, self.plan.scopes[clique] if keep is None else keep)


@dataclass(frozen=True)
class _Plan:
    """What a calibration does that depends only on the tree, the network's structure, the hypothesis and
    the findings' variables, not on any table: each clique's scope and numbering, what is multiplied into
    it, and the messages in the order they are sent."""

    scopes: tuple[tuple[int, ...], ...]
    local: tuple[Mapping[int, int], ...]
    #: Per clique, each table's source and labels in the clique's numbering: ("cpt", variable),
    #: ("finding", k), or ("ones", array) for a variable no table of the clique covers.
    tables: tuple[tuple[tuple[tuple[str, Any], list[int]], ...], ...]
    #: Per clique, its labels when its tables are multiplied into one first (a large clique), else None.
    product: tuple[list[int] | None, ...]
    #: (sender, receiver, the labels summed to in the sender's numbering, and in the receiver's), collect
    #: then distribute; a collect message that is all 1 is not sent.
    messages: tuple[tuple[int, int, list[int], list[int]], ...]
    #: Per clique, the neighbours whose messages it receives.
    inputs: tuple[tuple[int, ...], ...]
    #: Per clique that holds variables: what its belief is summed to (their labels in its numbering, H's
    #: last when there is a hypothesis), the numbers of the variables it holds but H in that order, and
    #: whether it holds H.
    reads: tuple[tuple[int, list[int], tuple[int, ...], bool], ...]
    hypothesis: int | None


class _Unplaced(Exception):
    """The finding numbered ``args[0]`` is about variables no clique holds."""


@functools.lru_cache(maxsize=4 * TREES_KEPT)
def _plan(tree: JunctionTree, structure: Structure, hypothesis: str | None,
          finding_variables: tuple[tuple[str, ...], ...]) -> _Plan:
    """The calibration's plan (:class:`_Plan`), made once per tree (the trees are kept, :func:`build`),
    structure, hypothesis and findings' variables."""
    index = {name: i for i, (name, _, _) in enumerate(structure)}
    cards = [card for _, card, _ in structure]
    h = index[hypothesis] if hypothesis is not None else None
    labels = [tuple(index[n] for n in c) for c in tree.cliques]
    scopes = tuple(c + (h,) if h is not None and h not in c else c for c in labels)
    sizes = [math.prod(cards[a] for a in c) for c in scopes]
    largest = max(range(len(scopes)), key=sizes.__getitem__)
    check_size("the junction tree's largest clique", [structure[a][0] for a in scopes[largest]], sizes[largest])
    local = tuple({a: k for k, a in enumerate(c)} for c in scopes)
    placed: list[list[tuple[tuple[str, Any], tuple[int, ...]]]] = [[] for _ in labels]
    for i, (name, _, parents) in enumerate(structure):
        placed[tree.home[name]].append((("cpt", i), (i, *(index[p] for p in parents))))
    sets = [set(c) for c in labels]
    for k, variables in enumerate(finding_variables):
        wanted = {index[n] for n in variables}
        into = min((j for j, c in enumerate(sets) if wanted <= c), key=sizes.__getitem__, default=None)
        if into is None:
            raise _Unplaced(k)
        placed[into].append((("finding", k), tuple(index[n] for n in variables)))
    tables, product = [], []
    for k, c in enumerate(labels):
        covered = {a for _, ls in placed[k] for a in ls}
        ones = [(("ones", _read_only(np.ones(cards[a]))), (a,)) for a in c if a not in covered]
        clique = placed[k] + ones
        tables.append(tuple((source, [local[k][a] for a in ls]) for source, ls in clique))
        product.append([local[k][a] for a in c] if len(clique) > 1 and sizes[k] >= POTENTIAL_ENTRIES else None)
    root = tree.holder[hypothesis] if hypothesis is not None else 0
    visit: list[tuple[int, int]] = []
    stack, seen = [(root, -1)], {root}
    while stack:
        node, parent = stack.pop()
        visit.append((node, parent))
        for k in tree.neighbours[node]:
            if k not in seen:
                seen.add(k)
                stack.append((k, node))
    order = [(n, p) for n, p in reversed(visit) if p >= 0]  # (child, parent), children first
    # A collect message from a subtree with no finding, whose tables' own variables are all summed out, is
    # all 1 (each P(v | parents) sums to 1, the last in the network's order first): it is not sent.
    own = [{i for (kind, i), _ in placed[k] if kind == "cpt"} for k in range(len(labels))]
    observed = [any(kind == "finding" for (kind, _), _ in placed[k]) for k in range(len(labels))]
    messages = []
    for child, parent in order:  # collect: below the root nothing depends on H's state
        out = [a for a in labels[child] if a in sets[parent]]
        if observed[child] or own[child] & set(out):
            messages.append((child, parent, [local[child][a] for a in out], [local[parent][a] for a in out]))
        own[parent] |= own[child]
        observed[parent] = observed[parent] or observed[child]
    for child, parent in reversed(order):  # distribute: each message keeps H
        out = [a for a in labels[parent] if a in sets[child]]
        if h is not None and h not in out:
            out.append(h)
        messages.append((parent, child, [local[parent][a] for a in out], [local[child][a] for a in out]))
    inputs: list[list[int]] = [[] for _ in labels]
    for sender, receiver, _, _ in messages:
        inputs[receiver].append(sender)
    held: dict[int, list[int]] = {}
    for i, (name, _, _) in enumerate(structure):
        held.setdefault(tree.holder[name], []).append(i)
    reads = []
    for k, members in held.items():
        kept = tuple(a for a in members if a != h)
        reads.append((k, [local[k][a] for a in (*kept, h) if a is not None], kept, h in members))
    return _Plan(scopes, local, tuple(tables), tuple(product), tuple(messages),
                 tuple(tuple(sorted(i)) for i in inputs), tuple(reads), h)


def _read_only(array: np.ndarray) -> np.ndarray:
    array.setflags(write=False)
    return array


def calibrated(tree: JunctionTree, variables: Sequence[ChanceVariable], hypothesis: str | None = None,
               findings: Sequence[Finding] = (), states: Sequence[int] | None = None) -> Calibration:
    """The tree calibrated for the network times ``findings``: with a ``hypothesis``, for each of its states,
    or for those numbered ``states`` alone.

    Everything but the tables' numbers is planned once (:func:`_plan`); each call multiplies the tables in
    and sends the messages.  A calibration for some of H's states is one of the network whose tables are cut
    to them along H's axis (H's own, its children's, the findings' about it): P(C, H = h, e) of each h kept
    is a sum of the same products, and the cliques' tables shrink by as much.
    """
    if states is None:
        plan = _planned(tree, variables, hypothesis, findings)
        sources = {"cpt": [v.cpt for v in variables], "finding": [f.likelihood for f in findings]}
    else:
        assert hypothesis is not None
        plan = _planned(tree, variables, hypothesis, findings, len(states))
        kept = np.asarray(states)
        sources = {"cpt": [_cut(v.cpt, (v.name, *v.parents), hypothesis, kept) for v in variables],
                   "finding": [_cut(f.likelihood, f.variables, hypothesis, kept) for f in findings]}
    factors = []
    for clique, labels in zip(plan.tables, plan.product):
        args: list[Any] = []
        for (kind, what), ls in clique:
            args += [what if kind == "ones" else sources[kind][what], ls]
        factors.append(tuple(args) if labels is None else (_einsum(*args, labels), labels))
    messages: dict[tuple[int, int], tuple[np.ndarray, list[int]]] = {}
    calibration = Calibration(tree, plan, tuple(factors), messages)
    for sender, receiver, out, into in plan.messages:
        messages[(sender, receiver)] = (calibration.contract_local(sender, receiver, out), into)
    return calibration


def _cut(table: np.ndarray, axes: Sequence[str], hypothesis: str, kept: np.ndarray) -> np.ndarray:
    """``table`` (one axis per name in ``axes``) with only the ``kept`` states of H on H's axis."""
    return np.take(table, kept, axis=list(axes).index(hypothesis)) if hypothesis in axes else table


def _planned(tree: JunctionTree, variables: Sequence[ChanceVariable], hypothesis: str | None,
             findings: Sequence[Finding], hypothesis_states: int | None = None) -> _Plan:
    """The plan of calibrating ``tree`` (built for ``variables``'s structure) for ``hypothesis`` and
    ``findings``; for ``hypothesis_states`` of H's states at a time when given."""
    if len(variables) != len(tree.structure):
        raise ValueError(f"the tree is of {len(tree.structure)} variables, not {len(variables)}")
    structure = tree.structure
    if hypothesis_states is not None:
        structure = tuple((n, hypothesis_states if n == hypothesis else c, p) for n, c, p in structure)
    try:
        return _plan(tree, structure, hypothesis, tuple(tuple(f.variables) for f in findings))
    except _Unplaced as unplaced:
        f = findings[unplaced.args[0]]
        raise ValueError(f"the finding {f.name} is about {', '.join(f.variables)}, which no clique holds") from None


def _held(calibration: Calibration) -> list[tuple[int, np.ndarray]]:
    """Each variable's number and its table P(v [, H], e), read off its holder's belief: one contraction
    per clique, down to the variables it holds (and H), and their tables in one product
    (:func:`~sensorplan.influence.dense.axis_marginals`)."""
    plan = calibration.plan
    h = plan.hypothesis
    out: list[tuple[int, np.ndarray]] = []
    for k, labels, kept, holds_h in plan.reads:
        belief = calibration.contract_local(k, -1, labels)
        if h is None:
            out += zip(kept, [belief] if len(kept) == 1 else [t[:, 0] for t in dense.axis_marginals(belief[..., None])])
            continue
        tables = [belief] if len(kept) == 1 else dense.axis_marginals(belief) if kept else []
        out += zip(kept, tables)
        if holds_h:
            out.append((h, tables[0].sum(axis=0) if kept else belief))
    return out


@functools.lru_cache(maxsize=4 * TREES_KEPT)
def per_state_entries(tree: JunctionTree, hypothesis: str) -> tuple[int, tuple[str, ...]]:
    """The entries of the largest clique's table for one state of H, and its variables: what a calibration
    for k of H's states needs k times (the cliques that lack H gain its axis).

    Examples
    --------
    >>> import numpy as np
    >>> from sensorplan.influence.chance import ChanceVariable
    >>> rain = ChanceVariable.root("rain", ("yes", "no"), np.array([0.2, 0.8]))
    >>> wet = ChanceVariable("wet", ("yes", "no", "soaked"), ("rain",), np.full((3, 2), 1 / 3))
    >>> per_state_entries(build((rain, wet)), "rain")  # the clique {rain, wet}: 3 entries for each rain
    (3, ('rain', 'wet'))
    """
    cards = {name: card for name, card, _ in tree.structure}
    sizes = [math.prod(cards[n] for n in c if n != hypothesis) for c in tree.cliques]
    largest = max(range(len(sizes)), key=sizes.__getitem__)
    return sizes[largest], tuple(dict.fromkeys((*tree.cliques[largest], hypothesis)))


def pair_marginals(tree: JunctionTree, variables: Sequence[ChanceVariable], hypothesis: str,
                   findings: Sequence[Finding], limit: int = MAX_TABLE_ENTRIES) -> dict[str, np.ndarray]:
    """P(O, H, e) of every variable O, shape (|O|, |H|) (P(H, H, e) is diagonal): from one calibration for
    every state of H, or, where its cliques would pass ``limit`` entries, from as few calibrations for some
    of H's states at a time as keep every clique within it.  Refused (:class:`~.limits.TooLarge`) only
    where one state of H at a time would pass it."""
    one, names = per_state_entries(tree, hypothesis)
    check_size(f"one state of the hypothesis {hypothesis} at a time, the junction tree's largest clique", names,
               one, limit)
    card = next(c for n, c, _ in tree.structure if n == hypothesis)
    step = max(1, limit // one)
    if step >= card:
        calibration = calibrated(tree, variables, hypothesis, findings)
        h = calibration.hypothesis
        return {variables[i].name: np.diag(t) if i == h else t for i, t in _held(calibration)}
    pieces: dict[int, list[np.ndarray]] = {}
    h = None
    for start in range(0, card, step):
        calibration = calibrated(tree, variables, hypothesis, findings, range(start, min(card, start + step)))
        h = calibration.hypothesis
        for i, t in _held(calibration):
            pieces.setdefault(i, []).append(t)
    return {variables[i].name: np.diag(np.concatenate(ts)) if i == h else np.concatenate(ts, axis=1)
            for i, ts in pieces.items()}


def marginals(tree: JunctionTree, variables: Sequence[ChanceVariable],
              findings: Sequence[Finding]) -> tuple[dict[str, np.ndarray], float]:
    """P(v | e) of every variable and P(e), from one calibration."""
    out = {variables[i].name: t for i, t in _held(calibrated(tree, variables, None, findings))}
    p_e = float(out[variables[0].name].sum())
    if not p_e > 0:
        raise ValueError("the reports taken in are impossible together under the task's network")
    return {n: p / p_e for n, p in out.items()}, p_e
