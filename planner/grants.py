"""Granting sensors to requests: tokens, whole sensor sets and Delta (sec. 4.2-4.4).

Requests are ranked by their investment ratio, EU(A_i) = EVSI / C(A_i) (eq. 4.4).
Going down the ranking, a request is granted when its ratio beats EU(A_0) = Delta
(eq. 4.3) and every sensor of its set still has a free token; a set is granted
whole or not at all (4.4.2).  With N tokens for a sensor, the N best requests for
it are granted (4.2).  Of one module's requests for different sensor alternatives
(4.4.3) at most the best-ranked is granted.

:func:`grant_round` is the one grant rule of the project: the planner's grant-sensor
state and ``sensorplan voi`` both call it.

>>> granted, reasons = allocate([1.5, 0.6], [("sonars",), ("sonars", "linestriper")],
...                             {"sonars": 1, "linestriper": 1}, delta=0.05)
>>> granted.tolist(), [(cause.value, taken) for cause, taken in reasons]
([True, False], [('granted', ()), ('sensors taken', ('sonars',))])
"""

from __future__ import annotations

import math
from collections.abc import Collection, Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from sensorplan.descriptions.compile import Compiled
from sensorplan.descriptions.errors import DescriptionError, Given
from sensorplan.descriptions.model import Request
from sensorplan.influence import engines
from sensorplan.influence.engines import AUTO, Engine
from sensorplan.influence.sensing import SensingProblem, Valuation

from .grant_rules import GrantReason, GrantRule


@dataclass(frozen=True)
class Decision:
    """Whether a request was granted, why, and (when sensors were taken) which."""

    name: str
    granted: bool
    cause: GrantReason
    taken: tuple[str, ...] = ()

    @property
    def reason(self) -> str:
        """The reason as users read it: ``granted``, ``below delta``, ``sonars taken``, ..."""
        return f"{', '.join(self.taken)} taken" if self.cause is GrantReason.SENSORS_TAKEN else self.cause.value


@dataclass(frozen=True)
class Evaluation:
    """One request in one grant round: what it is worth, what it costs, and the decision.

    ``evsi``, ``costs``, ``cost`` and ``ratio`` are None for a request that was not
    valued (refused by the grant limit).  ``cost`` is C(A_i) by the cost rule of the
    round; ``running`` marks a granted request re-evaluated at its remaining time
    (sec. 5.4).
    """

    module: str | None
    request: Request
    decision: Decision
    evsi: float | None = None
    costs: tuple[float, ...] | None = None
    cost: float | None = None
    ratio: float | None = None
    running: bool = False
    #: Under the joint rule: the marginal joint EVSI per cost when last considered.
    marginal_ratio: float | None = None

    @property
    def granted(self) -> bool:
        return self.decision.granted

    @property
    def reason(self) -> str:
        return self.decision.reason

    def to_json(self) -> dict:
        """The request's row as ``door --json`` gives it."""
        return {"module": self.module, "model": self.request.model, "sensors": dict(self.request.times),
                "cost": self.cost, "evsi": self.evsi, "ratio": self.ratio, "granted": self.granted,
                "reason": self.reason, "running": self.running, "marginal_ratio": self.marginal_ratio}


def allocate(
    ratios: np.ndarray,
    sensors: Sequence[tuple[str, ...]],
    tokens: Mapping[str, int],
    delta: float,
    groups: Sequence[str | None] | None = None,
) -> tuple[np.ndarray, list[tuple[GrantReason, tuple[str, ...]]]]:
    """The grant rule on arrays: ``(granted, reasons)`` in the order given.

    ``ratios[i]`` is request i's ratio, ``sensors[i]`` its sensor set and
    ``groups[i]`` its module.  Going down the ranking (ties to the first listed), a
    request is granted while its ratio beats Delta, every sensor of its set has a
    free token, and no other alternative of its module was granted this round.
    ``reasons[i]`` is the reason and the sensors found taken.
    """
    ratios = np.asarray(ratios, dtype=float)
    order = np.argsort(-ratios, kind="stable")
    granted = np.zeros(len(ratios), dtype=bool)
    reasons: list[tuple[GrantReason, tuple[str, ...]]] = [(GrantReason.BELOW_DELTA, ())] * len(ratios)
    above = int(np.count_nonzero(ratios > delta))
    free = dict(tokens)
    served: set[str] = set()
    for i in order[:above].tolist():
        wanted = sensors[i]
        group = groups[i] if groups is not None else None
        if group is not None and group in served:
            reasons[i] = (GrantReason.ALTERNATIVE_GRANTED, ())
            continue
        taken = tuple(s for s in wanted if free[s] < 1)
        if taken:
            reasons[i] = (GrantReason.SENSORS_TAKEN, taken)
            continue
        for s in wanted:
            free[s] -= 1
        if group is not None:
            served.add(group)
        granted[i] = True
        reasons[i] = (GrantReason.GRANTED, ())
    return granted, reasons


def allocate_jointly(
    problem: SensingProblem,
    costs: Sequence[float],
    ratios: Sequence[float],
    sensors: Sequence[tuple[str, ...]],
    tokens: Mapping[str, int],
    groups: Sequence[str | None],
    engine: "str | Engine" = AUTO,
) -> tuple[list[bool], list[tuple[GrantReason, tuple[str, ...]]], list[float | None]]:
    """The joint grant rule on one problem: ``(granted, reasons, marginal ratios)`` in ``problem.sensing`` order.

    Greedy, as in the nonmyopic value-of-information literature: of the requests
    that still fit the free tokens (and whose module has no grant yet this round),
    take the one whose marginal joint EVSI per cost (:func:`~sensorplan.influence.engines.together_evsi`,
    given those already granted) is best, ties to the first listed, while it beats Delta.
    """
    actions = [a.name for a in problem.sensing]
    granted = [False] * len(actions)
    marginal: list[float | None] = [None] * len(actions)
    free = dict(tokens)
    served: set[str] = set()
    chosen: list[str] = []
    value = 0.0
    while True:
        open_ = [i for i, a in enumerate(actions) if not granted[i]
                 and (groups[i] is None or groups[i] not in served) and all(free[s] >= 1 for s in sensors[i])]
        if not open_:
            break
        gains = {i: engines.together_evsi(problem, [*chosen, actions[i]], engine) - value for i in open_}
        per_cost = {i: gains[i] / costs[i] for i in open_}
        for i in open_:
            marginal[i] = per_cost[i]
        best = max(open_, key=lambda i: (per_cost[i], -i))
        if not per_cost[best] > problem.delta:
            break
        granted[best] = True
        chosen.append(actions[best])
        value += gains[best]
        for s in sensors[best]:
            free[s] -= 1
        group = groups[best]
        if group is not None:
            served.add(group)
    reasons: list[tuple[GrantReason, tuple[str, ...]]] = []
    for i in range(len(actions)):
        taken = tuple(s for s in sensors[i] if free[s] < 1)
        if granted[i]:
            reasons.append((GrantReason.GRANTED, ()))
        elif groups[i] is not None and groups[i] in served:
            reasons.append((GrantReason.ALTERNATIVE_GRANTED, ()))
        elif taken:
            reasons.append((GrantReason.SENSORS_TAKEN, taken))
        elif ratios[i] > problem.delta:
            reasons.append((GrantReason.REDUNDANT, ()))
        else:
            reasons.append((GrantReason.BELOW_DELTA, ()))
    return granted, reasons, marginal


def value_requests(compiled: Compiled, semantics: str | None = None,
                   engine: "str | Engine" = AUTO) -> tuple[Valuation, np.ndarray]:
    """Every request of ``compiled`` valued by ``engine`` in ``semantics`` (default: the task's), and its
    ratio (eq. 4.4), checked to be finite.

    A cost so near zero that EVSI / cost overflows is refused, naming its request.
    """
    valued = engines.valuation(compiled.problem, semantics, engine, compiled.batches)
    ratios = valued.ratio
    for name, evsi, cost, ratio in zip(valued.names, valued.evsi.tolist(), valued.cost.tolist(), ratios.tolist()):
        if not math.isfinite(ratio):
            raise DescriptionError.at(Given.REQUEST, f"{name}: the ratio EVSI / cost (eq. 4.4) = {evsi:g} / "
                                                     f"{cost:g} is not a finite number; the cost is too small")
    return valued, ratios


def grant_round(
    compiled: Compiled,
    tokens: Mapping[str, int],
    modules: Mapping[str, str | None],
    semantics: str | None = None,
    running: Collection[str] = (),
    rule: GrantRule = GrantRule.MYOPIC,
    engine: "str | Engine" = AUTO,
) -> list[Evaluation]:
    """Value every request of ``compiled`` and decide its grant (sec. 4.2-4.4).

    ``tokens`` are the free tokens of each sensor; ``modules`` gives each request
    (by label) its purposive module, so that a module gets at most one of its
    sensor alternatives; ``running`` are the labels of granted requests being
    re-evaluated.  One :class:`Evaluation` per request, in the order compiled.
    ``rule`` is the paper's myopic rule or the joint one (:class:`GrantRule`); the
    joint rule values requests together exactly, in ``joint`` semantics.  The myopic
    rule values each in ``semantics``, the task's unless given.  ``engine``
    computes the values (:mod:`sensorplan.influence.engines`).

    Examples
    --------
    >>> from sensorplan.descriptions.compile import compile_task
    >>> from sensorplan.descriptions.loader import load_library
    >>> from sensorplan.descriptions.model import Request
    >>> d = load_library("lottery")
    >>> c = compile_task(d, "lottery", requests=[Request("perfect", {"phone": 1.0}),
    ...                                          Request("loose", {"phone": 1.0})])
    >>> [(e.request.model, round(e.ratio, 3), e.reason)
    ...  for e in grant_round(c, {"phone": 1}, {"perfect:phone=1": "perfect", "loose:phone=1": "loose"})]
    [('perfect', 39.2, 'granted'), ('loose', 27.16, 'phone taken')]
    """
    valued, ratios = value_requests(compiled, "joint" if rule is GrantRule.JOINT else semantics, engine)
    problem = compiled.problem
    names = valued.names
    sensors = [compiled.requests[n].sensors for n in names]
    groups = [modules.get(n) for n in names]
    marginal: list[float | None] = [None] * len(names)
    if rule is GrantRule.JOINT:
        granted, reasons, marginal = allocate_jointly(problem, valued.cost.tolist(), ratios.tolist(), sensors,
                                                      tokens, groups, engine)
    else:
        granted_array, reasons = allocate(ratios, sensors, tokens, problem.delta, groups)
        granted = granted_array.tolist()
    return [Evaluation(modules.get(name), compiled.requests[name], Decision(name, g, cause, taken), evsi,
                       action.costs, cost, ratio, name in running, m)
            for name, action, evsi, cost, ratio, g, (cause, taken), m in zip(
                names, problem.sensing, valued.evsi.tolist(), valued.cost.tolist(), ratios.tolist(),
                granted, reasons, marginal)]
