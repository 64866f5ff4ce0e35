"""Sensing problems whose world variables form a Bayesian network, solved exactly in numpy.

The paper's world variables are independent and each module model reports on one
of them (sec. 3.3).  Here the variables have parents (a door shut more often at
night), a model may testify about several of them (P(x | door, pos)), and the
reports already taken in are kept as findings.  The belief is then the network's
posterior, not a product of marginals, and the value of a report follows the
exact influence diagram over it:

    EVSI_i = sum_x max_a sum_Z P(Z, x | e) U(a, Z) - max_a sum_Z P(Z | e) U(a, Z)

with U(a, Z) = sum_v U_v(a, z_v), e the findings, and the reports conditionally
independent given the world (sec. 3.3).  In ``joint`` semantics U sums over every
variable; in ``paper`` semantics over the variables the report testifies about,
each with its marginal belief (eq. 3.3 over Z_i): for the paper's structure both
are the definitions of :mod:`sensorplan.influence.sensing`.

This is the ``fast`` engine: one dense posterior over the world variables, one
matrix product per report.  :mod:`sensorplan.influence.pgmpy_engine` answers the
same questions through pgmpy's inference, and the tests hold the two to 1e-9.

Example, a clock that tells the time, which tells about the door:

>>> import numpy as np
>>> from sensorplan.influence.chance import ChanceVariable
>>> time = ChanceVariable("time", ("night", "day"), (), np.array([0.35, 0.65]))
>>> door = ChanceVariable("door", ("open", "closed"), ("time",), np.array([[0.2, 0.75], [0.8, 0.25]]))
>>> clock = Testimony("clock", ("time",), ("night_seen", "day_seen"), np.array([[0.95, 0.05], [0.05, 0.95]]))
>>> problem = NetworkProblem((time, door), ("go", "abort"),
...                          {"time": np.zeros((2, 2)), "door": np.array([[15.0, -30.0], [-15.0, 15.0]])},
...                          (clock,), delta=0.05)
>>> round(float(marginals(problem)["door"][0]), 4)
0.5575
>>> v = network_valuation(problem, "joint")
>>> round(float(v.evsi[0]), 4), float(network_valuation(problem, "paper").evsi[0])
(6.4219, 0.0)
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from . import values
from .chance import ChanceVariable
from .limits import check_size
from .sensing import DEFAULT_SEMANTICS, SensingProblem, Semantics, Valuation, check_semantics
from .values import PROBABILITY_TOLERANCE, CostRule

#: World variables one dense posterior holds at most (a numpy array has at most 64 axes).
MAX_VARIABLES = 48


@dataclass(frozen=True)
class Testimony:
    """A sensory action whose model testifies about several variables: P_i(x | z_1, ..., z_k).

    ``likelihood[j, l_1, ..., l_k]`` = P(x_j | z_1 = l_1, ..., z_k = l_k); ``costs``
    hold C_h(A_i) for each sensor h of the request (eq. 4.4).
    """

    name: str
    variables: tuple[str, ...]
    reports: tuple[str, ...]
    likelihood: np.ndarray = field(repr=False)
    costs: tuple[float, ...] = (1.0,)

    def __post_init__(self) -> None:
        object.__setattr__(self, "variables", tuple(self.variables))
        object.__setattr__(self, "reports", tuple(self.reports))
        object.__setattr__(self, "costs", tuple(float(c) for c in self.costs))
        table = np.asarray(self.likelihood, dtype=float)
        object.__setattr__(self, "likelihood", table)
        if not self.variables or len(set(self.variables)) != len(self.variables):
            raise ValueError(f"testimony {self.name!r}: name one or more distinct variables")
        if table.ndim != 1 + len(self.variables) or table.shape[0] != len(self.reports):
            raise ValueError(f"testimony {self.name!r}: the table needs one row per report and one axis per variable")
        if not np.all(np.isfinite(table)) or np.any(table < 0):
            raise ValueError(f"testimony {self.name!r}: probabilities must be finite and >= 0")
        if not np.allclose(table.sum(axis=0), 1.0, atol=PROBABILITY_TOLERANCE, rtol=0):
            raise ValueError(f"testimony {self.name!r}: every P(. | z) column must sum to 1")
        if not all(math.isfinite(c) and c >= 0 for c in self.costs):
            raise ValueError(f"testimony {self.name!r}: costs must be finite and >= 0")

    @classmethod
    def trusted(cls, name: str, variables: tuple[str, ...], reports: tuple[str, ...], likelihood: np.ndarray,
                costs: tuple[float, ...]) -> "Testimony":
        """Build without checking, for a caller that has validated every field (the compiler)."""
        obj = object.__new__(cls)
        obj.__dict__.update(name=name, variables=variables, reports=reports, likelihood=likelihood, costs=costs)
        return obj

    def finding(self, report: str) -> "Finding":
        """The evidence of ``report``: P(report | z_1, ..., z_k) as a table over the variables."""
        if report not in self.reports:
            raise ValueError(f"{report!r} is not a report of {self.name} ({', '.join(self.reports)})")
        return Finding(f"{self.name}: {report}", self.variables, self.likelihood[self.reports.index(report)])


@dataclass(frozen=True)
class Finding:
    """A report taken in, as evidence: P(x_seen | z_1, ..., z_k) over the variables it spoke of."""

    name: str
    variables: tuple[str, ...]
    likelihood: np.ndarray = field(repr=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "variables", tuple(self.variables))
        table = np.asarray(self.likelihood, dtype=float)
        object.__setattr__(self, "likelihood", table)
        if table.ndim != len(self.variables) or not np.all(np.isfinite(table)) or np.any(table < 0) \
                or np.any(table > 1 + PROBABILITY_TOLERANCE):
            raise ValueError(f"finding {self.name!r}: one axis per variable, probabilities in [0, 1]")


@dataclass(frozen=True)
class NetworkProblem:
    """World variables as a Bayesian network, findings, actuator actions, utilities and testimonies.

    ``world`` are the variables with their tables P(z | parents), parents among
    them; ``utilities[v][k, l]`` = U(a_k, z_l) for every world variable v (zeros
    for one outside the task's aim, a hidden variable among them); ``findings``
    are the reports taken in so far; ``delta`` and ``cost_rule`` are as in
    :class:`~sensorplan.influence.sensing.SensingProblem`.
    """

    world: tuple[ChanceVariable, ...]
    actions: tuple[str, ...]
    utilities: Mapping[str, np.ndarray]
    sensing: tuple[Testimony, ...] = ()
    delta: float = 0.0
    cost_rule: CostRule = CostRule.SUM
    findings: tuple[Finding, ...] = ()

    def __post_init__(self) -> None:
        for name in ("world", "actions", "sensing", "findings"):
            object.__setattr__(self, name, tuple(getattr(self, name)))
        object.__setattr__(self, "utilities", {k: np.asarray(v, dtype=float) for k, v in self.utilities.items()})
        names = [v.name for v in self.world]
        if not names or len(set(names)) != len(names):
            raise ValueError("world variable names must be unique and there must be at least one")
        if not self.actions or len(set(self.actions)) != len(self.actions):
            raise ValueError("actuator actions must be distinct and non-empty")
        if not math.isfinite(float(self.delta)):
            raise ValueError(f"delta must be a finite number, got {self.delta!r}")
        cards = {v.name: len(v.states) for v in self.world}
        for v in self.world:
            for p in v.parents:
                if p not in cards:
                    raise ValueError(f"variable {v.name!r}: parent {p!r} is not a world variable")
                if v.cpt.shape[1 + v.parents.index(p)] != cards[p]:
                    raise ValueError(f"variable {v.name!r}: one axis entry per state of parent {p!r}")
            table = self.utilities.get(v.name)
            if table is None or table.shape != (len(self.actions), cards[v.name]) or not np.all(np.isfinite(table)):
                raise ValueError(f"variable {v.name!r}: utilities need finite entries of shape "
                                 f"({len(self.actions)}, {cards[v.name]})")
        if set(self.utilities) - set(names):
            raise ValueError(f"utilities for unknown variables {sorted(set(self.utilities) - set(names))}")
        if topological_order(self.world) is None:
            raise ValueError("the world variables' parents make a cycle")
        seen: set[str] = set()
        items: list[Testimony | Finding] = [*self.sensing, *self.findings]
        for item in items:
            for var in item.variables:
                if var not in cards:
                    raise ValueError(f"{item.name!r} speaks of unknown variable {var!r}")
            shape = item.likelihood.shape[1:] if isinstance(item, Testimony) else item.likelihood.shape
            if shape != tuple(cards[n] for n in item.variables):
                raise ValueError(f"{item.name!r}: one table axis entry per state of each of its variables")
        for s in self.sensing:
            if s.name in seen:
                raise ValueError(f"sensory action {s.name!r} is listed twice")
            seen.add(s.name)

    @classmethod
    def trusted(cls, world, actions, utilities, sensing, delta, cost_rule: CostRule = CostRule.SUM,
                findings=()) -> "NetworkProblem":
        """Build without checking, for a caller that has validated every field (the compiler)."""
        obj = object.__new__(cls)
        obj.__dict__.update(world=tuple(world), actions=tuple(actions), utilities=dict(utilities),
                            sensing=tuple(sensing), delta=float(delta), cost_rule=cost_rule, findings=tuple(findings))
        return obj

    def action_cost(self, action: "str | Testimony") -> float:
        """C(A_i) of a sensory action: its sensors' costs combined by :attr:`cost_rule`."""
        s = action if isinstance(action, Testimony) else self.sensory_action(action)
        return values.combined_cost(s.costs, self.cost_rule)

    def sensory_action(self, name: str) -> Testimony:
        for s in self.sensing:
            if s.name == name:
                return s
        raise KeyError(name)

    def variable(self, name: str) -> ChanceVariable:
        for v in self.world:
            if v.name == name:
                return v
        raise KeyError(name)

    @property
    def paper_structure(self) -> bool:
        """True when the variables are independent, no report has been kept, and each testimony is about one."""
        return (not self.findings and all(not v.parents for v in self.world)
                and all(len(s.variables) == 1 for s in self.sensing))


def topological_order(world: Sequence[ChanceVariable]) -> list[ChanceVariable] | None:
    """The variables, parents before children (None if the parents make a cycle)."""
    by_name = {v.name: v for v in world}
    done: dict[str, ChanceVariable] = {}
    pending = list(world)
    while pending:
        ready = [v for v in pending if all(p in done or p not in by_name for p in v.parents)]
        if not ready:
            return None
        for v in ready:
            done[v.name] = v
        pending = [v for v in pending if v.name not in done]
    return list(done.values())


def as_network(problem: SensingProblem) -> NetworkProblem:
    """A problem of the paper's structure as a network: roots with their priors, one-variable testimonies."""
    world = tuple(ChanceVariable(v.name, v.states, (), v.prior) for v in problem.variables)
    sensing = tuple(Testimony.trusted(s.name, (s.variable,), s.reports, s.likelihood, s.costs)
                    for s in problem.sensing)
    return NetworkProblem.trusted(world, problem.actions, problem.utilities, sensing, problem.delta,
                                  problem.cost_rule)


def _axes(problem: NetworkProblem) -> dict[str, int]:
    return {v.name: i for i, v in enumerate(problem.world)}


def posterior(problem: NetworkProblem) -> np.ndarray:
    """P(Z | e): the joint belief over the world variables given the findings, axes in ``world`` order."""
    axes = _axes(problem)
    shape = [len(v.states) for v in problem.world]
    check_size("the joint belief over the world variables", list(axes), len(axes), MAX_VARIABLES, "variables")
    check_size("the joint belief over the world variables", list(axes), math.prod(shape))
    # One factor at a time, broadcast over the world's axes: any number of findings, no operand limit.
    joint = np.ones(shape)
    for v in problem.world:
        joint = joint * spread(problem, v.cpt, (v.name, *v.parents))
    for f in problem.findings:
        joint = joint * spread(problem, f.likelihood, f.variables)
        total = float(joint.sum())
        if not total > 0:
            raise ValueError("the reports taken in are impossible together under the task's network")
        joint = joint / total  # renormalised at each report: many reports must not underflow to 0
    return joint / float(joint.sum())


def merged_findings(findings: Sequence[Finding]) -> tuple[Finding, ...]:
    """The findings with one per set of variables: their likelihoods multiplied, scaled to a largest entry of 1.

    A likelihood's scale does not change a posterior, and the scaling at every step
    keeps hundreds of reports from underflowing to 0 (an impossible combination
    stays all zeros).
    """
    merged: dict[tuple[str, ...], Finding] = {}
    for f in findings:
        before = merged.get(f.variables)
        table = f.likelihood if before is None else before.likelihood * f.likelihood
        top = float(table.max())
        name = f.name if before is None else f"{before.name}; {f.name}"
        merged[f.variables] = Finding(name, f.variables, table / top if top > 0 else table)
    return tuple(merged.values())


def marginals(problem: NetworkProblem) -> dict[str, np.ndarray]:
    """P(z_v | e) for every world variable: the beliefs a planner shows."""
    joint = posterior(problem)
    everything = set(range(joint.ndim))
    return {v.name: joint.sum(axis=tuple(everything - {i})) for i, v in enumerate(problem.world)}


def utility_table(problem: NetworkProblem, variables: Sequence[str] | None = None) -> np.ndarray:
    """U(a, Z) = sum_v U_v(a, z_v) over ``variables`` (default all), shape (p, *world cards)."""
    axes = _axes(problem)
    cards = [len(v.states) for v in problem.world]
    check_size("the utility over the world variables", ["actuator actions", *axes],
               len(problem.actions) * math.prod(cards))
    total = np.zeros((len(problem.actions), *cards))
    for name in (axes if variables is None else variables):
        shape = [len(problem.actions)] + [1] * len(cards)
        shape[1 + axes[name]] = cards[axes[name]]
        total = total + problem.utilities[name].reshape(shape)
    return total


def spread(problem: NetworkProblem, table: np.ndarray, variables: Sequence[str]) -> np.ndarray:
    """A table over ``variables`` (after any leading axes) broadcast to the world's axes."""
    axes = _axes(problem)
    lead = table.ndim - len(variables)
    order = sorted(range(len(variables)), key=lambda i: axes[variables[i]])
    moved = np.transpose(table, [*range(lead), *(lead + i for i in order)])
    shape = list(moved.shape[:lead]) + [1] * len(axes)
    for i in order:
        shape[lead + axes[variables[i]]] = table.shape[lead + i]
    return moved.reshape(shape)


def scale(problem: NetworkProblem, variables: Sequence[str]) -> float:
    """The utilities' magnitude over ``variables``, for the round-off test (values.is_round_off)."""
    return sum(float(np.max(np.abs(problem.utilities[v]), initial=0.0)) for v in variables)


def aims(problem: NetworkProblem, action: Testimony, semantics: Semantics) -> list[str]:
    """The variables whose utilities a report's branch sums: all (joint) or its own (paper)."""
    return [v.name for v in problem.world] if semantics == "joint" else list(action.variables)


def network_valuation(problem: NetworkProblem, semantics: Semantics = DEFAULT_SEMANTICS) -> Valuation:
    """EVSI of every testimony of ``problem``, exactly, from the dense posterior.

    Examples
    --------
    >>> from sensorplan.influence import examples
    >>> v = network_valuation(as_network(examples.godfather_problem()))
    >>> v.names, v.evsi.round(6).tolist()
    (('perfect', 'loose'), [39.2, 27.16])
    """
    check_semantics(semantics)
    joint = posterior(problem)
    m = len(problem.sensing)
    evsi, informed, baseline = np.zeros(m), np.zeros(m), np.zeros(m)
    cost = np.array([problem.action_cost(s) for s in problem.sensing])
    tables: dict[tuple[str, ...], tuple[np.ndarray, float]] = {}
    for i, s in enumerate(problem.sensing):
        aim = tuple(aims(problem, s, semantics))
        if aim not in tables:
            u = utility_table(problem, aim).reshape(len(problem.actions), -1)
            tables[aim] = (u, float(np.max(u @ joint.reshape(-1))))
        u, base = tables[aim]
        with_report = (spread(problem, s.likelihood, s.variables) * joint).reshape(len(s.reports), -1)
        gain = float((with_report @ u.T).max(axis=1).sum()) - base
        evsi[i] = 0.0 if values.is_round_off(gain, scale(problem, aim)) else gain
        baseline[i] = base
        informed[i] = base + evsi[i]
    return Valuation(tuple(s.name for s in problem.sensing), evsi, informed, baseline, cost)


def chosen(problem: NetworkProblem, actions: Sequence[str]) -> list[Testimony]:
    """The testimonies named, each once (a name given twice is refused)."""
    out = [problem.sensory_action(a) for a in actions]
    if len({s.name for s in out}) != len(out):
        raise ValueError(f"a sensory action is listed twice in {list(actions)}")
    return out


def network_together_evsi(problem: NetworkProblem, actions: Sequence[str]) -> float:
    """The EVSI of several testimonies observed together, in ``joint`` semantics (cf. sensing.together_evsi)."""
    named = chosen(problem, actions)
    if not named:
        return 0.0
    joint = posterior(problem)
    check_size("the EVSI of requests together", [*(s.name for s in named), "world"],
               math.prod(len(s.reports) for s in named) * joint.size)
    weight = joint
    for k, s in enumerate(named):
        table = spread(problem, s.likelihood, s.variables)
        weight = weight[None, ...] * table.reshape((len(s.reports),) + (1,) * k + table.shape[1:])
    everything = [v.name for v in problem.world]
    u = utility_table(problem).reshape(len(problem.actions), -1)
    scores = weight.reshape(-1, joint.size) @ u.T
    gain = float(scores.max(axis=1).sum()) - float(np.max(u @ joint.reshape(-1)))
    return 0.0 if values.is_round_off(gain, scale(problem, everything)) else gain


def network_action_values(problem: NetworkProblem) -> np.ndarray:
    """EU(a) = sum_v sum_z P(z_v | e) U_v(a, z_v) for every actuator action (eq. 2.3)."""
    beliefs = marginals(problem)
    return sum((problem.utilities[v] @ p for v, p in beliefs.items()), start=np.zeros(len(problem.actions)))


def network_evpi(problem: NetworkProblem, variables: Sequence[str] | None = None,
                 semantics: Semantics = "joint") -> float:
    """The expected value of perfect information on ``variables`` (default: all), given the findings.

    ``joint``: the value of knowing them all before acting, every utility summed.
    ``paper``: the sum over them of each one's value in its own sub-problem (its
    own utilities, its marginal belief), as :func:`sensorplan.influence.sensing.evpi`.
    """
    check_semantics(semantics)
    names = [v.name for v in problem.world] if variables is None else list(variables)
    if semantics == "paper":
        beliefs = marginals(problem)
        return float(sum(values.evpi(beliefs[n], problem.utilities[n]) for n in names))
    joint = posterior(problem)
    axes = _axes(problem)
    u = utility_table(problem)
    weighted = u * joint[None, ...]
    hidden = tuple(1 + i for n, i in axes.items() if n not in names)
    informed = float(weighted.sum(axis=hidden).max(axis=0).sum())
    return informed - float(np.max(u.reshape(len(problem.actions), -1) @ joint.reshape(-1)))


def variable_states(problem: "NetworkProblem | SensingProblem") -> dict[str, tuple[str, ...]]:
    """Each world variable's states, for either kind of problem."""
    if isinstance(problem, NetworkProblem):
        return {v.name: v.states for v in problem.world}
    return {v.name: v.states for v in problem.variables}


def network_diagram(problem: NetworkProblem, observe: Sequence[str] = ()):
    """The exact influence diagram of ``problem`` (cf. :func:`sensorplan.influence.sensing.to_influence_diagram`).

    Chance variables: the world variables with their tables, one report variable
    per testimony (parents: the variables it speaks of).  One decision observing
    the reports named in ``observe``; one utility table per variable in the
    task's aim.  Findings are not drawn: the diagram is the task's before any report.
    """
    from .diagram import Decision, InfluenceDiagram, UtilityTable
    from .sensing import ACTUATOR

    chance = [*problem.world]
    chance += [ChanceVariable(s.name, s.reports, s.variables, s.likelihood) for s in problem.sensing]
    utilities = [UtilityTable(f"U_{v.name}", (ACTUATOR, v.name), problem.utilities[v.name])
                 for v in problem.world if np.any(problem.utilities[v.name])]
    return InfluenceDiagram(chance, [Decision(ACTUATOR, problem.actions, tuple(observe))], utilities)
