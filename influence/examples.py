"""The worked examples of chapter 2, built with the engine's own types.

NN's lotteries (figs. 2.1-2.5), the Godfather's mood and the informants Mr Perfect
and Mr Loose (figs. 2.6-2.7, tables 2.1-2.2).  The numbers are the paper's; every
expected utility is computed, never stored.  Tests and ``sensorplan examples``
use them; the description library's lottery files describe the same problems.
"""

from __future__ import annotations

from dataclasses import dataclass

from typing import TYPE_CHECKING

import numpy as np

from .chance import ChanceVariable
from .sensing import SensingProblem, SensoryAction

if TYPE_CHECKING:  # pgmpy is imported only when a diagram is built
    import networkx as nx

    from .diagram import InfluenceDiagram

#: Fig. 2.2: (probability, prize) of the state lottery L1 and the family lottery L2.
L1 = ((0.5, 100.0), (0.5, 20.0))
L2 = ((0.4, 500.0), (0.6, 10.0))
#: Fig. 2.3: the lotteries offered after L1's upper outcome.
L3 = ((0.1, 1500.0), (0.9, 100.0))
L4 = ((0.3, 800.0), (0.7, 20.0))
#: Fig. 2.4: ticket prices.
TICKET = {"a1": 10.0, "a2": 100.0}
#: Sec. 2.5: the Godfather is in a bad mood 30% of the time, and then L2's big prize is gone.
P_BAD_MOOD = 0.3
#: Table 2.1: P(loose | mood), rows happy/angry, columns good/bad.
LOOSE = np.array([[0.8, 0.1], [0.2, 0.9]])
#: Table 2.2 as printed, rounded: P(mood | loose), rows good/bad, columns happy/angry.
LOOSE_POSTERIOR_ROUNDED = np.array([[0.95, 0.34], [0.05, 0.66]])

MOODS = ("good", "bad")
LOTTERIES = ("state", "family")  # L1 and L2
OUTCOMES = ("upper", "lower")    # z1 and z2 of each lottery


def _lottery(tree: nx.DiGraph, parent: int, label: str, branch: str, outcomes, cost: float = 0.0) -> int:
    from .trees import add_chance, add_terminal  # networkx on first use

    node = add_chance(tree, label, parent, branch=branch, cost=cost)
    for p, prize in outcomes:
        add_terminal(tree, prize, node, branch=f"${prize:g}", probability=p)
    return node


def two_lotteries_tree() -> nx.DiGraph:
    """Fig. 2.2 as a tree: a1 buys L1, a2 buys L2."""
    from .trees import add_decision, new_tree  # networkx on first use

    tree = new_tree("fig. 2.2")
    root = add_decision(tree, "NN")
    _lottery(tree, root, "L1", "a1", L1)
    _lottery(tree, root, "L2", "a2", L2)
    return tree


def two_lotteries() -> InfluenceDiagram:
    """Fig. 2.2 as an influence diagram: the outcome z depends on the lottery chosen."""
    from .diagram import Decision, InfluenceDiagram, UtilityTable

    cpt = np.array([[L1[0][0], L2[0][0]], [L1[1][0], L2[1][0]]])
    prizes = np.array([[L1[0][1], L1[1][1]], [L2[0][1], L2[1][1]]])
    return InfluenceDiagram(
        chance=[ChanceVariable("z", OUTCOMES, ("lottery",), cpt)],
        decisions=[Decision("lottery", ("a1", "a2"))],
        utilities=[UtilityTable("prize", ("lottery", "z"), prizes)],
    )


def nested_lotteries_tree() -> nx.DiGraph:
    """Fig. 2.3: L1's upper outcome is the choice between L3 (a3) and L4 (a4).

    The figure replaces the $100 prize of L1 by that choice; its lower outcome
    stays $20.
    """
    from .trees import add_chance, add_decision, add_terminal, new_tree  # networkx on first use

    tree = new_tree("fig. 2.3")
    root = add_decision(tree, "NN")
    l1 = add_chance(tree, "L1", root, branch="a1")
    choice = add_decision(tree, "NN again", l1, branch="upper", probability=L1[0][0])
    _lottery(tree, choice, "L3", "a3", L3)
    _lottery(tree, choice, "L4", "a4", L4)
    add_terminal(tree, L1[1][1], l1, branch=f"${L1[1][1]:g}", probability=L1[1][0])
    _lottery(tree, root, "L2", "a2", L2)
    return tree


def ticket_costs_tree() -> nx.DiGraph:
    """Fig. 2.4: fig. 2.2 with tickets of $10 for L1 and $100 for L2 on the branches."""
    from .trees import add_decision, new_tree  # networkx on first use

    tree = new_tree("fig. 2.4")
    root = add_decision(tree, "NN")
    _lottery(tree, root, "L1", "a1", L1, cost=TICKET["a1"])
    _lottery(tree, root, "L2", "a2", L2, cost=TICKET["a2"])
    return tree


def _net_prizes() -> np.ndarray:
    """Prizes less ticket prices, as propagated to the leaves in figs. 2.5-2.7."""
    return np.array(
        [[L1[0][1] - TICKET["a1"], L1[1][1] - TICKET["a1"]],
         [L2[0][1] - TICKET["a2"], L2[1][1] - TICKET["a2"]]]
    )


def godfather() -> InfluenceDiagram:
    """Fig. 2.6 without the information purchase: the mood, the lottery, its outcome.

    In a bad mood the family lottery's upper prize has probability 0.
    """
    from .diagram import Decision, InfluenceDiagram, UtilityTable

    mood = ChanceVariable("mood", MOODS, (), np.array([1 - P_BAD_MOOD, P_BAD_MOOD]))
    # P(z | mood, lottery): axes (z, mood, lottery)
    cpt = np.empty((2, 2, 2))
    cpt[:, :, 0] = np.array([L1[0][0], L1[1][0]])[:, None]
    cpt[:, 0, 1] = [L2[0][0], L2[1][0]]
    cpt[:, 1, 1] = [0.0, 1.0]
    outcome = ChanceVariable("z", OUTCOMES, ("mood", "lottery"), cpt)
    return InfluenceDiagram(
        chance=[mood, outcome],
        decisions=[Decision("lottery", LOTTERIES)],
        utilities=[UtilityTable("prize", ("lottery", "z"), _net_prizes())],
    )


def mr_perfect() -> ChanceVariable:
    """Mr Perfect's report: always the true mood (sec. 2.6)."""

    return ChanceVariable("perfect", MOODS, ("mood",), np.eye(2))


def mr_loose() -> ChanceVariable:
    """Mr Loose's report, happy or angry, by table 2.1."""

    return ChanceVariable("loose", ("happy", "angry"), ("mood",), LOOSE)


def godfather_problem(cost_perfect: float = 1.0, cost_loose: float = 1.0) -> SensingProblem:
    """The same problem in the myopic form of ch. 3: the mood is the world state.

    U(a, mood) is each lottery averaged out over its outcome given the mood, so the
    sensory actions are the two informants.  The paper prices neither; the costs
    default to one unit each, so that each ratio equals its EVSI.
    """
    d = godfather()
    net = d.network.variable("z").cpt  # (z, mood, lottery)
    utility = np.einsum("zml,lz->lm", net, _net_prizes())
    return SensingProblem(
        variables=(ChanceVariable.root("mood", MOODS, np.array([1 - P_BAD_MOOD, P_BAD_MOOD])),),
        actions=LOTTERIES,
        utilities={"mood": utility},
        sensing=(
            SensoryAction("perfect", ("mood",), MOODS, np.eye(2), (cost_perfect,)),
            SensoryAction("loose", ("mood",), ("happy", "angry"), LOOSE, (cost_loose,)),
        ),
    )


def information_tree(informant: ChanceVariable) -> nx.DiGraph:
    """Figs. 2.6-2.7: play now (a_not) or buy the informant's report first (a_buy).

    The price of the information is left off, as in the figures.
    """
    from .trees import compose, decision_tree

    d = godfather()
    informed = d.with_observation([informant.name], extra=[informant])
    return compose("NN", {"a_not": decision_tree(d), "a_buy": decision_tree(informed)})


def figure_tree(figure: str) -> nx.DiGraph:
    """The decision tree of one of chapter 2's figures, folded back."""
    from .trees import fold_back, propagate_costs

    builders = {
        "2.2": two_lotteries_tree,
        "2.3": nested_lotteries_tree,
        "2.4": ticket_costs_tree,
        "2.5": lambda: propagate_costs(ticket_costs_tree()),
        "2.6": lambda: information_tree(mr_perfect()),
        "2.7": lambda: information_tree(mr_loose()),
    }
    if figure not in builders:
        raise KeyError(f"no tree for fig. {figure}; choose from {', '.join(builders)}")
    tree = builders[figure]()
    fold_back(tree)
    return tree


FIGURES = ("2.2", "2.3", "2.4", "2.5", "2.6", "2.7")


@dataclass(frozen=True)
class Result:
    """One number of chapter 2: where it is, what the paper prints, what we compute."""

    figure: str
    quantity: str
    paper: float
    computed: float
    note: str = ""

    @property
    def match(self) -> bool:
        """Equal to the paper's printed precision (two decimals)."""
        return abs(self.paper - self.computed) < 0.005


def chapter2_results() -> list[Result]:
    """Every figure of chapter 2 recomputed through the engine, beside the paper's value."""
    from . import values
    from .information import diagram_evpi, diagram_evsi
    from .solver import meu
    from .trees import fold_back, propagate_costs

    out: list[Result] = []
    t = two_lotteries_tree()
    fold_back(t)
    eu = {t.edges[e]["label"]: t.nodes[e[1]]["value"] for e in t.out_edges(t.graph["root"])}
    out += [Result("2.2", "EU(a1), lottery L1", 60.0, eu["a1"]),
            Result("2.2", "EU(a2), lottery L2", 206.0, eu["a2"]),
            Result("2.2", "MEU of the influence diagram", 206.0, meu(two_lotteries()))]

    t = nested_lotteries_tree()
    fold_back(t)
    by_label = {d["label"]: d["value"] for _, d in t.nodes(data=True)}
    out += [Result("2.3", "EU(L3)", 240.0, by_label["L3"]),
            Result("2.3", "EU(L4), chosen: a4", 254.0, by_label["NN again"]),
            Result("2.3", "EU at the root, still a2", 206.0, by_label["NN"])]

    t = ticket_costs_tree()
    fold_back(t)
    eu = {t.edges[e]["label"]: t.nodes[e[1]]["value"] - t.edges[e]["cost"] for e in t.out_edges(t.graph["root"])}
    leaves = propagate_costs(t)
    derived = "fig. 2.2's EU less the ticket (sec. 2.4)"
    out += [Result("2.4", "EU(a1) less the $10 ticket", 50.0, eu["a1"], derived),
            Result("2.4", "EU(a2) less the $100 ticket", 106.0, eu["a2"], derived),
            Result("2.5", "EU with costs moved to the leaves", 106.0, fold_back(leaves), derived)]

    d = godfather()
    p_upper = d.network.query(["z"], {"lottery": "family"})[0]
    out += [Result("2.6", "P(z1) of the family lottery, mood unknown", 0.28, float(p_upper)),
            Result("2.6", "EU(a_not): play without information", 50.0, meu(d)),
            Result("2.6", "EU(a_buy): buy Mr Perfect's information", 89.2, meu(d) + diagram_evpi(d, ["mood"])),
            Result("2.6", "worth of perfect information", 39.2, diagram_evpi(d, ["mood"]))]

    p_report, posterior = values.bayes_rule(d.network.query(["mood"]), LOOSE)
    problem = godfather_problem()
    utility = problem.utilities["mood"]
    rounded = float(p_report @ values.report_values(LOOSE_POSTERIOR_ROUNDED.T, utility))
    loose = diagram_evsi(d, mr_loose())
    out += [Result("2.7", "P(happy)", 0.59, float(p_report[0])),
            Result("2.7", "P(angry)", 0.41, float(p_report[1])),
            Result("2.7", "P(good | happy), table 2.2", 0.95, float(posterior[0, 0])),
            Result("2.7", "P(good | angry), table 2.2", 0.34, float(posterior[1, 0])),
            Result("2.7", "EU buying from Mr Loose, from table 2.2 as printed", 77.26, rounded),
            Result("2.7", "EU buying from Mr Loose, exact from table 2.1", 77.26, meu(d) + loose,
                   "the paper rounds table 2.2 to two decimals"),
            Result("2.7", "most worth paying Mr Loose, exact", 27.26, loose,
                   "the paper rounds table 2.2 to two decimals")]
    return out
