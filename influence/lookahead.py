"""The optimal sensing plan beyond the myopic rule, and the myopic plan valued the same way (sec. 4.5, 9.3).

The objective of a plan is E[U(final action, z)] - Delta * E[total cost]: the
expected utility of the actuator action finally taken, in ``joint`` semantics,
less Delta times the expected cost of the sensing on the way.  Its one-step
version is the paper's rule: sensing A_i once and then acting is worth
EU_informed(A_i) - Delta * C(A_i), against EU(A_0) for acting now; the
difference is EVSI(A_i) - Delta * C(A_i) > 0, that is EVSI / C > Delta (eq. 4.3,
4.4).

Each request is used at most once in a task (the progress watch's grant limit)
and one runs at a time.  A belief is the problem with the reports seen so far
taken in as findings, and every value of it comes from the engine asked for.
:func:`optimal_plan` is exact dynamic programming over the beliefs, to a horizon of K requests, memoised on what has been observed (the
belief after a set of reports does not depend on their order).  Ties go to acting
before sensing, and to the request listed first.  :func:`myopic_plan` is the
planner's own rule at each belief: the unused request with the best ratio EVSI / C
(in the problem's semantics, at that belief) if it beats Delta, else act.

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

from collections.abc import Callable
from dataclasses import dataclass, field

import math

import numpy as np

from . import values
from .engines import AUTO, Engine, choose
from .limits import check_size
from .sensing import SensingProblem

#: Beliefs a plan may visit before it is refused as too large: the largest plan accepted takes about 30 s
#: and a few hundred MB (measured on a 2-core machine: about 250 us and 1 kB a belief).
MAX_BELIEFS = 100_000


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
        """The step as JSON, labelled as the plan's pictures label it (``act ACTION``, ``sense REQUEST``)."""
        if self.sense is None:
            return {"act": self.action, "label": f"act {self.action}", "value": self.value}
        return {"sense": self.sense, "label": f"sense {self.sense}", "value": self.value, "cost": self.cost,
                "reports": [{"report": x, "probability": p, "then": n.to_json()} for x, p, n in self.reports]}


@dataclass(frozen=True)
class Plan:
    """A plan's value under the objective, its first step (None: act at once) and its tree."""

    value: float
    tree: PlanNode

    @property
    def first(self) -> str | None:
        return self.tree.sense


def _size(problem: SensingProblem, horizon: int) -> int:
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
    """Dynamic programming over beliefs: a belief is the problem with the reports seen so far as findings."""

    def __init__(self, problem: SensingProblem, horizon: int | None, engine: "str | Engine",
                 semantics: str | None) -> None:
        self.p = problem
        self.engine = choose(engine, problem).engine
        self.semantics = problem.semantics if semantics is None else semantics
        self.k = len(problem.sensing) if horizon is None else horizon
        if self.k < 0:
            raise ValueError(f"the horizon must be >= 0, got {horizon}")
        check_size(f"a sensing plan to horizon {self.k}", [s.name for s in problem.sensing], _size(problem, self.k),
                   MAX_BELIEFS, "beliefs", "requests")
        if not problem.independent:
            check_size(f"a sensing plan to horizon {self.k} over the network's joint belief",
                       [s.name for s in problem.sensing], _size(problem, self.k) * problem.joint_entries,
                       64 * MAX_BELIEFS, "belief entries", "requests")
        self.costs = [problem.action_cost(s.name) for s in problem.sensing]
        self.scale = problem.utility_scale()
        self.memo: dict[frozenset, PlanNode] = {}

    def act(self, belief: SensingProblem) -> PlanNode:
        best, value = values.bayes_decision(self.engine.action_values(belief))
        return PlanNode(float(value), action=self.p.actions[best])

    def outcomes(self, belief: SensingProblem, r: int) -> list[tuple[int, float, SensingProblem]]:
        """(report, P(report), the belief after it) for request r, impossible reports left out."""
        s = self.p.sensing[r]
        probabilities = self.engine.report_probabilities(belief, s.name)
        return [(x, float(px), belief.with_findings(s.finding(report)))
                for x, (report, px) in enumerate(zip(s.reports, probabilities)) if px > 0]

    def sense(self, belief: SensingProblem, r: int, used: frozenset, seen: frozenset, then: Callable) -> PlanNode:
        branches = [(self.p.sensing[r].reports[x], px, then(after, used | {r}, seen | {(r, x)}))
                    for x, px, after in self.outcomes(belief, r)]
        value = sum(px * n.value for _, px, n in branches) - self.p.delta * self.costs[r]
        return PlanNode(value, sense=self.p.sensing[r].name, cost=self.costs[r], reports=tuple(branches))

    def better(self, a: float, b: float) -> bool:
        """``a`` beats ``b`` by more than round-off of the utilities' scale."""
        return a > b and not values.is_round_off(a - b, self.scale)

    def optimal(self, belief: SensingProblem, used: frozenset, seen: frozenset) -> PlanNode:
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

    def myopic(self, belief: SensingProblem, used: frozenset, seen: frozenset) -> PlanNode:
        """The planner's rule at ``belief``: the unused request of best ratio EVSI / C, if it beats Delta."""
        now = self.act(belief)
        if len(used) >= self.k:
            return now
        unused = [r for r in range(len(self.p.sensing)) if r not in used]
        if not unused:
            return now
        valued = self.engine.valuation(belief.with_sensing([self.p.sensing[r] for r in unused]), self.semantics)
        ratios = valued.evsi / np.array([self.costs[r] for r in unused])
        i = int(np.argmax(ratios))  # ties to the first listed, as the grant rule's ranking
        if not ratios[i] > self.p.delta:
            return now
        return self.sense(belief, unused[i], used, seen, self.myopic)


def policy_tree(plan: Plan, name: str = "optimal sensing plan"):
    """The plan as a decision tree (networkx): a sensing step is a chance node ``sense REQUEST`` over its
    reports, an act a leaf ``act ACTION`` with its value.  Each report's branch carries the step's charge
    Delta * C (the mean of what follows less the step's value) as its cost, so that folding back gives
    every node its value under the plan's objective.
    Nodes carry ``request`` or ``action``, for the pictures of :mod:`sensorplan.influence.render`."""
    from .trees import add_chance, add_terminal, fold_back, new_tree

    tree = new_tree(name)

    def grow(node: PlanNode, parent: int | None, branch: str | None, probability: float | None,
             charge: float) -> None:
        if node.sense is None:
            leaf = add_terminal(tree, node.value, parent, branch=branch, probability=probability,
                                label=f"act {node.action}", cost=charge)
            tree.nodes[leaf]["action"] = str(node.action)
            return
        here = add_chance(tree, f"sense {node.sense}", parent, branch=branch, probability=probability, cost=charge)
        tree.nodes[here]["request"] = node.sense
        charge = math.fsum(p * then.value for _, p, then in node.reports) - node.value
        for report, p, then in node.reports:
            grow(then, here, report, p, charge)

    grow(plan.tree, None, None, None, 0.0)
    fold_back(tree)
    return tree


def plans_tree(optimal: Plan, myopic: Plan, name: str = "sensing plans"):
    """The optimal plan and the myopic one as the two branches of one decision (each a :func:`policy_tree`),
    titled with both values and the gap, so that one picture shows them side by side in the same style."""
    from .trees import compose

    tree = compose("plan", {"optimal": policy_tree(optimal), "myopic": policy_tree(myopic)})
    gap = optimal.value - myopic.value
    tree.graph["name"] = name
    tree.graph["title"] = (f"{name}: optimal {optimal.value:.6g}, myopic {myopic.value:.6g}, gap {gap:.6g} "
                           "(value: E[U(final action)] - Delta * E[total cost])")
    return tree


def optimal_plan(problem: SensingProblem, horizon: int | None = None, engine: "str | Engine" = AUTO) -> Plan:
    """The plan of highest E[U] - Delta E[cost], to ``horizon`` requests (default: all of them), by ``engine``.

    Examples
    --------
    Mr Perfect at 30 and Mr Loose at 1 (sec. 2.6): ask Mr Loose, then act on his answer.

    >>> import dataclasses
    >>> from sensorplan.influence import examples
    >>> p = dataclasses.replace(examples.godfather_problem(cost_perfect=30.0, cost_loose=1.0), delta=1.0)
    >>> plan = optimal_plan(p, engine="pgmpy")
    >>> plan.first, round(plan.value, 6), [x for x, _, _ in plan.tree.reports]
    ('loose', 76.16, ['happy', 'angry'])
    """
    planner = _Planner(problem, horizon, engine, None)
    tree = planner.optimal(problem, frozenset(), frozenset())
    return Plan(tree.value, tree)


def myopic_plan(problem: SensingProblem, horizon: int | None = None, engine: "str | Engine" = AUTO,
                semantics: str | None = None) -> Plan:
    """The planner's own rule applied at every belief, valued under the same objective as :func:`optimal_plan`.

    A request is ranked by its EVSI in ``semantics`` (default: the problem's; the
    joint grant rule values in ``joint``) per cost, and taken while that beats Delta.
    """
    planner = _Planner(problem, horizon, engine, semantics)
    tree = planner.myopic(problem, frozenset(), frozenset())
    return Plan(tree.value, tree)
