"""Decision trees as networkx ``DiGraph``s, and averaging out and folding back.

A tree is a plain ``nx.DiGraph`` whose graph attribute ``root`` names the root node.
Nodes carry ``kind`` (``decision``, ``chance`` or ``terminal``) and ``label``
(the variable, or a caption for a terminal); terminals carry ``utility``.  Edges
carry ``label`` (the action or state), ``cost`` and, out of chance nodes,
``probability``.  :func:`fold_back` sets every node's ``value`` and marks each
decision edge ``optimal`` True or False.

Builders: :func:`add_decision`, :func:`add_chance` and :func:`add_terminal` for trees
drawn by hand (figs. 2.1-2.5); :func:`decision_tree` for the full tree of an
influence diagram; :func:`myopic_tree` for the myopic sensor-planning tree of
fig. 3.1 / 4.4.  Readers and writers live in :mod:`sensorplan.influence.treeio`.

Example, fig. 2.2:

>>> t = new_tree()
>>> root = add_decision(t, "NN")
>>> l1 = add_chance(t, "L1", root, branch="a1")
>>> l2 = add_chance(t, "L2", root, branch="a2")
>>> for lottery, outcomes in ((l1, ((0.5, 100), (0.5, 20))), (l2, ((0.4, 500), (0.6, 10)))):
...     for p, prize in outcomes:
...         _ = add_terminal(t, prize, lottery, branch=f"${prize}", probability=p)
>>> fold_back(t)
206.0
>>> [t.edges[e]["label"] for e in t.out_edges(root) if t.edges[e]["optimal"]]
['a2']
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterator
from typing import TYPE_CHECKING

import networkx as nx
import numpy as np

from . import values
from .limits import MAX_TREE_NODES, check_size
from .values import PROBABILITY_TOLERANCE

if TYPE_CHECKING:
    from .diagram import InfluenceDiagram
    from .engines import Engine
    from .sensing import SensingProblem

DECISION, CHANCE, TERMINAL = "decision", "chance", "terminal"
KINDS = (DECISION, CHANCE, TERMINAL)


# -- building by hand ---------------------------------------------------------------
def new_tree(name: str = "") -> nx.DiGraph:
    """An empty decision tree."""
    tree: nx.DiGraph = nx.DiGraph(name=name)
    tree.graph["root"] = -1
    return tree


def _add(
    tree: nx.DiGraph,
    kind: str,
    label: str,
    parent: int | None,
    branch: str | None,
    probability: float | None,
    cost: float,
    **attributes: object,
) -> int:
    node = tree.number_of_nodes()
    tree.add_node(node, kind=kind, label=str(label), **attributes)
    if parent is None:
        if tree.graph.get("root", -1) != -1:
            raise ValueError("the tree already has a root; give a parent")
        tree.graph["root"] = node
        return node
    parent_kind = tree.nodes[parent]["kind"]
    if parent_kind == TERMINAL:
        raise ValueError("a terminal node has no branches")
    edge: dict[str, object] = {"label": str(branch if branch is not None else ""), "cost": float(cost)}
    if parent_kind == CHANCE:
        if probability is None:
            raise ValueError("a branch out of a chance node needs a probability")
        edge["probability"] = float(probability)
    elif probability is not None:
        raise ValueError("a branch out of a decision node has no probability")
    tree.add_edge(parent, node, **edge)
    return node


def add_decision(tree, label, parent=None, *, branch=None, probability=None, cost=0.0) -> int:
    """Add a decision node (a box), under ``parent`` by the branch ``branch``."""
    return _add(tree, DECISION, label, parent, branch, probability, cost)


def add_chance(tree, label, parent=None, *, branch=None, probability=None, cost=0.0) -> int:
    """Add a chance node (a circle), under ``parent`` by the branch ``branch``."""
    return _add(tree, CHANCE, label, parent, branch, probability, cost)


def add_terminal(tree, utility, parent=None, *, branch=None, probability=None, cost=0.0, label=None) -> int:
    """Add a terminal node paying ``utility``."""
    caption = label if label is not None else f"{float(utility):g}"
    return _add(tree, TERMINAL, caption, parent, branch, probability, cost, utility=float(utility))


# -- averaging out and folding back -------------------------------------------------
def _post_order(tree: nx.DiGraph) -> Iterator[int]:
    return nx.dfs_postorder_nodes(tree, tree.graph["root"])


def fold_back(tree: nx.DiGraph) -> float:
    """Average out chance nodes and fold back decisions; return the root's value.

    Chance node: sum over branches of probability * (child value - branch cost).
    Decision node: Bayes decision rule (eq. 2.4-2.5), the max over branches of
    (child value - branch cost); ties go to the first branch.  A decision node
    with ``rule == "ratio"`` (the sensory-action root under eq. 4.2-4.4) instead
    scores each branch by (child value - branch ``baseline``) / branch cost and
    scores the branch marked ``uninformed`` by the node's ``delta`` (eq. 4.3);
    its value is the chosen child's value, costs not subtracted (sec. 4.3: the
    ratio needs no common currency of utility and cost).

    Examples
    --------
    >>> tree = new_tree()
    >>> root = add_decision(tree, "buy?")
    >>> chance = add_chance(tree, "lottery", root, branch="buy", cost=10.0)
    >>> _ = add_terminal(tree, 100.0, chance, branch="win", probability=0.5)
    >>> _ = add_terminal(tree, 20.0, chance, branch="lose", probability=0.5)
    >>> _ = add_terminal(tree, 0.0, root, branch="keep the money")
    >>> fold_back(tree), optimal_path(tree)
    (50.0, ['buy'])
    """
    for node in _post_order(tree):
        data = tree.nodes[node]
        kind = data["kind"]
        if kind not in KINDS:
            raise ValueError(f"node {node}: unknown kind {kind!r}")
        out = list(tree.out_edges(node))
        if kind == TERMINAL:
            if out:
                raise ValueError(f"node {node}: a terminal node has branches")
            data["value"] = float(data["utility"])
            continue
        if not out:
            raise ValueError(f"node {node} ({data['label']}) has no branches")
        if kind == CHANCE:
            p = np.array([tree.edges[e]["probability"] for e in out])
            if np.any(p < 0) or abs(p.sum() - 1.0) > PROBABILITY_TOLERANCE:
                raise ValueError(f"chance node {node} ({data['label']}): branch probabilities sum to {p.sum()}")
            child = np.array([tree.nodes[v]["value"] - tree.edges[u, v]["cost"] for u, v in out])
            data["value"] = float(p @ child)
            continue
        if data.get("rule", "max") == "ratio":
            scores = []
            for u, v in out:
                e = tree.edges[u, v]
                if e.get("uninformed", False):
                    scores.append(float(data["delta"]))
                else:
                    scores.append(values.investment_ratio(tree.nodes[v]["value"] - e["baseline"], e["cost"]))
                e["score"] = scores[-1]
            best = int(np.argmax(scores))
            data["value"] = float(tree.nodes[out[best][1]]["value"])
            data["score"] = float(scores[best])
        else:
            scores = [tree.nodes[v]["value"] - tree.edges[u, v]["cost"] for u, v in out]
            best = int(np.argmax(scores))
            data["value"] = float(scores[best])
        for i, edge in enumerate(out):
            tree.edges[edge]["optimal"] = i == best
    return float(tree.nodes[tree.graph["root"]]["value"])


def propagate_costs(tree: nx.DiGraph) -> nx.DiGraph:
    """A copy with every branch cost moved onto the terminals below it (fig. 2.4 -> 2.5).

    Folding back either tree gives the same values at the decision nodes.
    """
    out = tree.copy()
    root = out.graph["root"]
    for node in nx.dfs_preorder_nodes(out, root):
        paid = out.nodes[node].pop("_paid", 0.0)
        if out.nodes[node]["kind"] == TERMINAL:
            out.nodes[node]["utility"] -= paid
            out.nodes[node].pop("value", None)
            continue
        for _, child in out.out_edges(node):
            out.nodes[child]["_paid"] = paid + out.edges[node, child]["cost"]
            out.edges[node, child]["cost"] = 0.0
    return out


def compose(label: str, branches: dict[str, nx.DiGraph], costs: dict[str, float] | None = None) -> nx.DiGraph:
    """A new decision node ``label`` whose branches lead to copies of the given trees.

    The tree of "buy the information or not" (fig. 2.6-2.7) is ``compose("NN",
    {"a_not": without, "a_buy": with_info})``.  Returned folded back.
    """
    tree = new_tree(label)
    root = add_decision(tree, label)
    for branch, sub in branches.items():
        offset = tree.number_of_nodes()
        mapping = {n: n + offset for n in sub}
        tree.add_nodes_from((mapping[n], dict(d)) for n, d in sub.nodes(data=True))
        tree.add_edges_from((mapping[u], mapping[v], dict(d)) for u, v, d in sub.edges(data=True))
        tree.add_edge(root, mapping[sub.graph["root"]], label=branch, cost=float((costs or {}).get(branch, 0.0)))
    fold_back(tree)
    return tree


def optimal_path(tree: nx.DiGraph) -> list[str]:
    """The labels of the optimal branches from the root while they are decisions."""
    labels = []
    node = tree.graph["root"]
    while tree.nodes[node]["kind"] == DECISION:
        chosen = [v for v in tree.successors(node) if tree.edges[node, v].get("optimal")]
        if not chosen:
            break
        labels.append(tree.edges[node, chosen[0]]["label"])
        node = chosen[0]
    return labels


# -- the full tree of an influence diagram ------------------------------------------
def decision_tree(diagram: InfluenceDiagram) -> nx.DiGraph:
    """The full decision tree of ``diagram``, folded back.

    Levels follow :meth:`InfluenceDiagram.temporal_order`; branch probabilities are
    P(variable | everything earlier on the path).  Below a branch of probability
    zero the conditionals are undefined and are drawn uniform (they carry no
    weight).  The size is the product of all the variables' state counts: meant
    for small diagrams.

    Examples
    --------
    >>> from sensorplan.influence import examples
    >>> tree = decision_tree(examples.two_lotteries())
    >>> tree.number_of_nodes(), round(tree.nodes[tree.graph["root"]]["value"], 6), optimal_path(tree)
    (7, 206.0, ['a2'])
    """
    decisions = [d.name for d in diagram.decisions]
    chance = list(diagram.chance_variables)
    leaves = math.prod(diagram.network.card(n) for n in decisions + chance)
    check_size("the decision tree", decisions + chance, 2 * leaves, MAX_TREE_NODES, "nodes")
    joint = diagram.joint_array()
    utility = diagram.utility_array()
    order = diagram.temporal_order()
    tree = new_tree("decision tree")

    def grow(level: int, parent: int | None, branch: str | None, probability: float | None,
             chosen: dict[str, int]) -> None:
        if level == len(order):
            index = tuple(chosen[n] for n in decisions + chance)
            add_terminal(tree, utility[index], parent, branch=branch, probability=probability)
            return
        kind, name = order[level]
        if kind == "decision":
            node = add_decision(tree, name, parent, branch=branch, probability=probability)
            for i, action in enumerate(diagram.states(name)):
                grow(level + 1, node, action, None, {**chosen, name: i})
            return
        node = add_chance(tree, name, parent, branch=branch, probability=probability)
        conditional = _conditional(joint, decisions, chance, chosen, name)
        for i, state in enumerate(diagram.states(name)):
            grow(level + 1, node, state, float(conditional[i]), {**chosen, name: i})

    grow(0, None, None, None, {})
    fold_back(tree)
    return tree


def _conditional(joint, decisions, chance, chosen, name) -> np.ndarray:
    """P(name | the chance states and decisions chosen so far) from the joint array."""
    index: list[object] = [chosen.get(d, 0) for d in decisions]
    index += [chosen[c] if c in chosen else slice(None) for c in chance]
    part = joint[tuple(index)]
    free = [c for c in chance if c not in chosen]
    keep = free.index(name)
    marginal = part.sum(axis=tuple(i for i in range(len(free)) if i != keep))
    total = marginal.sum()
    if total <= 0:
        return np.full(marginal.shape, 1.0 / marginal.size)
    return marginal / total


# -- the myopic tree of fig. 3.1 / 4.4 ----------------------------------------------
SENSORY_ACTION, REPORT, ACTUATOR_ACTION, STATE = "sensory action", "report", "actuator action", "state"
UNINFORMED = "A0"


def myopic_tree(
    problem: SensingProblem,
    semantics: str | None = None,
    criterion: str = "ratio",
    engine: "str | Engine" = "auto",
) -> nx.DiGraph:
    """The myopic decision tree: sensory action -> report -> actuator action -> state.

    The root chooses between acting now (branch ``A0``) and each sensory action of
    ``problem``.  ``criterion="ratio"`` ranks them by EVSI / cost against Delta
    (eq. 4.2-4.4); ``criterion="cost"`` by EU(A_i) = value - C(A_i) against
    EU(A_0) (eq. 3.3-3.4).  Under ``paper`` semantics a sensory action's branch
    carries only the states and utilities of the variables it testifies about
    (fig. 4.4); under ``joint`` (default: the problem's semantics) every branch
    carries all the variables in a utility.  A state node branches over their
    combinations, with the posterior that ``engine`` gives (after the findings, and
    the report on the branch).  Returned folded back.

    Examples
    --------
    >>> from sensorplan.influence import examples
    >>> tree = myopic_tree(examples.godfather_problem())
    >>> optimal_path(tree), round(tree.nodes[tree.graph["root"]]["value"], 6)
    (['perfect'], 89.2)
    """
    from .engines import choose
    from .sensing import check_semantics

    semantics = problem.semantics if semantics is None else semantics
    check_semantics(semantics)
    if criterion not in ("ratio", "cost"):
        raise ValueError(f"criterion must be 'ratio' or 'cost', got {criterion!r}")
    answers = choose(engine, problem).engine
    aim = [v.name for v in problem.variables if np.any(problem.utilities[v.name])]
    owned = {s.name: [n for n in problem.aim(s, semantics) if n in aim] for s in problem.sensing}
    cards = {v.name: len(v.states) for v in problem.variables}
    p = len(problem.actions)
    nodes = 2 + p * (1 + math.prod(cards[n] for n in aim))
    for s in problem.sensing:
        nodes += 1 + len(s.reports) * (1 + p * (1 + math.prod(cards[n] for n in owned[s.name])))
    check_size("the myopic decision tree", aim, nodes, MAX_TREE_NODES, "nodes")
    tree = new_tree("myopic decision tree")
    tree.graph["semantics"] = semantics
    root = add_decision(tree, SENSORY_ACTION)
    if criterion == "ratio":
        tree.nodes[root].update(rule="ratio", delta=float(problem.delta))
    a0 = add_decision(tree, ACTUATOR_ACTION, root, branch=UNINFORMED)
    tree.edges[root, a0]["uninformed"] = True
    _state_branches(tree, a0, problem, aim, answers.posterior(problem, aim))
    valued = answers.valuation(problem, semantics)
    for i, s in enumerate(problem.sensing):
        report = add_chance(tree, REPORT, root, branch=s.name, cost=problem.action_cost(s))
        tree.edges[root, report]["baseline"] = float(valued.eu_baseline[i])
        probabilities = answers.report_probabilities(problem, s.name)
        for j, x in enumerate(s.reports):
            p_x = float(probabilities[j])
            given = problem.with_findings(s.finding(x)) if p_x > 0 else problem
            act = add_decision(tree, ACTUATOR_ACTION, report, branch=x, probability=p_x)
            _state_branches(tree, act, problem, owned[s.name], answers.posterior(given, owned[s.name]))
    fold_back(tree)
    return tree


def _state_branches(tree, node, problem: SensingProblem, names: list[str], distribution: np.ndarray) -> None:
    """Actuator actions under ``node``, each followed by the state node over ``names`` with ``distribution``."""
    variables = [problem.variable(n) for n in names]
    for k, action in enumerate(problem.actions):
        state = add_chance(tree, STATE, node, branch=action)
        if not variables:
            add_terminal(tree, 0.0, state, branch="(no utility)", probability=1.0)
            continue
        for combo in itertools.product(*(range(len(v.states)) for v in variables)):
            u = float(sum(problem.utilities[v.name][k, i] for v, i in zip(variables, combo)))
            label = ", ".join(v.states[i] for v, i in zip(variables, combo))
            add_terminal(tree, u, state, branch=label, probability=float(distribution[combo]))
