"""Exact solution of an influence diagram by variable elimination (sec. 2.7).

The decision tree of a diagram visits, from the root, the variables first observed
before decision 1, decision 1, those first observed before decision 2, and so on,
and at the end the variables never observed.  Averaging out sums over a chance
variable; folding back takes Bayes decision rule (eq. 2.4-2.5) at a decision:

    MEU = sum_{I_0} max_{d_1} sum_{I_1} max_{d_2} ... sum_{I_k} P(I | d) U(d, I)

This is computed without the joint table: the conditional probability tables and
the additive utility tables are kept as factors, and the variables are eliminated
in reverse temporal order (a strong elimination order; Jensen, Jensen & Dittmer
1994).  Eliminating a chance variable X multiplies the probability factors that
hold X and sums X out of them (phi*); the utility factors that hold X are summed,
weighted by those probabilities and divided by phi*, so that utility stays additive.
Eliminating a decision D maximises the sum of the utility factors that hold D over
D, which is D's policy; the probability factors do not depend on D there.  The work
is the size of the largest factor made, so a sparse diagram with many variables is
solved at once.  The tree itself, node by node, is
:func:`sensorplan.influence.trees.decision_tree`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from .limits import check_size

if TYPE_CHECKING:
    from .diagram import InfluenceDiagram


@dataclass(frozen=True)
class Factor:
    """A table over named variables: ``table`` has one axis per name in ``names``."""

    names: tuple[str, ...]
    table: np.ndarray


def _combine(factors: Sequence[Factor], cards: dict[str, int], what: str) -> Factor:
    """The product of ``factors`` over the union of their variables (checked for size first)."""
    names = tuple(dict.fromkeys(n for f in factors for n in f.names))
    check_size(what, list(names), math.prod(cards[n] for n in names))
    letters = {n: i for i, n in enumerate(names)}
    operands: list = []
    for f in factors:
        operands += [f.table, [letters[n] for n in f.names]]
    return Factor(names, np.einsum(*operands, list(range(len(names))), optimize="greedy"))


def _expand(factor: Factor, names: tuple[str, ...]) -> np.ndarray:
    """``factor``'s table broadcast onto ``names`` (a superset of its own)."""
    table = np.transpose(factor.table, [factor.names.index(n) for n in names if n in factor.names])
    return table.reshape(tuple(factor.table.shape[factor.names.index(n)] if n in factor.names else 1
                               for n in names))


def _utility_sum(factors: Sequence[Factor], names: tuple[str, ...]) -> np.ndarray:
    total = np.zeros(())
    for f in factors:
        total = total + _expand(f, names)
    return total
@dataclass(frozen=True)
class Solution:
    """The maximum expected utility and an optimal strategy.

    ``policies[name]`` is an integer array over the part of the decision's
    information that its choice depends on (observed variables and earlier
    decisions, in temporal order, as in ``policy_axes[name]``), holding the index
    of the optimal action.  Ties go to the first action.
    """

    meu: float
    policies: dict[str, np.ndarray]
    policy_axes: dict[str, tuple[str, ...]]

    def action(self, diagram: InfluenceDiagram, decision: str, **known: str) -> str:
        """The optimal action of ``decision`` given the named states of its information."""
        index = tuple(diagram.states(n).index(known[n]) for n in self.policy_axes[decision])
        return diagram.decision(decision).actions[int(self.policies[decision][index])]


def solve(diagram: InfluenceDiagram) -> Solution:
    """Maximum expected utility and optimal policies of ``diagram`` (exact).

    Examples
    --------
    NN's two lotteries (fig. 2.2) and the Godfather's mood (fig. 2.6):

    >>> from sensorplan.influence import examples
    >>> round(solve(examples.two_lotteries()).meu, 6)
    206.0
    >>> round(solve(examples.godfather()).meu, 6)
    50.0
    """
    cards = {n: diagram.network.card(n) for n in (*diagram.chance_variables, *(d.name for d in diagram.decisions))}
    probabilities = [Factor((v.name, *v.parents), v.cpt)
                     for v in (diagram.network.variable(n) for n in diagram.chance_variables)]
    utilities = [Factor(u.parents, u.table) for u in diagram.utilities]
    order = diagram.temporal_order()
    position = {name: i for i, (_, name) in enumerate(order)}
    policies: dict[str, np.ndarray] = {}
    policy_axes: dict[str, tuple[str, ...]] = {}
    for kind, name in reversed(order):
        holding = [f for f in probabilities if name in f.names]
        rest = [f for f in probabilities if name not in f.names]
        gains = [f for f in utilities if name in f.names]
        utilities = [f for f in utilities if name not in f.names]
        if kind == "chance":
            joint = _combine(holding, cards, "solving the influence diagram")
            axis = joint.names.index(name)
            marginal = Factor(joint.names[:axis] + joint.names[axis + 1:], joint.table.sum(axis=axis))
            probabilities = [*rest, marginal]
            if gains:
                names = tuple(dict.fromkeys((*joint.names, *(n for f in gains for n in f.names))))
                check_size("solving the influence diagram", list(names), math.prod(cards[n] for n in names))
                weighted = (_expand(joint, names) * _utility_sum(gains, names)).sum(axis=names.index(name))
                kept = tuple(n for n in names if n != name)
                below = _expand(marginal, kept)
                with np.errstate(divide="ignore", invalid="ignore"):
                    average = np.where(below > 0, weighted / np.where(below > 0, below, 1.0), 0.0)
                utilities.append(Factor(kept, np.broadcast_to(average, weighted.shape).copy()))
        else:
            # The probability factors that hold a decision do not depend on it here.
            probabilities = [*rest, *(Factor(tuple(n for n in f.names if n != name),
                                             np.take(f.table, 0, axis=f.names.index(name))) for f in holding)]
            names = tuple(sorted(dict.fromkeys(n for f in gains for n in f.names), key=position.__getitem__))
            if name not in names:
                names = (*names, name)
            check_size("solving the influence diagram", list(names), math.prod(cards[n] for n in names))
            total = _utility_sum(gains, names)
            total = np.broadcast_to(total, tuple(cards[n] for n in names))
            axis = names.index(name)
            policies[name] = np.argmax(total, axis=axis)
            policy_axes[name] = names[:axis] + names[axis + 1:]
            utilities.append(Factor(policy_axes[name], np.max(total, axis=axis)))
    scale = math.prod(float(f.table) for f in probabilities)
    return Solution(scale * float(sum(float(f.table) for f in utilities)), policies, policy_axes)


def meu(diagram: InfluenceDiagram) -> float:
    """The maximum expected utility of ``diagram`` (eq. 2.5 applied recursively)."""
    return solve(diagram).meu
