"""The optimal sensing plan beyond the myopic rule, and the myopic plan valued the same way (sec. 4.5, 9.3).

The objective of a plan is E[U(final action, z)] - Delta * E[total cost]: the
expected utility of the actuator action finally taken, in ``joint`` semantics,
less Delta times the expected cost of the sensing on the way.  Its one-step
version is the paper's rule: sensing A_i once and then acting is worth
EU_informed(A_i) - Delta * C(A_i), against EU(A_0) for acting now; the
difference is EVSI(A_i) - Delta * C(A_i) > 0, that is EVSI / C > Delta (eq. 4.3,
4.4).

Each request is used at most once in a task (the progress watch's grant limit)
and one runs at a time.  For a problem whose world variables form a network
(:class:`~sensorplan.influence.world_network.NetworkProblem`) the belief is the
network's joint posterior, and each report multiplies it by its likelihood.  :func:`optimal_plan` is exact dynamic programming over the
beliefs, to a horizon of K requests, memoised on what has been observed (the
belief after a set of reports does not depend on their order).  Ties go to acting
before sensing, and to the request listed first.  :func:`myopic_plan` takes, at
each belief, the unused request with the best ratio EVSI / C (in ``joint``
semantics, at that belief) if it beats Delta, and acts otherwise.

Examples
--------
NN may buy Mr Perfect's answer for 30 or Mr Loose's for 1, at a dollar per dollar
(sec. 2.6): Mr Loose alone is best, and the myopic rule finds him too.

>>> import dataclasses
>>> from sensorplan.influence import examples
>>> p = dataclasses.replace(examples.godfather_problem(cost_perfect=30.0, cost_loose=1.0), delta=1.0)
>>> best, myopic = optimal_plan(p), myopic_plan(p)
>>> best.first, round(best.value, 6), myopic.first, round(myopic.value, 6)
('loose', 76.16, 'loose', 76.16)
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from . import values
from .limits import check_size
from .sensing import SensingProblem
from .world_network import NetworkProblem, posterior, spread, utility_table

#: Beliefs a plan may visit before it is refused as too large.
MAX_BELIEFS = 2_000_000


@dataclass(frozen=True)
class PlanNode:
    """A step of a plan: act (``sense`` is None) or sense, then one subplan per report."""

    value: float
    action: str | None = None
    sense: str | None = None
    cost: float = 0.0
    #: (report, its probability, the plan after it), in the report's order.
    reports: tuple[tuple[str, float, PlanNode], ...] = field(default=())

    def to_json(self) -> dict:
        if self.sense is None:
            return {"act": self.action, "value": self.value}
        return {"sense": self.sense, "value": self.value, "cost": self.cost,
                "reports": [{"report": x, "probability": p, "then": n.to_json()} for x, p, n in self.reports]}


@dataclass(frozen=True)
class Plan:
    """A plan's value under the objective, its first step (None: act at once) and its tree."""

    value: float
    tree: PlanNode

    @property
    def first(self) -> str | None:
        return self.tree.sense


def _size(problem: "SensingProblem | NetworkProblem", horizon: int) -> int:
    """How many beliefs a plan to ``horizon`` may visit: the sets of observed reports."""
    n = [len(s.reports) for s in problem.sensing]
    total = 0
    # sum over k <= horizon of the elementary symmetric sums of the report counts
    e = [1] + [0] * len(n)
    for count in n:
        for k in range(len(n), 0, -1):
            e[k] += e[k - 1] * count
    for k in range(min(horizon, len(n)) + 1):
        total += e[k]
    return total


class _Planner:
    def __init__(self, problem: "SensingProblem | NetworkProblem", horizon: int | None) -> None:
        self.p = problem
        self.network = isinstance(problem, NetworkProblem)
        self.k = len(problem.sensing) if horizon is None else horizon
        if self.k < 0:
            raise ValueError(f"the horizon must be >= 0, got {horizon}")
        check_size(f"a sensing plan to horizon {self.k}", [s.name for s in problem.sensing], _size(problem, self.k),
                   MAX_BELIEFS, "beliefs")
        self.costs = [problem.action_cost(s.name) for s in problem.sensing]
        self.scale = sum(float(np.max(np.abs(u), initial=0.0)) for u in problem.utilities.values())
        self.memo: dict[frozenset, PlanNode] = {}
        if isinstance(problem, NetworkProblem):
            entries = math.prod(len(v.states) for v in problem.world)
            check_size(f"a sensing plan to horizon {self.k} over the network's joint belief",
                       [s.name for s in problem.sensing], _size(problem, self.k) * entries, 64 * MAX_BELIEFS,
                       "belief entries")
            self.utility = utility_table(problem).reshape(len(problem.actions), -1)
            self.tables = [spread(problem, s.likelihood, s.variables) for s in problem.sensing]
        else:
            self.index = {v.name: i for i, v in enumerate(problem.variables)}

    def start(self):
        """The belief before any report: the priors, or the network's posterior given its findings."""
        if isinstance(self.p, NetworkProblem):
            return posterior(self.p)
        return tuple(v.prior for v in self.p.variables)

    def act(self, belief) -> PlanNode:
        if isinstance(self.p, NetworkProblem):
            eu = self.utility @ belief.reshape(-1)
        else:
            eu = sum(values.expected_utilities(b, self.p.utilities[v.name]) for v, b in zip(self.p.variables, belief))
        best, value = values.bayes_decision(np.asarray(eu))
        return PlanNode(float(value), action=self.p.actions[best])

    def outcomes(self, belief, r: int) -> list[tuple[int, float, object]]:
        """(report, P(report), the belief after it) for request r, impossible reports left out."""
        if isinstance(self.p, NetworkProblem):
            weighted = self.tables[r] * belief[None, ...]
            out = []
            for x in range(weighted.shape[0]):
                px = float(weighted[x].sum())
                if px > 0:
                    out.append((x, px, weighted[x] / px))
            return out
        s = self.p.sensing[r]
        v = self.index[s.variable]
        joint = s.likelihood * belief[v]
        out = []
        for x, px in enumerate(joint.sum(axis=1)):
            if px > 0:
                after = list(belief)
                after[v] = joint[x] / px
                out.append((x, float(px), tuple(after)))
        return out

    def sense(self, belief, r: int, used: frozenset, seen: frozenset, then: Callable) -> PlanNode:
        branches = [(self.p.sensing[r].reports[x], px, then(after, used | {r}, seen | {(r, x)}))
                    for x, px, after in self.outcomes(belief, r)]
        value = sum(px * n.value for _, px, n in branches) - self.p.delta * self.costs[r]
        return PlanNode(value, sense=self.p.sensing[r].name, cost=self.costs[r], reports=tuple(branches))

    def better(self, a: float, b: float) -> bool:
        """``a`` beats ``b`` by more than round-off of the utilities' scale."""
        return a > b and not values.is_round_off(a - b, self.scale)

    def optimal(self, belief, used: frozenset, seen: frozenset) -> PlanNode:
        key = seen
        if key in self.memo:
            return self.memo[key]
        best = self.act(belief)
        if len(used) < self.k:
            for r in range(len(self.p.sensing)):
                if r not in used:
                    candidate = self.sense(belief, r, used, seen, self.optimal)
                    if self.better(candidate.value, best.value):
                        best = candidate
        self.memo[key] = best
        return best

    def myopic(self, belief, used: frozenset, seen: frozenset) -> PlanNode:
        now = self.act(belief)
        if len(used) >= self.k:
            return now
        best, ratio = None, -math.inf
        for r in range(len(self.p.sensing)):
            if r in used:
                continue
            informed = sum(px * self.act(after).value for _, px, after in self.outcomes(belief, r))
            gain = informed - now.value
            gain = 0.0 if values.is_round_off(gain, self.scale) else gain
            if gain / self.costs[r] > ratio:
                best, ratio = r, gain / self.costs[r]
        if best is None or not ratio > self.p.delta:
            return now
        return self.sense(belief, best, used, seen, self.myopic)


def policy_tree(plan: Plan, name: str = "optimal sensing plan"):
    """The plan as a decision tree (networkx): a sensing step is a chance node over its reports,
    an act a leaf with its value; every node carries its value, for the pictures of
    :mod:`sensorplan.influence.render`."""
    from .trees import add_chance, add_terminal, new_tree

    tree = new_tree(name)

    def grow(node: PlanNode, parent: int | None, branch: str | None, probability: float | None) -> None:
        if node.sense is None:
            add_terminal(tree, node.value, parent, branch=branch, probability=probability, label=f"{node.action}")
            return
        here = add_chance(tree, f"sense {node.sense}", parent, branch=branch, probability=probability)
        tree.nodes[here]["value"] = node.value
        for report, p, then in node.reports:
            grow(then, here, report, p)

    grow(plan.tree, None, None, None)
    return tree


def optimal_plan(problem: "SensingProblem | NetworkProblem", horizon: int | None = None) -> Plan:
    """The plan of highest E[U] - Delta E[cost], to ``horizon`` requests (default: all of them)."""
    planner = _Planner(problem, horizon)
    tree = planner.optimal(planner.start(), frozenset(), frozenset())
    return Plan(tree.value, tree)


def myopic_plan(problem: "SensingProblem | NetworkProblem", horizon: int | None = None) -> Plan:
    """The paper's rule applied at every belief, valued under the same objective."""
    planner = _Planner(problem, horizon)
    tree = planner.myopic(planner.start(), frozenset(), frozenset())
    return Plan(tree.value, tree)
