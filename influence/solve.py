"""Exact solution of an influence diagram by averaging out and folding back (sec. 2.7).

The decision tree of a diagram visits, from the root, the variables first observed
before decision 1, decision 1, those first observed before decision 2, and so on,
and at the end the variables never observed.  Averaging out sums over a chance
variable; folding back takes Bayes decision rule (eq. 2.4-2.5) at a decision.  On
arrays this is one reduction from the leaves to the root:

    MEU = sum_{I_0} max_{d_1} sum_{I_1} max_{d_2} ... sum_{I_k} P(I | d) U(d, I)

where P is the joint of all chance variables given all decisions.  Because the
variables observed before a decision are not influenced by it, the unnormalised
sums may be maximised directly (the normaliser does not depend on the decision).
The tree itself, node by node, is :func:`sensorplan.influence.trees.decision_tree`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from .limits import check_size

if TYPE_CHECKING:
    from .diagram import InfluenceDiagram


@dataclass(frozen=True)
class Solution:
    """The maximum expected utility and an optimal strategy.

    ``policies[name]`` is an integer array over the decision's information (the
    variables it has observed and the earlier decisions, in temporal order, as in
    ``policy_axes[name]``) holding the index of the optimal action.  Ties go to the
    first action.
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
    decisions = [d.name for d in diagram.decisions]
    axes_names = decisions + list(diagram.chance_variables)
    check_size("solving the influence diagram", axes_names,
               math.prod(diagram.network.card(n) for n in axes_names))
    values = diagram.joint_array() * diagram.utility_array()

    order = [name for _, name in diagram.temporal_order()]
    values = np.transpose(values, [axes_names.index(n) for n in order])
    kinds = dict((name, kind) for kind, name in diagram.temporal_order())

    policies: dict[str, np.ndarray] = {}
    policy_axes: dict[str, tuple[str, ...]] = {}
    for position in range(len(order) - 1, -1, -1):
        name = order[position]
        if kinds[name] == "decision":
            policies[name] = np.argmax(values, axis=position)
            policy_axes[name] = tuple(order[:position])
            values = np.max(values, axis=position)
        else:
            values = np.sum(values, axis=position)
    return Solution(float(values), policies, policy_axes)


def meu(diagram: InfluenceDiagram) -> float:
    """The maximum expected utility of ``diagram`` (eq. 2.5 applied recursively)."""
    return solve(diagram).meu
