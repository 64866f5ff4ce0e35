"""The myopic sensor-planning decision problem of sec. 3.3 and chapter 4.

The robot's task has actuator actions a and world-state variables z (each with its
prior); the utility is additive over the variables, U(a, z) = sum_v U_v(a, z_v).
Each sensory action A_i is a module model M_i reporting x about one variable, with
P_i(x | z) and a cost C(A_i) summed over the sensors it holds (eq. 4.4).  The
sensory-action root of fig. 3.1 / 4.4 chooses between the A_i and acting now (A_0).

Two evaluation semantics (docs/architecture.md, "Semantics"):

``paper`` (default)
    As in fig. 4.4: A_i's branch is evaluated over its own variable only, with the
    utilities U(a, z) for z in Z_i (eq. 3.3, 4.2, 4.4); so is its baseline.
``joint``
    The exact influence diagram: all variables in every branch, the utility summed
    over them.  The report still speaks of one variable, but the action chosen
    after it must also serve the others.

The two agree when the task has one variable.

Example, the Godfather's mood (sec. 2.5-2.6):

>>> import numpy as np
>>> problem = SensingProblem(
...     variables=(StateVariable("mood", ("good", "bad"), np.array([0.7, 0.3])),),
...     actions=("state", "family"),
...     utilities={"mood": np.array([[50.0, 50.0], [106.0, -90.0]])},
...     sensing=(SensoryAction("perfect", "mood", ("good", "bad"), np.eye(2), (1.0,)),),
... )
>>> a = assess(problem, "perfect")
>>> round(a.eu_informed, 6), round(a.evsi, 6)
(89.2, 39.2)
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Literal

import math

import numpy as np

from . import values
from .limits import check_size
from .values import PROBABILITY_TOLERANCE, CostRule

if TYPE_CHECKING:  # the diagram and pgmpy are imported only when a diagram is built
    from .diagram import InfluenceDiagram

Semantics = Literal["paper", "joint"]
SEMANTICS: tuple[str, ...] = ("paper", "joint")
#: The semantics of every function here, of the planner and of ``voi`` unless told otherwise.
DEFAULT_SEMANTICS: Semantics = "paper"

#: Name of the actuator decision in diagrams built from a sensing problem.
ACTUATOR = "actuator_action"


def _unchecked(cls, **fields):
    """An instance of the frozen dataclass ``cls`` with ``fields``, skipping ``__post_init__``."""
    obj = object.__new__(cls)
    obj.__dict__.update(fields)
    return obj


@dataclass(frozen=True)
class StateVariable:
    """A world-state variable: its states and their prior P(z)."""

    name: str
    states: tuple[str, ...]
    prior: np.ndarray = field(repr=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "states", tuple(self.states))
        prior = np.asarray(self.prior, dtype=float)
        object.__setattr__(self, "prior", prior)
        if prior.shape != (len(self.states),):
            raise ValueError(f"variable {self.name!r}: prior needs one entry per state")
        if not np.all(np.isfinite(prior)):
            raise ValueError(f"variable {self.name!r}: the prior has a NaN or infinite entry")
        if np.any(prior < 0) or abs(prior.sum() - 1.0) > PROBABILITY_TOLERANCE:
            raise ValueError(f"variable {self.name!r}: prior must be >= 0 and sum to 1")


@dataclass(frozen=True)
class SensoryAction:
    """A_i: a module model reporting on one state variable, at a cost (sec. 3.3, 6.3).

    ``likelihood[j, l] = P_i(x_j | z_l)``; ``costs`` holds C_h(A_i) for each sensor h
    of the request, and :attr:`cost` is their sum (eq. 4.4).
    """

    name: str
    variable: str
    reports: tuple[str, ...]
    likelihood: np.ndarray = field(repr=False)
    costs: tuple[float, ...] = (1.0,)

    def __post_init__(self) -> None:
        object.__setattr__(self, "reports", tuple(self.reports))
        object.__setattr__(self, "costs", tuple(float(c) for c in self.costs))
        likelihood = np.asarray(self.likelihood, dtype=float)
        object.__setattr__(self, "likelihood", likelihood)
        if likelihood.ndim != 2 or likelihood.shape[0] != len(self.reports):
            raise ValueError(f"sensory action {self.name!r}: likelihood needs one row per report")
        if not np.all(np.isfinite(likelihood)):
            raise ValueError(f"sensory action {self.name!r}: the likelihood has a NaN or infinite entry")
        if not all(math.isfinite(c) for c in self.costs):
            raise ValueError(f"sensory action {self.name!r}: the costs must be finite numbers")
        if np.any(likelihood < 0) or not np.allclose(
            likelihood.sum(axis=0), 1.0, atol=PROBABILITY_TOLERANCE, rtol=0
        ):
            raise ValueError(f"sensory action {self.name!r}: every P(. | z) column must sum to 1")
        if any(c < 0 for c in self.costs):
            raise ValueError(f"sensory action {self.name!r}: costs must be >= 0")

    @property
    def cost(self) -> float:
        """C(A_i) = sum_h C_h(A_i) (eq. 4.4)."""
        return float(sum(self.costs))

    @classmethod
    def trusted(cls, name: str, variable: str, reports: tuple[str, ...], likelihood: np.ndarray,
                costs: tuple[float, ...]) -> "SensoryAction":
        """Build without checking, for a caller that has validated every field (the compiler)."""
        return _unchecked(cls, name=name, variable=variable, reports=reports, likelihood=likelihood, costs=costs)


@dataclass(frozen=True)
class SensingProblem:
    """State variables, actuator actions, per-variable utilities, sensory actions and Delta.

    ``utilities[v][k, l] = U(a_k, z_l)`` for the states z_l of variable v.
    ``delta`` is the minimum accepted interest rate, EU(A_0) = Delta (eq. 4.3).
    ``cost_rule`` combines a sensory action's sensor costs into C(A_i): their sum
    (eq. 4.4) or the dearest (sec. 4.4.5).
    """

    variables: tuple[StateVariable, ...]
    actions: tuple[str, ...]
    utilities: Mapping[str, np.ndarray]
    sensing: tuple[SensoryAction, ...] = ()
    delta: float = 0.0
    cost_rule: CostRule = CostRule.SUM

    def __post_init__(self) -> None:
        object.__setattr__(self, "variables", tuple(self.variables))
        object.__setattr__(self, "actions", tuple(self.actions))
        object.__setattr__(self, "sensing", tuple(self.sensing))
        tables = {k: np.asarray(v, dtype=float) for k, v in self.utilities.items()}
        object.__setattr__(self, "utilities", tables)
        names = [v.name for v in self.variables]
        if len(set(names)) != len(names) or not names:
            raise ValueError("state variable names must be unique and there must be at least one")
        if len(set(self.actions)) != len(self.actions) or not self.actions:
            raise ValueError("actuator actions must be distinct and non-empty")
        if not isinstance(self.cost_rule, CostRule):
            raise ValueError(f"cost_rule must be a CostRule, got {self.cost_rule!r}")
        if not math.isfinite(float(self.delta)):
            raise ValueError(f"delta must be a finite number, got {self.delta!r}")
        for name, table in tables.items():
            if not np.all(np.isfinite(table)):
                raise ValueError(f"variable {name!r}: the utilities have a NaN or infinite entry")
        for v in self.variables:
            given = tables.get(v.name)
            if given is None or given.shape != (len(self.actions), len(v.states)):
                raise ValueError(
                    f"variable {v.name!r}: utilities need shape ({len(self.actions)}, {len(v.states)})"
                )
        if set(tables) - set(names):
            raise ValueError(f"utilities for unknown variables {sorted(set(tables) - set(names))}")
        seen = set()
        for s in self.sensing:
            if s.name in seen:
                raise ValueError(f"sensory action {s.name!r} is listed twice")
            seen.add(s.name)
            if s.variable not in names:
                raise ValueError(f"sensory action {s.name!r} reports on unknown variable {s.variable!r}")
            if s.likelihood.shape[1] != len(self.variable(s.variable).states):
                raise ValueError(f"sensory action {s.name!r}: one likelihood column per state of {s.variable!r}")

    @classmethod
    def trusted(cls, variables, actions, utilities, sensing, delta,
                cost_rule: CostRule = CostRule.SUM) -> "SensingProblem":
        """Build without checking, for a caller that has validated every field (the compiler)."""
        return _unchecked(cls, variables=tuple(variables), actions=tuple(actions), utilities=dict(utilities),
                          sensing=tuple(sensing), delta=float(delta), cost_rule=cost_rule)

    def action_cost(self, action: "str | SensoryAction") -> float:
        """C(A_i) of a sensory action: its sensors' costs combined by :attr:`cost_rule`."""
        s = action if isinstance(action, SensoryAction) else self.sensory_action(action)
        return values.combined_cost(s.costs, self.cost_rule)

    def variable(self, name: str) -> StateVariable:
        for v in self.variables:
            if v.name == name:
                return v
        raise KeyError(name)

    def sensory_action(self, name: str) -> SensoryAction:
        for s in self.sensing:
            if s.name == name:
                return s
        raise KeyError(name)


@dataclass(frozen=True)
class Assessment:
    """What granting one sensory action is worth (eq. 3.3, 3.4, 4.2, 4.4).

    ``eu_informed`` is sum_j P(x_j) max_a sum_z P(z | x_j) U(a, z) and ``eu_baseline``
    the matching EU(A_0), both over the variables the semantics asks for;
    ``evsi`` is their difference, ``cost`` is C(A_i) by the cost rule asked for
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


def action_values(problem: SensingProblem) -> np.ndarray:
    """EU(a) = sum_v sum_z P(z) U_v(a, z) for every actuator action (eq. 2.3)."""
    return sum(
        (values.expected_utilities(v.prior, problem.utilities[v.name]) for v in problem.variables),
        start=np.zeros(len(problem.actions)),
    )


def uninformed(problem: SensingProblem) -> tuple[str, float]:
    """The action taken now and its value EU(A_0) (eq. 3.4), over all variables."""
    best, value = values.bayes_decision(action_values(problem))
    return problem.actions[best], value


def check_semantics(semantics: str) -> None:
    """A ``ValueError`` naming the choices unless ``semantics`` is ``paper`` or ``joint``."""
    if semantics not in SEMANTICS:
        raise ValueError(f"semantics must be one of {SEMANTICS}, got {semantics!r}")


def other_values(problem: SensingProblem, exclude: set[str]) -> np.ndarray:
    """EU(a) earned from every variable not in ``exclude`` (what a report about the others leaves)."""
    total = np.zeros(len(problem.actions))
    for v in problem.variables:
        if v.name not in exclude:
            total = total + values.expected_utilities(v.prior, problem.utilities[v.name])
    return total


def assess(
    problem: SensingProblem, action: str | SensoryAction, semantics: Semantics = DEFAULT_SEMANTICS,
) -> Assessment:
    """The value of one sensory action under ``semantics``, its cost by the problem's cost rule.

    Examples
    --------
    Mr Loose on the Godfather's mood (sec. 2.6, table 2.1), at a cost of 1:

    >>> from sensorplan.influence import examples
    >>> a = assess(examples.godfather_problem(), "loose")
    >>> round(a.evsi, 6), round(a.eu_informed, 6), round(a.ratio, 6)
    (27.16, 77.16, 27.16)
    """
    check_semantics(semantics)
    s = action if isinstance(action, SensoryAction) else problem.sensory_action(action)
    var = problem.variable(s.variable)
    utility = problem.utilities[var.name]
    other = other_values(problem, {var.name}) if semantics == "joint" else np.zeros(len(problem.actions))
    baseline = float(np.max(values.expected_utilities(var.prior, utility) + other))
    gain = values.evsi(var.prior, s.likelihood, utility, other)
    return Assessment(s.name, semantics, baseline + gain, baseline, gain, problem.action_cost(s))


@dataclass(frozen=True)
class Valuation:
    """Every sensory action of a problem valued at once: arrays in ``problem.sensing`` order."""

    names: tuple[str, ...]
    evsi: np.ndarray
    eu_informed: np.ndarray
    eu_baseline: np.ndarray
    cost: np.ndarray

    @property
    def ratio(self) -> np.ndarray:
        """EVSI / C(A_i) (eq. 4.2, 4.4); costs must be > 0."""
        return values.investment_ratio(self.evsi, self.cost)


#: A problem's sensory actions stacked per variable: ``batches[v] = (indices into
#: problem.sensing, likelihoods of shape (k, n, q))``.
Batches = Mapping[str, tuple[np.ndarray, np.ndarray]]


def stack_batches(problem: SensingProblem) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """The sensory actions of ``problem`` stacked per variable, for :func:`valuation`.

    Tables with fewer reports are padded with rows of zeros.  A compiler that
    builds the tables stacked anyway hands its own stacks to :func:`valuation`.
    """
    by_variable: dict[str, list[int]] = {}
    for i, s in enumerate(problem.sensing):
        by_variable.setdefault(s.variable, []).append(i)
    out = {}
    for name, index in by_variable.items():
        tables = [problem.sensing[i].likelihood for i in index]
        if all(t.shape == tables[0].shape for t in tables):
            stacked = np.stack(tables)
        else:
            stacked = np.zeros((len(tables), max(t.shape[0] for t in tables), tables[0].shape[1]))
            for k, t in enumerate(tables):
                stacked[k, : t.shape[0]] = t
        out[name] = (np.array(index), stacked)
    return out


def valuation(problem: SensingProblem, semantics: Semantics = DEFAULT_SEMANTICS,
              batches: Batches | None = None) -> Valuation:
    """EVSI of every sensory action, vectorised per variable (the planner's hot path).

    ``batches`` are the problem's tables already stacked (:func:`stack_batches`).

    Examples
    --------
    >>> from sensorplan.influence import examples
    >>> v = valuation(examples.godfather_problem(cost_perfect=2.0))
    >>> v.names, v.evsi.round(6).tolist(), v.ratio.round(6).tolist()
    (('perfect', 'loose'), [39.2, 27.16], [19.6, 27.16])
    """
    check_semantics(semantics)
    m = len(problem.sensing)
    evsi, informed, baseline = np.zeros(m), np.zeros(m), np.zeros(m)
    cost = np.array([problem.action_cost(s) for s in problem.sensing])
    for name, (index, stacked) in (stack_batches(problem) if batches is None else batches).items():
        var = problem.variable(name)
        utility = problem.utilities[name]
        other = other_values(problem, {name}) if semantics == "joint" else None
        gains = values.evsi_batch(var.prior, stacked, utility, other)
        base = values.expected_utilities(var.prior, utility)
        best = float(np.max(base if other is None else base + other))
        evsi[index] = gains
        baseline[index] = best
        informed[index] = best + gains
    return Valuation(tuple(s.name for s in problem.sensing), evsi, informed, baseline, cost)


def assess_all(problem: SensingProblem, semantics: Semantics = DEFAULT_SEMANTICS) -> list[Assessment]:
    """Every sensory action of ``problem`` as an :class:`Assessment`."""
    v = valuation(problem, semantics)
    return [Assessment(n, semantics, float(i), float(b), float(g), float(c))
            for n, i, b, g, c in zip(v.names, v.eu_informed, v.eu_baseline, v.evsi, v.cost)]


def evpi(
    problem: SensingProblem, variables: Sequence[str] | None = None, semantics: Semantics = DEFAULT_SEMANTICS
) -> float:
    """The expected value of perfect information on ``variables`` (default: all).

    ``joint``: the exact value, knowing all of them before acting.  ``paper``: the
    sum over the variables of each one's value in its own sub-problem (its own
    utilities only), the bound that the ``paper`` EVSI of any single report on it
    stays under.  The two agree for one variable.  (For a general influence
    diagram, see :func:`sensorplan.influence.information.diagram_evpi`.)

    Examples
    --------
    Knowing the Godfather's mood is worth 39.2 (sec. 2.6):

    >>> from sensorplan.influence import examples
    >>> round(evpi(examples.godfather_problem()), 6)
    39.2
    """
    check_semantics(semantics)
    chosen = [problem.variable(n) for n in (variables if variables is not None else
                                              [v.name for v in problem.variables])]
    if semantics == "paper":
        return float(sum(values.evpi(v.prior, problem.utilities[v.name]) for v in chosen))
    names = {v.name for v in chosen}
    check_size("the joint EVPI", [v.name for v in chosen],
               len(problem.actions) * math.prod(len(v.states) for v in chosen))
    base = sum(
        (values.expected_utilities(v.prior, problem.utilities[v.name])
         for v in problem.variables if v.name not in names),
        start=np.zeros(len(problem.actions)),
    )
    # value[a, z_1, ..., z_k] = base[a] + sum_i U_i(a, z_i); weight = prod_i P(z_i)
    value = base.reshape((-1,) + (1,) * len(chosen))
    weight = np.ones(())
    for i, v in enumerate(chosen):
        shape = [1] * len(chosen)
        shape[i] = len(v.states)
        value = value + problem.utilities[v.name].reshape((len(problem.actions), *shape))
        weight = weight * v.prior.reshape(shape)
    informed = float(np.sum(weight * value.max(axis=0)))
    return informed - uninformed(problem)[1]


def together_evsi(problem: SensingProblem, actions: Sequence[str | SensoryAction]) -> float:
    """The EVSI of several sensory actions observed together, exact, in ``joint`` semantics.

    The reports are conditionally independent given the world state, as the paper
    assumes (sec. 3.3): P(x_1, ..., x_k | z) = prod_i P_i(x_i | z).  The action taken
    after all of them serves every variable:

        EVSI = sum_x max_a sum_z P(z) P(x | z) U(a, z) - EU(A_0)

    over the joint states of the variables the reports speak of (the others enter
    through their expected utility).  With one action this is :func:`assess`'s
    ``joint`` EVSI; with several it is at most the sum of theirs when they are
    redundant, and may exceed it when they are complementary.

    Examples
    --------
    Mr Perfect tells all; Mr Loose adds nothing to him (sec. 2.6):

    >>> from sensorplan.influence import examples
    >>> p = examples.godfather_problem()
    >>> round(together_evsi(p, ["perfect", "loose"]), 6), round(together_evsi(p, ["loose"]), 6)
    (39.2, 27.16)
    """
    chosen = [a if isinstance(a, SensoryAction) else problem.sensory_action(a) for a in actions]
    names = [s.name for s in chosen]
    if len(set(names)) != len(names):
        raise ValueError(f"a sensory action is listed twice in {names}")
    if not chosen:
        return 0.0
    variables = list(dict.fromkeys(s.variable for s in chosen))
    q = [len(problem.variable(v).states) for v in variables]
    n = [len(s.reports) for s in chosen]
    check_size("the EVSI of requests together", [*variables, *names], math.prod(n) * math.prod(q))
    check_size("the EVSI of requests together", ["actuator actions", *variables], len(problem.actions) * math.prod(q))
    z_axes = list(range(len(variables)))
    x_axes = list(range(len(variables), len(variables) + len(chosen)))
    operands: list = []
    for v, axis in zip(variables, z_axes):
        operands += [problem.variable(v).prior, [axis]]
    for s, axis in zip(chosen, x_axes):
        operands += [s.likelihood, [axis, z_axes[variables.index(s.variable)]]]
    joint = np.einsum(*operands, x_axes + z_axes)  # P(x_1..x_k, z_V)
    joint = joint.reshape(math.prod(n), math.prod(q))
    utility = np.zeros((len(problem.actions), *q))
    for v, axis in zip(variables, z_axes):
        shape = [len(problem.actions)] + [1] * len(variables)
        shape[1 + axis] = q[axis]
        utility = utility + problem.utilities[v].reshape(shape)
    other = other_values(problem, set(variables))
    scores = joint @ utility.reshape(len(problem.actions), -1).T + joint.sum(axis=1)[:, None] * other[None, :]
    gain = float(scores.max(axis=1).sum()) - uninformed(problem)[1]
    scale = sum(float(np.max(np.abs(problem.utilities[v]), initial=0.0)) for v in problem.utilities)
    # Round-off of the utilities' scale is no value (as in values.evsi_batch).
    return 0.0 if values.is_round_off(gain, scale) else gain


def to_influence_diagram(problem: SensingProblem, observe: Sequence[str] = ()) -> InfluenceDiagram:
    """The exact influence diagram of ``problem`` (the ``joint`` semantics).

    Chance variables: the state variables with their priors and one report
    variable per sensory action (named after it, parent: its state variable).  One
    decision, :data:`ACTUATOR`, observing the reports of the sensory actions named
    in ``observe``.  One utility table per state variable.
    """
    from .diagram import Decision, InfluenceDiagram, UtilityTable
    from .network import ChanceVariable

    chance = [ChanceVariable(v.name, v.states, (), v.prior) for v in problem.variables]
    chance += [ChanceVariable(s.name, s.reports, (s.variable,), s.likelihood) for s in problem.sensing]
    decision = Decision(ACTUATOR, problem.actions, tuple(observe))
    utilities = [
        UtilityTable(f"U_{v.name}", (ACTUATOR, v.name), problem.utilities[v.name])
        for v in problem.variables
    ]
    return InfluenceDiagram(chance, [decision], utilities)
