"""The myopic sensor-planning decision problem of sec. 3.3 and chapter 4: one type for every task.

The robot's task has actuator actions a and world variables z.  The variables form
a Bayesian network: each has a table P(z | parents), and a root's table is its
prior.  The utility is additive over the variables, U(a, Z) = sum_v U_v(a, z_v).
Each sensory action A_i is a module model M_i testifying about one or more of the
variables, with P_i(x | z_1, ..., z_k) and a cost C(A_i) combined from the sensors it
holds (eq. 4.4, sec. 4.4.5).  The reports already taken in are kept as findings.

The paper's structure (independent variables, each model and each report about one
of them) is not a second type: it is :attr:`SensingProblem.independent`, a property
an engine may exploit (:mod:`sensorplan.influence.engines`).

Two evaluation semantics (docs/architecture.md, "Semantics"), carried by the problem
as its task declares them:

``joint`` (the default)
    The exact influence diagram: the action chosen after a report serves every
    variable, the utility summed over all of them.
``paper``
    As in fig. 4.4: A_i's branch is evaluated over the variables its model
    testifies about only, with their utilities (eq. 3.3, 4.2, 4.4); so is its
    baseline.

The two agree when the task has one variable.

Example, the Godfather's mood (sec. 2.5-2.6):

>>> import numpy as np
>>> from sensorplan.influence import engines
>>> problem = SensingProblem(
...     variables=(ChanceVariable.root("mood", ("good", "bad"), np.array([0.7, 0.3])),),
...     actions=("state", "family"),
...     utilities={"mood": np.array([[50.0, 50.0], [106.0, -90.0]])},
...     sensing=(SensoryAction("perfect", "mood", ("good", "bad"), np.eye(2), (1.0,)),),
... )
>>> a = engines.assess(problem, "perfect")
>>> round(a.eu_informed, 6), round(a.evsi, 6)
(89.2, 39.2)
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from operator import attrgetter
from typing import TYPE_CHECKING, Literal

import numpy as np

from . import values
from .chance import ChanceVariable
from .values import PROBABILITY_TOLERANCE, SEMANTICS, CostRule, normalised

if TYPE_CHECKING:  # the diagram and pgmpy are imported only when a diagram is built
    from .diagram import InfluenceDiagram

Semantics = Literal["paper", "joint"]
#: The semantics of a problem whose task declares none: the exact decision analysis.
DEFAULT_SEMANTICS: Semantics = "joint"

#: Name of the actuator decision in diagrams built from a sensing problem.
ACTUATOR = "actuator_action"

__all__ = ["ACTUATOR", "DEFAULT_SEMANTICS", "SEMANTICS", "Assessment", "ChanceVariable", "Finding", "Semantics",
           "SensingProblem", "SensoryAction", "Valuation", "check_semantics", "to_influence_diagram"]


_COSTS = attrgetter("costs")


def _unchecked(cls, **fields):
    """An instance of the frozen dataclass ``cls`` with ``fields``, skipping ``__post_init__``."""
    obj = object.__new__(cls)
    obj.__dict__.update(fields)
    return obj


def _combined_costs(sensing: Sequence["SensoryAction"], rule: CostRule) -> np.ndarray:
    """C(A_i) of each sensory action (:func:`~sensorplan.influence.values.combined_cost`), as a read-only array."""
    costs = np.fromiter((values.combined_cost(c, rule) for c in map(_COSTS, sensing)), float, len(sensing))
    costs.flags.writeable = False
    return costs


def check_semantics(semantics: str) -> None:
    """A ``ValueError`` naming the choices unless ``semantics`` is ``joint`` or ``paper``."""
    if semantics not in SEMANTICS:
        raise ValueError(f"semantics must be one of {SEMANTICS}, got {semantics!r}")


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

    @classmethod
    def trusted(cls, name: str, variables: tuple[str, ...], likelihood: np.ndarray) -> "Finding":
        """Build without checking, for a caller whose table is valid by construction (a checked
        sensory action's row, a hard truth)."""
        return _unchecked(cls, name=name, variables=variables, likelihood=likelihood)


@dataclass(frozen=True)
class SensoryAction:
    """A_i: a module model testifying about one or more variables, at a cost (sec. 3.3, 6.3).

    ``likelihood[j, l_1, ..., l_k]`` = P_i(x_j | z_1 = l_1, ..., z_k = l_k), one axis per
    variable in ``variables`` order (a single name may be given for one variable);
    ``costs`` holds C_h(A_i) for each sensor h of the request, which the problem's
    cost rule combines (:meth:`SensingProblem.action_cost`).
    """

    name: str
    variables: tuple[str, ...]
    reports: tuple[str, ...]
    likelihood: np.ndarray = field(repr=False)
    costs: tuple[float, ...] = (1.0,)

    def __post_init__(self) -> None:
        names = (self.variables,) if isinstance(self.variables, str) else tuple(self.variables)
        object.__setattr__(self, "variables", names)
        object.__setattr__(self, "reports", tuple(self.reports))
        object.__setattr__(self, "costs", tuple(float(c) for c in self.costs))
        table = np.asarray(self.likelihood, dtype=float)
        object.__setattr__(self, "likelihood", table)
        if not names or len(set(names)) != len(names):
            raise ValueError(f"sensory action {self.name!r}: name one or more distinct variables")
        if table.ndim != 1 + len(names) or table.shape[0] != len(self.reports):
            raise ValueError(f"sensory action {self.name!r}: the likelihood needs one row per report and one "
                             "axis per variable")
        if not np.all(np.isfinite(table)):
            raise ValueError(f"sensory action {self.name!r}: the likelihood has a NaN or infinite entry")
        if np.any(table < -PROBABILITY_TOLERANCE) or not np.allclose(table.sum(axis=0), 1.0,
                                                                     atol=PROBABILITY_TOLERANCE, rtol=0):
            raise ValueError(f"sensory action {self.name!r}: every P(. | z) column must sum to 1")
        object.__setattr__(self, "likelihood", normalised(table))
        if not all(math.isfinite(c) for c in self.costs):
            raise ValueError(f"sensory action {self.name!r}: the costs must be finite numbers")
        if any(c < 0 for c in self.costs):
            raise ValueError(f"sensory action {self.name!r}: costs must be >= 0")

    @classmethod
    def trusted(cls, name: str, variables: tuple[str, ...], reports: tuple[str, ...], likelihood: np.ndarray,
                costs: tuple[float, ...]) -> "SensoryAction":
        """Build without checking, for a caller that has validated every field (the compiler)."""
        return _unchecked(cls, name=name, variables=variables, reports=reports, likelihood=likelihood, costs=costs)

    def finding(self, report: str) -> Finding:
        """The evidence of ``report``: P(report | z_1, ..., z_k) as a table over the variables."""
        if report not in self.reports:
            raise ValueError(f"{report!r} is not a report of {self.name} ({', '.join(self.reports)})")
        return Finding.trusted(f"{self.name}: {report}", self.variables, self.likelihood[self.reports.index(report)])


@dataclass(frozen=True)
class SensingProblem:
    """World variables as a Bayesian network, findings, actuator actions, utilities, sensory actions and Delta.

    ``variables`` hold their tables P(z | parents), parents among them (a root's
    table is its prior).  ``utilities[v][k, l]`` = U(a_k, z_l); a variable left out
    is in no utility (zeros).  ``delta`` is the minimum accepted interest rate,
    EU(A_0) = Delta (eq. 4.3).  ``cost_rule`` combines a sensory action's sensor
    costs into C(A_i): their sum (eq. 4.4) or the dearest (sec. 4.4.5).
    ``findings`` are the reports taken in so far; ``semantics`` is how the task
    values a report when no caller says otherwise.
    """

    variables: tuple[ChanceVariable, ...]
    actions: tuple[str, ...]
    utilities: Mapping[str, np.ndarray]
    sensing: tuple[SensoryAction, ...] = ()
    delta: float = 0.0
    cost_rule: CostRule = CostRule.SUM
    findings: tuple[Finding, ...] = ()
    semantics: str = DEFAULT_SEMANTICS
    #: The paper's structure: no variable has parents, and every model and report speaks of one
    #: variable, so that the belief is a product of one marginal per variable, which an engine may
    #: exploit.  Derived from the fields at construction.
    independent: bool = field(init=False, repr=False, compare=False)
    #: C(A_i) of every sensory action, in order (eq. 4.4 or sec. 4.4.5), read-only.  Derived
    #: from the fields at construction.
    combined_costs: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        for name in ("variables", "actions", "sensing", "findings"):
            object.__setattr__(self, name, tuple(getattr(self, name)))
        object.__setattr__(self, "independent", _independent(self.variables, self.sensing, self.findings))
        if not isinstance(self.cost_rule, CostRule):
            raise ValueError(f"cost_rule must be a CostRule, got {self.cost_rule!r}")
        object.__setattr__(self, "combined_costs", _combined_costs(self.sensing, self.cost_rule))
        names = [v.name for v in self.variables]
        if not names or len(set(names)) != len(names):
            raise ValueError("variable names must be unique and there must be at least one")
        if not self.actions or len(set(self.actions)) != len(self.actions):
            raise ValueError("actuator actions must be distinct and non-empty")
        check_semantics(self.semantics)
        if not math.isfinite(float(self.delta)):
            raise ValueError(f"delta must be a finite number, got {self.delta!r}")
        if set(self.utilities) - set(names):
            raise ValueError(f"utilities for unknown variables {sorted(set(self.utilities) - set(names))}")
        cards = {v.name: len(v.states) for v in self.variables}
        tables = {}
        for v in self.variables:
            given = self.utilities.get(v.name)
            table = np.zeros((len(self.actions), cards[v.name])) if given is None else np.asarray(given, dtype=float)
            if table.shape != (len(self.actions), cards[v.name]):
                raise ValueError(f"variable {v.name!r}: utilities need shape ({len(self.actions)}, {cards[v.name]})")
            if not np.all(np.isfinite(table)):
                raise ValueError(f"variable {v.name!r}: the utilities have a NaN or infinite entry")
            tables[v.name] = table
            for p in v.parents:
                if p not in cards:
                    raise ValueError(f"variable {v.name!r}: parent {p!r} is not a variable of the problem")
                if v.cpt.shape[1 + v.parents.index(p)] != cards[p]:
                    raise ValueError(f"variable {v.name!r}: one axis entry per state of parent {p!r}")
        object.__setattr__(self, "utilities", tables)
        if topological_order(self.variables) is None:
            raise ValueError("the variables' parents make a cycle")
        seen: set[str] = set()
        for s in self.sensing:
            if s.name in seen:
                raise ValueError(f"sensory action {s.name!r} is listed twice")
            seen.add(s.name)
        items: list[SensoryAction | Finding] = [*self.sensing, *self.findings]
        for item in items:
            for var in item.variables:
                if var not in cards:
                    raise ValueError(f"{item.name!r} speaks of unknown variable {var!r}")
            shape = item.likelihood.shape[1:] if isinstance(item, SensoryAction) else item.likelihood.shape
            if shape != tuple(cards[n] for n in item.variables):
                raise ValueError(f"{item.name!r}: one likelihood column per state of each of its variables")

    @classmethod
    def trusted(cls, variables, actions, utilities, sensing, delta, cost_rule: CostRule = CostRule.SUM,
                findings=(), semantics: str = DEFAULT_SEMANTICS,
                combined_costs: np.ndarray | None = None) -> "SensingProblem":
        """Build without checking, for a caller that has validated every field (the compiler).

        ``combined_costs``, when given, must be what :attr:`combined_costs` would derive:
        a caller that keeps the costs of its requests across problems passes them on.
        """
        variables, sensing, findings = tuple(variables), tuple(sensing), tuple(findings)
        if combined_costs is None:
            combined_costs = _combined_costs(sensing, cost_rule)
        return _unchecked(cls, variables=variables, actions=tuple(actions), utilities=dict(utilities),
                          sensing=sensing, delta=float(delta), cost_rule=cost_rule, findings=findings,
                          semantics=semantics, independent=_independent(variables, sensing, findings),
                          combined_costs=combined_costs)

    @property
    def joint_entries(self) -> int:
        """The entries of one table over every variable's states: the size of the dense joint belief."""
        return math.prod(len(v.states) for v in self.variables)

    def action_cost(self, action: "str | SensoryAction") -> float:
        """C(A_i) of a sensory action: its sensors' costs combined by :attr:`cost_rule`."""
        s = action if isinstance(action, SensoryAction) else self.sensory_action(action)
        return values.combined_cost(s.costs, self.cost_rule)

    def action_costs(self) -> np.ndarray:
        """C(A_i) of every sensory action, in order (read-only)."""
        return self.combined_costs

    def variable(self, name: str) -> ChanceVariable:
        for v in self.variables:
            if v.name == name:
                return v
        raise KeyError(name)

    def sensory_action(self, name: str) -> SensoryAction:
        for s in self.sensing:
            if s.name == name:
                return s
        raise KeyError(name)

    def with_sensing(self, actions: Sequence[SensoryAction]) -> "SensingProblem":
        """This problem with ``actions`` as its sensory actions."""
        return replace(self, sensing=tuple(actions))

    def with_findings(self, *findings: Finding) -> "SensingProblem":
        """This problem with ``findings`` taken in after its own.

        Not checked again: each must be a :meth:`SensoryAction.finding` of this
        problem's variables (a finding built elsewhere goes through the constructor).
        """
        after = (*self.findings, *findings)
        return _unchecked(type(self), **{**self.__dict__, "findings": after,
                                         "independent": _independent(self.variables, self.sensing, after)})

    def utility_scale(self, variables: Sequence[str] | None = None) -> float:
        """The utilities' magnitude over ``variables`` (default all), for the round-off test."""
        names = self.utilities if variables is None else variables
        return sum(float(np.max(np.abs(self.utilities[v]), initial=0.0)) for v in names)

    def aim(self, action: SensoryAction, semantics: str) -> tuple[str, ...]:
        """The variables whose utilities a report's branch sums: all (joint) or its own (paper)."""
        return tuple(v.name for v in self.variables) if semantics == "joint" else action.variables


def _independent(variables: Sequence[ChanceVariable], sensing: Sequence[SensoryAction],
                 findings: Sequence[Finding]) -> bool:
    """Whether the variables are roots and every sensory action and finding speaks of one of them."""
    return (all(not v.parents for v in variables) and all(len(s.variables) == 1 for s in sensing)
            and all(len(f.variables) == 1 for f in findings))


def topological_order(variables: Sequence[ChanceVariable]) -> list[ChanceVariable] | None:
    """The variables, parents before children (None if the parents make a cycle)."""
    by_name = {v.name: v for v in variables}
    done: dict[str, ChanceVariable] = {}
    pending = list(variables)
    while pending:
        ready = [v for v in pending if all(p in done or p not in by_name for p in v.parents)]
        if not ready:
            return None
        for v in ready:
            done[v.name] = v
        pending = [v for v in pending if v.name not in done]
    return list(done.values())


@dataclass(frozen=True)
class Assessment:
    """What granting one sensory action is worth (eq. 3.3, 3.4, 4.2, 4.4).

    ``eu_informed`` is sum_j P(x_j) max_a sum_z P(z | x_j) U(a, z) and ``eu_baseline``
    the matching EU(A_0), both over the variables the semantics asks for;
    ``evsi`` is their difference, ``cost`` is C(A_i) by the problem's cost rule
    and ``ratio`` = EVSI / C(A_i).
    """

    name: str
    semantics: str
    eu_informed: float
    eu_baseline: float
    evsi: float
    cost: float

    @property
    def ratio(self) -> float:
        return values.investment_ratio(self.evsi, self.cost)


@dataclass(frozen=True)
class Valuation:
    """Every sensory action of a problem valued at once: arrays in ``problem.sensing`` order."""

    names: tuple[str, ...]
    evsi: np.ndarray
    eu_informed: np.ndarray
    eu_baseline: np.ndarray
    cost: np.ndarray
    #: The semantics the values are in.
    semantics: str = DEFAULT_SEMANTICS

    @property
    def ratio(self) -> np.ndarray:
        """EVSI / C(A_i) (eq. 4.2, 4.4); costs must be > 0."""
        return values.investment_ratio(self.evsi, self.cost)

    def assessments(self) -> list[Assessment]:
        """One :class:`Assessment` per sensory action."""
        return [Assessment(n, self.semantics, float(i), float(b), float(g), float(c))
                for n, i, b, g, c in zip(self.names, self.eu_informed, self.eu_baseline, self.evsi, self.cost)]


def to_influence_diagram(problem: SensingProblem, observe: Sequence[str] = ()) -> InfluenceDiagram:
    """The exact influence diagram of ``problem`` (the ``joint`` semantics).

    Chance variables: the world variables with their tables, one report variable
    per sensory action (named after it, parents: the variables it speaks of).  One
    decision, :data:`ACTUATOR`, observing the reports named in ``observe``; one
    utility table per variable in a utility, ``U_<variable>``.  Every node's name is
    distinct: a name taken already gets ``_`` added.  Findings are not drawn: the diagram
    is the task's before any report.
    """
    from .diagram import Decision, InfluenceDiagram, UtilityTable

    taken = {v.name for v in problem.variables}

    def distinct(name: str) -> str:
        """``name``, or with ``_`` added until no other node has it: a report named like a variable, a
        variable named ``actuator_action`` or ``U_door`` beside ``door`` still make distinct nodes."""
        while name in taken:
            name += "_"
        taken.add(name)
        return name

    report = {s.name: distinct(s.name) for s in problem.sensing}
    chance = [*problem.variables]
    chance += [ChanceVariable(report[s.name], s.reports, s.variables, s.likelihood) for s in problem.sensing]
    decision = distinct(ACTUATOR)
    aimed = [v for v in problem.variables if np.any(problem.utilities[v.name])] or [problem.variables[0]]
    utilities = [UtilityTable(distinct(f"U_{v.name}"), (decision, v.name), problem.utilities[v.name]) for v in aimed]
    return InfluenceDiagram(chance, [Decision(decision, problem.actions, tuple(report.get(o, o) for o in observe))],
                            utilities)
