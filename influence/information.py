"""The value of information on a general influence diagram (sec. 2.5-2.6).

For the myopic sensing problem of chapter 4, :func:`sensorplan.influence.evpi`
and :func:`sensorplan.influence.assess` give the same numbers in either semantics;
here they are computed on any diagram, exactly.

EVPI of a set of chance variables: how much the maximum expected utility grows
when a decision (by default the first) is taken knowing them.  EVSI of an
observation: the same for a variable that is only evidence about the state, such
as a sensor report; it may be a variable of the diagram or a new one with its
conditional probability table.

Example, fig. 2.6-2.7 (the Godfather, Mr Perfect and Mr Loose):

>>> from sensorplan.influence import examples
>>> d = examples.godfather()
>>> round(diagram_evpi(d, ["mood"]), 6)
39.2
>>> round(diagram_evsi(d, examples.mr_loose()), 6)
27.16
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from .diagram import InfluenceDiagram
from .network import ChanceVariable
from .solver import meu


def value_of_observing(
    diagram: InfluenceDiagram,
    variables: Sequence[str],
    before: str | None = None,
    extra: Sequence[ChanceVariable] = (),
) -> float:
    """MEU with ``variables`` observed before decision ``before``, minus the MEU without."""
    informed = diagram.with_observation(variables, before, extra)
    uninformed = diagram.with_observation((), before, extra) if extra else diagram
    return meu(informed) - meu(uninformed)


def diagram_evpi(diagram: InfluenceDiagram, variables: Sequence[str] | None = None, before: str | None = None) -> float:
    """The expected value of perfect information on ``variables`` (default: all chance).

    The variables must not be influenced by decision ``before`` or a later one
    (perfect information is about the state, not about the future).
    """
    chosen = list(variables) if variables is not None else list(diagram.chance_variables)
    return value_of_observing(diagram, chosen, before)


def diagram_evsi(diagram: InfluenceDiagram, observation: str | ChanceVariable, before: str | None = None) -> float:
    """The expected value of sample information of one observation.

    ``observation`` is the name of a chance variable of the diagram, or a new
    :class:`ChanceVariable` (a report with its P(report | parents)) to add.
    """
    if isinstance(observation, ChanceVariable):
        return value_of_observing(diagram, [observation.name], before, [observation])
    return value_of_observing(diagram, [observation], before)


def with_action(diagram: InfluenceDiagram, decision: str, action: str) -> InfluenceDiagram:
    """``diagram`` with ``decision`` fixed at ``action``: every table that depends on it taken at that action,
    and the decision gone (later decisions still choose optimally)."""
    import numpy as np

    from .diagram import UtilityTable

    k = diagram.decision(decision).actions.index(action)
    chance = []
    for name in diagram.chance_variables:
        v = diagram.network.variable(name)
        if decision in v.parents:
            axis = 1 + v.parents.index(decision)
            v = ChanceVariable(v.name, v.states, tuple(p for p in v.parents if p != decision),
                               np.take(v.cpt, k, axis=axis))
        chance.append(v)
    utilities = [UtilityTable(u.name, tuple(p for p in u.parents if p != decision),
                              np.take(u.table, k, axis=u.parents.index(decision)))
                 if decision in u.parents else u for u in diagram.utilities]
    return InfluenceDiagram(chance, [d for d in diagram.decisions if d.name != decision], utilities)


@dataclass(frozen=True)
class Observation:
    """The value of observing one chance node before the first decision, and its ratio (eq. 4.4) when it
    has a cost: granted when the ratio beats Delta (eq. 4.3)."""

    node: str
    evsi: float
    cost: float | None = None
    ratio: float | None = None
    granted: bool | None = None


@dataclass(frozen=True)
class DiagramValue:
    """What ``voi`` says of a whole influence diagram: EU of each option of the first decision (the later
    ones taken optimally), the MEU, the EVPI of every node it could observe, and each one's EVSI."""

    decision: str
    options: dict[str, float]
    meu: float
    evpi: float
    observations: tuple[Observation, ...]
    delta: float | None


def observable(diagram: InfluenceDiagram, before: str | None = None) -> list[str]:
    """The chance nodes decision ``before`` (the first) could observe and does not: none it sees already,
    and none it or a later decision influences."""
    target = before if before is not None else diagram.decisions[0].name
    later: set[str] = set()
    seen: set[str] = set()
    reached = False
    for d in diagram.decisions:
        if d.name == target:
            reached = True
        if reached:
            later |= diagram.network.descendants(d.name)
        else:
            seen |= set(d.observes)
    seen |= set(diagram.decision(target).observes)
    return [v for v in diagram.chance_variables if v not in seen and v not in later]


def diagram_value(diagram: InfluenceDiagram, costs: dict[str, float] | None = None,
                  delta: float | None = None) -> DiagramValue:
    """EU of each option of the first decision, MEU, EVPI and every observable node's EVSI; with ``costs``
    (node -> C) each such node's ratio EVSI / C, granted when it beats ``delta``.

    Examples
    --------
    The Godfather's mood, observed before NN chooses (fig. 2.6): worth 39.2.

    >>> from sensorplan.influence import examples
    >>> v = diagram_value(examples.godfather(), {"mood": 8.0}, delta=1.0)
    >>> {a: round(u, 6) for a, u in v.options.items()}, round(v.evpi, 6)
    ({'state': 50.0, 'family': 47.2}, 39.2)
    >>> [(o.node, round(o.evsi, 6), round(o.ratio, 6), o.granted) for o in v.observations]
    [('mood', 39.2, 4.9, True)]
    """
    from .values import investment_ratio

    costs = dict(costs or {})
    first = diagram.decisions[0]
    nodes = observable(diagram)
    unknown = sorted(set(costs) - set(nodes))
    if unknown:
        raise ValueError(f"a cost for {unknown[0]}, which is not a chance node the first decision ({first.name}) "
                         f"could observe; those are {', '.join(nodes) or 'none'}")
    base = meu(diagram)
    options = {a: meu(with_action(diagram, first.name, a)) for a in first.actions}
    observations = []
    for node in nodes:
        evsi = value_of_observing(diagram, [node])
        cost = costs.get(node)
        ratio = investment_ratio(evsi, cost) if cost is not None else None
        granted = (ratio > delta) if ratio is not None and delta is not None else None
        observations.append(Observation(node, evsi, cost, ratio, granted))
    evpi = value_of_observing(diagram, nodes) if nodes else 0.0
    return DiagramValue(first.name, options, base, evpi, tuple(observations), delta)
