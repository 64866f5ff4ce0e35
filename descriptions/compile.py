"""Compiling a task, its module models, requests and the current state into the engine.

The state holds the variables the expressions read (``uncertainty`` in metres,
``beta`` in degrees, ...) and the current beliefs P(z) in world states.  Priors come
from the state where it has them, else from the task's ``priors`` block; utilities,
probabilities, costs and Delta are evaluated with that state; each request becomes a
:class:`~sensorplan.influence.SensoryAction` with each of its sensors' costs C_h(t_h),
which the task's cost rule combines (eq. 4.4, sec. 4.4.5).  Probabilities computed by functions are checked here, at
evaluation, and any problem is reported at the expression's place.
"""

from __future__ import annotations

import itertools
import math
from collections import OrderedDict
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from types import MappingProxyType

import numpy as np

from sensorplan.influence.chance import ChanceVariable
from sensorplan.influence.engines import Engine, beliefs
from sensorplan.influence.limits import TooLarge
from sensorplan.influence.sensing import Finding, SensingProblem, SensoryAction
from sensorplan.influence.values import combined_cost, normalised
from sensorplan.influence.choices import SEMANTICS

from .errors import DescriptionError, Given, listing, shown
from .expressions import RESERVED, evaluate_group
from .loader import Descriptions
from .model import Location, ModuleModel, Request, Task
from .suggestions import nearest
from .validate import SUM_TOLERANCE
from .variables import Grouping, Variable


@dataclass(frozen=True)
class State:
    """What the world tells the planner: state variables, beliefs P(z), and reports taken in.

    ``beliefs`` are beliefs given for root variables (``door_open=0.7``);
    ``findings`` are the reports taken in since, kept as evidence.
    """

    variables: Mapping[str, float] = field(default_factory=dict)
    beliefs: Mapping[str, float] = field(default_factory=dict)
    findings: tuple[Finding, ...] = ()

    def __post_init__(self) -> None:
        object.__setattr__(self, "variables", MappingProxyType(dict(self.variables)))
        object.__setattr__(self, "beliefs", MappingProxyType(dict(self.beliefs)))


#: The physical range of the state variables the paper defines (sec. 7: the robot's
#: positional uncertainty, in metres).  Every other state variable must be finite.
STATE_RANGES: Mapping[str, tuple[float, float, str]] = MappingProxyType({
    "uncertainty": (0.0, 100.0, "metres"),
    "heading_uncertainty": (0.0, 180.0, "degrees"),
})


def check_state_value(name: str, value: float) -> float:
    """``value`` if it is a finite number in ``name``'s range (:data:`STATE_RANGES`), else ValueError.

    The one check of a state variable's value, for every command and both worlds.

    >>> check_state_value("uncertainty", 0.18)
    0.18
    >>> try:
    ...     check_state_value("uncertainty", -1)
    ... except ValueError as exc:
    ...     print(exc)
    uncertainty = -1 is out of range; expected 0 to 100 metres
    """
    if not isinstance(value, (int, float)) or isinstance(value, bool) or not math.isfinite(value):
        raise ValueError(f"{name} = {value!r} is not a finite number")
    low, high, unit = STATE_RANGES.get(name, (-math.inf, math.inf, ""))
    if not low <= value <= high:
        raise ValueError(f"{name} = {value:g} is out of range; expected {low:g} to {high:g} {unit}".rstrip())
    return float(value)


def split_state(values: Mapping[str, float], descriptions: Descriptions, task: Task) -> State:
    """``KEY=VALUE`` pairs as a :class:`State`: world-state names are beliefs, state variables the rest.

    A key must be a world state of the task or a state variable its expressions
    read; anything else is refused with the nearest known name.
    """
    states = set(task.state_names())
    variables = descriptions.state_variables(task)
    values = {_known_state(descriptions, task, key) if "=" in key else key: value for key, value in values.items()}
    for key, value in values.items():
        if key in RESERVED:
            raise DescriptionError.at(Given.STATE, f"'{key}' is a function or constant of the expression "
                                                 "language and cannot be a state variable")
        if key in states:
            if not (isinstance(value, (int, float)) and 0.0 <= value <= 1.0):
                raise DescriptionError.at(Given.STATE, f"{key}={value:g} is not a probability; expected a value "
                                                     "in [0, 1]")
        elif key in variables:
            try:
                check_state_value(key, value)
            except ValueError as exc:
                raise DescriptionError.at(Given.STATE, str(exc)) from None
        else:
            known = sorted(variables) + sorted(states)
            close = nearest(key, known)
            hint = f"; did you mean {close}?" if close else ""
            raise DescriptionError.at(Given.STATE, f"unknown state {shown(key)}{hint} (task '{task.name}' reads the "
                                                 f"state variables {listing(sorted(variables)) or 'none'} and has "
                                                 f"the world states {listing(sorted(states))})")
    return State({k: v for k, v in values.items() if k not in states},
                 {k: v for k, v in values.items() if k in states})


def _known_state(descriptions: Descriptions, task: Task, written: str) -> str:
    """A state written ``VAR=STATE`` as the task knows it (its own name, or ``VAR=STATE`` when shared)."""
    from .evidence import UnknownState, state_of

    variable, _, state = written.partition("=")
    try:
        v, k = state_of(descriptions.variables(task), task.name, variable.strip(), state.strip())
    except UnknownState as exc:
        raise DescriptionError.at(Given.STATE, f"{shown(written)}: {exc}") from None
    return v.states[k]


@dataclass(frozen=True)
class Compiled:
    """A compiled task: the sensing problem and, for each sensory action, its request.

    ``priors`` are the current beliefs in each world state: the posterior marginals
    given the findings.
    """

    problem: SensingProblem
    requests: Mapping[str, Request]
    grouping: Grouping
    priors: Mapping[str, float]
    #: The sensory actions' tables as the compiler stacked them, per variable, for an
    #: engine that values them together (None: the problem does not allow it).
    batches: Mapping[str, tuple[np.ndarray, np.ndarray]] | None = None


def _priors(task: Task, variables: Sequence[Variable], state: State) -> dict[str, float]:
    out: dict[str, float] = {}
    for var in variables:
        given = {z: state.beliefs[z] for z in var.states if z in state.beliefs}
        for z, p in given.items():
            if not 0.0 <= p <= 1.0:
                raise DescriptionError.at(Given.STATE, f"{z}={p:g} is not a probability; expected a value in [0, 1]")
        if len(given) == len(var.states) - 1 and len(var.states) > 1:
            rest = next(z for z in var.states if z not in given)
            given[rest] = 1.0 - sum(given.values())
        if given and len(given) < len(var.states):
            missing = [z for z in var.states if z not in given]
            raise DescriptionError.at(Given.STATE, f"beliefs for variable '{var.name}' are incomplete; "
                                                 f"also give {', '.join(f'{z}=P' for z in missing)}")
        if not given:
            if not all(z in task.priors for z in var.states):
                raise DescriptionError.at(task.where, (
                    f"task '{task.name}': no prior for variable '{var.name}' ({', '.join(var.states)}); "
                    f"add a priors block or give {{state}} {var.states[0]}=P"))
            given = {z: task.priors[z].evaluate(state.variables) for z in var.states}
            where: Location | Given = task.priors[var.states[0]].where
        else:
            where = Given.STATE
        total = sum(given.values())
        if any(p < -SUM_TOLERANCE for p in given.values()) or abs(total - 1.0) > SUM_TOLERANCE:
            raise DescriptionError.at(where, f"priors of variable '{var.name}' sum to {total:g} "
                                             f"({', '.join(f'{z}={p:g}' for z, p in given.items())}); expected 1")
        clipped = [min(max(p, 0.0), 1.0) for p in given.values()]
        out.update(zip(given, clipped if sum(clipped) == 1.0 else normalised(np.array(clipped)).tolist()))
    return out


def take_report(descriptions: Descriptions, task_name: str, state: State, model_name: str, report: str) -> State:
    """``state`` with the report ``report`` of ``model_name`` taken in as a finding.

    The model's table is evaluated in ``state``, with the beliefs before the
    report.  An unknown model or report is refused with the nearest name.

    Examples
    --------
    >>> from sensorplan.descriptions.loader import load_library
    >>> d = load_library("night_door")
    >>> after = take_report(d, "night_door", State(), "clock_watch", "night_seen")
    >>> round(compile_task(d, "night_door", after).priors["door_open"], 4)
    0.249
    """
    task = descriptions.task(task_name)
    names = [m.name for m in descriptions.models_for(task)]
    if model_name not in names:
        close = nearest(model_name, names)
        raise DescriptionError.at(Given.REPORT, f"{shown(model_name)} is not a model of task '{task_name}'"
                                                + (f"; did you mean {close}?" if close else
                                                   f" (models: {listing(names)})"))
    reports = descriptions.models[model_name].report_names()
    if report not in reports:
        close = nearest(report, reports)
        raise DescriptionError.at(Given.REPORT, f"{model_name}: {shown(report)} is not one of its reports"
                                                + (f"; did you mean {close}?" if close else
                                                   f" ({listing(reports)})"))
    action = model_action(descriptions, compile_task(descriptions, task_name, state), model_name, state)
    after = State(state.variables, state.beliefs, (*state.findings, action.finding(report)))
    compile_task(descriptions, task_name, after)  # refuses a report impossible after the others
    return after


def with_evidence(descriptions: Descriptions, task_name: str, state: State,
                  evidence: Sequence[tuple[Given, Finding]], engine: "str | Engine" = "auto") -> State:
    """``state`` with the caller's evidence taken in after its findings, each as it was given (hard,
    :data:`Given.EVIDENCE`, or virtual, :data:`Given.LIKELIHOOD`).  Evidence of probability 0 given what
    comes before it is refused, naming the first such item and P(e) = 0.

    Examples
    --------
    >>> from sensorplan.descriptions.loader import load_library
    >>> from sensorplan.descriptions.evidence import hard_evidence
    >>> d = load_library("night_door")
    >>> seen = hard_evidence(d.variables(d.task("night_door")), "night_door", "time", "is_night")
    >>> after = with_evidence(d, "night_door", State(), [(Given.EVIDENCE, seen)])
    >>> round(compile_task(d, "night_door", after).priors["door_open"], 4)
    0.2
    """
    if not evidence:
        return state
    evidence_probability(descriptions, task_name, state, evidence, engine)
    return State(state.variables, state.beliefs, (*state.findings, *(f for _, f in evidence)))


def evidence_probability(descriptions: Descriptions, task_name: str, state: State,
                         evidence: Sequence[tuple[Given, Finding]], engine: "str | Engine" = "auto") -> float:
    """P(e) of the caller's evidence given ``state`` (its findings taken in first), by the chain rule through
    ``engine``; evidence that is impossible is refused as :func:`with_evidence` says."""
    from sensorplan.influence.engines import finding_probabilities

    problem = compile_task(descriptions, task_name, state, (), engine).problem
    chain = finding_probabilities(problem.with_findings(*(f for _, f in evidence)), engine)[len(state.findings):]
    for (given, finding), p in zip(evidence, chain):
        if p <= 0.0:
            raise DescriptionError.at(given, f"{finding.name} is impossible given the task's network and what "
                                             "comes before it: P(e) = 0")
    return float(chain.prod())


def _likelihood_flat(model: ModuleModel, columns: Sequence[tuple[str, ...]], state: State,
                     env: Mapping[str, object],
                     evaluate: Callable[[Mapping[str, object]], list[float]] | None = None) -> list[float]:
    """P(x | z) of ``model`` in ``env``, row by row (reports) over ``columns``; checked and normalised.

    A column is one state of each variable the model testifies about (``(z,)`` for
    one variable).  Plain Python: the tables are small and many.  ``evaluate`` is
    the model's grouped evaluator, when the caller has one.
    """
    reports = model.report_names()
    q = len(columns)
    flat = evaluate(env) if evaluate is not None else [model.probs[(x, *c)].evaluate_in(env)
                                                       for x in reports for c in columns]
    if min(flat) < -SUM_TOLERANCE or max(flat) > 1.0 + SUM_TOLERANCE:
        k = next(k for k, v in enumerate(flat) if not -SUM_TOLERANCE <= v <= 1.0 + SUM_TOLERANCE)
        expr = model.probs[(reports[k // q], *columns[k % q])]
        raise DescriptionError.at(expr.where, f"P( {reports[k // q]} | {' , '.join(columns[k % q])} ) = {flat[k]:g}"
                                              f"{_at(expr, state)} is not a probability; expected a value in [0, 1]")
    totals = [sum(flat[l::q]) for l in range(q)]
    for l in range(q):
        if abs(totals[l] - 1.0) > SUM_TOLERANCE:
            expr = model.probs[(reports[0], *columns[l])]
            raise DescriptionError.at(expr.where, f"mmodel '{model.name}': P( . | {' , '.join(columns[l])} ) sums "
                                                  f"to {totals[l]:g}{_at(expr, state)}; expected 1")
    if any(t != 1.0 for t in totals) or min(flat) < 0.0 or max(flat) > 1.0:
        flat = [min(max(v, 0.0), 1.0) for v in flat]
        totals = [sum(flat[l::q]) for l in range(q)]
        flat = [v / totals[k % q] for k, v in enumerate(flat)]
    return flat


def _columns(variables: Sequence[Variable]) -> list[tuple[str, ...]]:
    """The columns of a table over ``variables``: every combination of their states, the last fastest."""
    return list(itertools.product(*(v.states for v in variables)))


def _likelihood(model: ModuleModel, variables: Sequence[Variable], state: State,
                env: Mapping[str, object]) -> np.ndarray:
    """:func:`_likelihood_flat` as an array: axis 0 the reports, then one axis per variable."""
    flat = _likelihood_flat(model, _columns(variables), state, env)
    return np.array(flat).reshape(len(model.reports), *(len(v.states) for v in variables))


def _conditional_table(task: Task, variable: Variable, parents: Sequence[Variable], state: State) -> np.ndarray:
    """P(z | parents) of a variable with conditional priors, evaluated, checked and normalised.

    Axis 0 is the variable, then one axis per parent (pgmpy's layout).
    """
    combos = _columns(parents)
    table = np.zeros((len(variable.states), len(combos)))
    for c, combo in enumerate(combos):
        for k, z in enumerate(variable.states):
            expr = task.conditional_priors[(z, *combo)]
            p = expr.evaluate(state.variables)
            if not -SUM_TOLERANCE <= p <= 1.0 + SUM_TOLERANCE:
                raise DescriptionError.at(expr.where, f"P( {z} | {' , '.join(combo)} ) = {p:g}{_at(expr, state)} is "
                                                      "not a probability; expected a value in [0, 1]")
            table[k, c] = min(max(p, 0.0), 1.0)
        total = float(table[:, c].sum())
        if abs(total - 1.0) > SUM_TOLERANCE:
            expr = task.conditional_priors[(variable.states[0], *combo)]
            raise DescriptionError.at(expr.where, f"task '{task.name}': P( {variable.name} | {' , '.join(combo)} ) "
                                                  f"sums to {total:g}{_at(expr, state)}; expected 1")
        table[:, c] /= total
    return table.reshape(len(variable.states), *(len(p.states) for p in parents))


def _at(expr, state: State) -> str:
    shown = sorted(n for n in expr.names if n in state.variables)
    return f" at {', '.join(f'{n}={state.variables[n]:g}' for n in shown)}" if shown else ""


def check_request(descriptions: Descriptions, task: Task, request: Request) -> ModuleModel:
    """The model of a request, after checking that the task may use it and the sensors exist."""
    if request.model not in descriptions.models:
        known = ", ".join(m.name for m in descriptions.models_for(task)) or "none"
        raise DescriptionError.at(Given.REQUEST, f"{request.label()}: no mmodel named '{request.model}' "
                                               f"(models of task '{task.name}': {known})")
    model = descriptions.models[request.model]
    if model.module(task.module_set()) is None:
        raise DescriptionError.at(Given.REQUEST, f"{request.label()}: mmodel '{model.name}' is not a model of "
                                               f"any module of task '{task.name}' ({', '.join(task.module_names())})")
    if not request.times:
        raise DescriptionError.at(Given.REQUEST, f"{request.label()}: name at least one sensor")
    for sensor, seconds in request.times.items():
        if sensor not in descriptions.sensors:
            raise DescriptionError.at(Given.REQUEST, f"{request.label()}: no sensor named '{sensor}' "
                                                   f"(sensors: {', '.join(descriptions.sensors) or 'none given'})")
        if not seconds > 0:
            raise DescriptionError.at(Given.REQUEST, f"{request.label()}: {sensor}={seconds:g}; "
                                                   "the time asked for must be > 0 seconds")
    return model


def request_cost(descriptions: Descriptions, request: Request, state: State) -> tuple[float, ...]:
    """C_h(t_h) for each sensor h of the request (eq. 4.4 sums them)."""
    costs = []
    for sensor_name, seconds in request.times.items():
        sensor = descriptions.sensors[sensor_name]
        cost = sensor.cost.evaluate_in({**state.variables, "stime": seconds})
        if cost < 0:
            raise DescriptionError.at(sensor.cost.where, f"sensor '{sensor_name}': cost {cost:g} at "
                                                         f"stime={seconds:g}; costs must be >= 0")
        costs.append(cost)
    return tuple(costs)


@dataclass(frozen=True)
class _ModelPlan:
    """What a model's table needs, prepared once: its expressions' reads, reports and columns."""

    model: ModuleModel
    #: The state variables its expressions read (``prob`` aside).
    reads: tuple[str, ...]
    #: Whether it reads beliefs through ``prob(z)``.
    uses_prob: bool
    reports: tuple[str, ...]
    columns: tuple[tuple[str, ...], ...]
    #: The variables it testifies about, in its table's axis order, and their names.
    variables: tuple[Variable, ...]
    names: tuple[str, ...]


@dataclass(frozen=True)
class _Group:
    """Models of one request set whose tables are evaluated together: they read the same state variables.

    ``models`` index the set's requests; their entries lie at ``start:stop`` of the
    set's flat vector, ``columns`` numbering each entry's column across the group.
    """

    key: int
    models: tuple[int, ...]
    reads: tuple[str, ...]
    uses_prob: bool
    evaluate: Callable[[Mapping[str, object]], list[float]]
    start: int
    stop: int
    columns: np.ndarray
    n_columns: int


@dataclass(frozen=True)
class _Layout:
    """A set of requests, prepared once: their models, groups, where each table lies, and how they stack."""

    requests: tuple[Request, ...]
    labels: tuple[str, ...]
    plans: tuple[_ModelPlan, ...]
    groups: tuple[_Group, ...]
    #: Each request's table as ``flat[offsets[i]:offsets[i] + sizes[i]]``.
    offsets: tuple[int, ...]
    size: int
    #: Per variable: the requests about it and where their tables lie in ``flat``, when every model speaks of
    #: one variable and each variable's models have one shape; else None.
    stacks: tuple[tuple[str, np.ndarray, np.ndarray, tuple[int, int, int]], ...] | None
    #: The state variables the requests' costs read.
    cost_reads: tuple[str, ...]


class BoundedCache:
    """A least-recently-used map of at most ``limit`` entries: the compiler's one kind of cache.

    >>> cache = BoundedCache(2)
    >>> cache.put("a", 1); cache.put("b", 2); cache.get("a"); cache.put("c", 3)
    1
    >>> cache.get("b") is None, len(cache)
    (True, 2)
    """

    def __init__(self, limit: int) -> None:
        self.limit = limit
        self._entries: OrderedDict = OrderedDict()

    def get(self, key):
        found = self._entries.get(key)
        if found is not None:
            self._entries.move_to_end(key)
        return found

    def put(self, key, value) -> None:
        self._entries[key] = value
        self._entries.move_to_end(key)
        if len(self._entries) > self.limit:
            self._entries.popitem(last=False)

    def __len__(self) -> int:
        return len(self._entries)

    def keys(self) -> list:
        """The keys, least recently used first."""
        return list(self._entries)


class TaskCompiler:
    """:func:`compile_task` for one task, with what does not change between cycles done once.

    The grouping of states into variables, each model's table of expressions in its
    variables' order, and the utilities' are prepared here; each cycle only
    evaluates.  For a set of requests, the tables of the models that read the same
    state variables are evaluated together, as one ``eval``, and checked in one
    numpy pass; they are evaluated again only when a state variable they read (or,
    through ``prob``, a belief) has changed: the planning cycle re-evaluates what the
    state change touches and reuses the rest, from bounded least-recently-used
    caches this object owns.  ``engine`` computes the beliefs
    after the findings (:mod:`sensorplan.influence.engines`); ``semantics``, when
    given, overrides the task's.
    """

    #: Tables and cost lists kept, least recently used dropped first.
    CACHE_LIMIT = 8192
    #: Request sets kept prepared: a planner's rounds see a few.
    LAYOUT_LIMIT = 64

    def __init__(self, descriptions: Descriptions, task_name: str, engine: "str | Engine" = "auto",
                 semantics: str | None = None, keep: int = 0) -> None:
        self.d = descriptions
        self.task = descriptions.task(task_name)
        self.grouping = descriptions.variables(self.task)
        if self.grouping.problems:
            raise DescriptionError(self.grouping.problems)
        if semantics is not None and semantics not in SEMANTICS:
            raise DescriptionError.at(Given.SEMANTICS, f"{shown(semantics)} is not a semantics; expected "
                                                     f"{' or '.join(SEMANTICS)}")
        self.engine = engine
        self.semantics = self.task.semantics if semantics is None else semantics
        self.actions = self.task.action_names()
        self.utility_exprs = {v.name: [[self.task.utilities.get((a, z)) for z in v.states] for a in self.actions]
                              for v in self.grouping.variables}
        self.joint = _joint_variables(self.task, self.grouping, {m.name for m in descriptions.models_for(self.task)})
        self.utility_exprs.update({w.name: [[self.task.joint_utilities[(a, *combo)] for combo in combos]
                                            for a in self.actions] for w, combos in self.joint})
        self._plans: dict[str, _ModelPlan] = {}
        self._layouts = BoundedCache(self.LAYOUT_LIMIT)
        self._group_keys: list[tuple[str, ...]] = []
        self._tables = BoundedCache(self.CACHE_LIMIT)
        self._costs_cache = BoundedCache(self.CACHE_LIMIT)
        self._worlds = BoundedCache(self.LAYOUT_LIMIT)
        #: Compiled problems kept whole, at most ``keep`` (0: none).  Runs that revisit the same few
        #: states (a study's episodes) gain; a planner whose state never repeats would only fill memory,
        #: a problem of many requests being large.
        self.keep = keep
        self._compiled = BoundedCache(max(keep, 1))
        exprs = [*self.task.priors.values(), *self.task.conditional_priors.values()]
        self._prior_reads = tuple(sorted(frozenset().union(*(e.names for e in exprs))))
        #: The state variables each world state's prior reads (its variable's plain or conditional priors).
        self.prior_reads: Mapping[str, frozenset[str]] = MappingProxyType(self._reads_of_priors())
        #: The purposive module of each of the task's models (sec. 4.4.3), None for a model of no module.
        self.module_of: Mapping[str, str | None] = MappingProxyType(
            {m.name: m.module(self.task.module_set()) for m in descriptions.models_for(self.task)})

    def fits(self, descriptions: Descriptions, task_name: str) -> bool:
        """Whether this compiler is of ``task_name`` in ``descriptions``: a world may share it only then."""
        return self.d is descriptions and self.task.name == task_name

    def fits_run(self, descriptions: Descriptions, task_name: str, engine: "str | Engine",
                 semantics: str | None) -> bool:
        """Whether a run of ``task_name`` valued by ``engine`` in ``semantics`` (None: the task's) may share it."""
        wanted = self.task.semantics if semantics is None else semantics
        return self.fits(descriptions, task_name) and self.engine == engine and self.semantics == wanted

    def _reads_of_priors(self) -> dict[str, frozenset[str]]:
        out = {}
        for variable in self.grouping.variables:
            exprs = [self.task.priors[z] for z in variable.states if z in self.task.priors]
            exprs += [e for key, e in self.task.conditional_priors.items() if key[0] in variable.states]
            names = frozenset().union(*(e.names for e in exprs))
            for z in variable.states:
                out[z] = names
        return out

    def plan(self, name: str) -> _ModelPlan:
        """Model ``name``'s table, prepared."""
        found = self._plans.get(name)
        if found is None:
            model = self.d.models[name]
            variables = tuple(self.grouping.testifies[name])
            names = frozenset().union(*(e.names for e in model.probs.values()))
            found = self._plans[name] = _ModelPlan(model, tuple(sorted(names - {"prob"})), "prob" in names,
                                                   model.report_names(), tuple(_columns(variables)), variables,
                                                   tuple(v.name for v in variables))
        return found

    def _utilities(self, env: Mapping[str, object]) -> dict[str, np.ndarray]:
        """U_v(a, z) of every variable in ``env`` (read-only); zeros for a variable outside the task's aim."""
        out = {}
        for name, rows in self.utility_exprs.items():
            table = np.array([[e.evaluate_in(env) if e is not None else 0.0 for e in row] for row in rows])
            table.flags.writeable = False
            out[name] = table
        return out

    def _delta(self, env: Mapping[str, object]) -> float:
        delta = self.task.delta.evaluate_in(env)
        if delta <= 0:
            raise DescriptionError.at(self.task.delta.where,
                                      f"task '{self.task.name}': delta = {delta:g}; Delta must be > 0 (eq. 4.3)")
        return delta

    def layout(self, requests: Sequence[Request]) -> _Layout:
        """The layout of a set of requests, made and checked once; a request given twice is refused."""
        key = tuple(r.text for r in requests)
        found = self._layouts.get(key)
        if found is not None:
            return found
        seen: set[Request] = set()
        for request in requests:
            if request in seen:
                raise DescriptionError.at(Given.REQUEST, f"{request.label()} is requested twice")
            seen.add(request)
            check_request(self.d, self.task, request)
        plans = tuple(self.plan(r.model) for r in requests)
        sizes = [len(p.reports) * len(p.columns) for p in plans]
        by_group: dict[tuple, list[int]] = {}
        for i, p in enumerate(plans):
            namespace = id(next(iter(p.model.probs.values())).compiled[1]) if p.model.probs else 0
            by_group.setdefault((p.reads, p.uses_prob, namespace), []).append(i)
        offsets = [0] * len(plans)
        groups = []
        at = 0
        for (reads, uses_prob, _), members in by_group.items():
            start = at
            columns: list[np.ndarray] = []
            base = 0
            for i in members:
                offsets[i] = at
                q = len(plans[i].columns)
                columns.append(base + np.tile(np.arange(q), len(plans[i].reports)))
                base += q
                at += sizes[i]
            exprs = [plans[i].model.probs[(x, *c)] for i in members for x in plans[i].reports
                     for c in plans[i].columns]
            groups.append(_Group(len(self._group_keys), tuple(members), reads, uses_prob, evaluate_group(exprs),
                                 start, at, np.concatenate(columns) if columns else np.zeros(0, int), base))
            self._group_keys.append(key)
        stacks = None
        if all(len(p.variables) == 1 for p in plans):
            by_variable: dict[str, list[int]] = {}
            for i, p in enumerate(plans):
                by_variable.setdefault(p.variables[0].name, []).append(i)
            shapes = {name: {(len(plans[i].reports), len(plans[i].columns)) for i in index}
                      for name, index in by_variable.items()}
            if all(len(v) == 1 for v in shapes.values()):
                stacks = tuple((name, np.array(index), np.concatenate([np.arange(offsets[i], offsets[i] + sizes[i])
                                                                       for i in index]),
                                (len(index), *next(iter(shapes[name]))))
                               for name, index in by_variable.items())
        cost_reads = frozenset().union(*(self.d.sensors[s].cost.names for r in requests for s in r.times))
        found = _Layout(tuple(requests), key, plans, tuple(groups), tuple(offsets), at, stacks,
                        tuple(sorted(cost_reads - {"stime"})))
        self._layouts.put(key, found)
        return found

    def _group_values(self, layout: _Layout, group: _Group, state: State, env: Mapping[str, object],
                      priors_key: tuple) -> np.ndarray:
        """A group's tables in this state, checked and normalised, evaluated again only when what they read
        has changed."""
        key = (group.key, layout.labels, tuple(env.get(n) for n in group.reads),
               priors_key if group.uses_prob else None)
        found = self._tables.get(key)
        if found is not None:
            return found
        flat = np.array(group.evaluate(env), dtype=float)
        totals = np.bincount(group.columns, weights=flat, minlength=group.n_columns)
        if (flat.size and (flat.min() < -SUM_TOLERANCE or flat.max() > 1.0 + SUM_TOLERANCE)) \
                or np.any(np.abs(totals - 1.0) > SUM_TOLERANCE):
            for i in group.models:  # the model at fault reports at its own place
                plan = layout.plans[i]
                _likelihood_flat(plan.model, plan.columns, state, env)
        flat = np.clip(flat, 0.0, 1.0)
        flat = flat / np.bincount(group.columns, weights=flat, minlength=group.n_columns)[group.columns]
        flat.flags.writeable = False
        self._tables.put(key, flat)
        return flat

    def _costs(self, layout: _Layout, state: State) -> tuple[list[tuple[float, ...]], np.ndarray]:
        """C_h(t_h) of every request of the layout, and their C(A_i) by the task's cost rule (read-only),
        evaluated again only when a variable a cost reads changed."""
        key = (layout.labels, tuple(state.variables.get(n) for n in layout.cost_reads))
        found = self._costs_cache.get(key)
        if found is None:
            each = [request_cost(self.d, r, state) for r in layout.requests]
            for r, costs in zip(layout.requests, each):
                if not sum(costs) > 0:
                    raise DescriptionError.at(Given.REQUEST, f"{r.label()}: costs nothing; the ratio of eq. 4.4 "
                                                           "needs a positive cost")
            combined = np.array([combined_cost(c, self.task.cost_rule) for c in each])
            combined.flags.writeable = False
            found = (each, combined)
            self._costs_cache.put(key, found)
        return found

    def _sensing(self, layout: _Layout, state: State, env: Mapping[str, object],
                 priors_key: tuple) -> tuple[list[SensoryAction], dict | None, np.ndarray]:
        """The layout's sensory actions in this state, their tables stacked per variable when they stack,
        and their C(A_i)."""
        flat = np.empty(layout.size)
        for group in layout.groups:
            flat[group.start:group.stop] = self._group_values(layout, group, state, env, priors_key)
        flat.flags.writeable = False
        costs, combined = self._costs(layout, state)
        batches = None
        tables: list[np.ndarray] = []
        if layout.stacks is not None:
            batches = {}
            views: dict[int, np.ndarray] = {}
            for name, index, where, shape in layout.stacks:
                stacked = flat[where].reshape(shape)
                stacked.flags.writeable = False
                batches[name] = (index, stacked)
                for k, i in enumerate(index.tolist()):
                    views[i] = stacked[k]
            tables = [views[i] for i in range(len(layout.plans))]
        else:
            for plan, at in zip(layout.plans, layout.offsets):
                n = len(plan.reports) * len(plan.columns)
                tables.append(flat[at:at + n].reshape(len(plan.reports), *(len(v.states) for v in plan.variables)))
        trusted = SensoryAction.trusted
        sensing = [trusted(label, plan.names, plan.reports, table, c)
                   for label, plan, table, c in zip(layout.labels, layout.plans, tables, costs)]
        return sensing, batches, combined

    def world(self, state: State) -> tuple[ChanceVariable, ...]:
        """The task's variables in ``state``: roots with their priors, the rest with their conditional priors.

        Evaluated again only when a state variable the priors read, or a belief given, has changed.
        """
        key = (tuple(state.variables.get(n) for n in self._prior_reads), tuple(state.beliefs.items()))
        found = self._worlds.get(key)
        if found is None:
            found = self._world(state)
            self._worlds.put(key, found)
        return found

    def _world(self, state: State) -> tuple[ChanceVariable, ...]:
        task, grouping = self.task, self.grouping
        for z in state.beliefs:
            var = grouping.variable_of(z)
            if grouping.parents[var.name]:
                raise DescriptionError.at(Given.STATE, (
                    f"{z}: variable '{var.name}' has the parents {listing(grouping.parents[var.name])} in task "
                    f"'{task.name}''s network, so its belief follows from theirs; give beliefs of root variables "
                    "only"))
        # A network file's variable keeps the file's table, unless beliefs are given for it (a root).
        roots = [v for v in grouping.variables if not grouping.parents[v.name]
                 and (v.name not in task.tables or any(z in state.beliefs for z in v.states))]
        priors = _priors(task, roots, state)
        given = {v.name for v in roots}
        world = []
        for v in grouping.variables:
            if v.name in task.tables and v.name not in given:
                world.append(task.tables[v.name])
                continue
            parents = [grouping.variable(p) for p in grouping.parents[v.name]]
            table = (_conditional_table(task, v, parents, state) if parents
                     else np.array([priors[z] for z in v.states]))
            world.append(ChanceVariable.root(v.name, v.states, table) if not parents
                         else ChanceVariable(v.name, v.states, tuple(p.name for p in parents), table))
        return (*world, *(w for w, _ in self.joint))

    def _beliefs(self, world: tuple[ChanceVariable, ...], state: State) -> dict[str, float]:
        """The belief in every world state after the findings, by the compiler's engine."""
        cards = {v.name: len(v.states) for v in world}
        for f in state.findings:
            if any(n not in cards for n in f.variables) or f.likelihood.shape != tuple(cards[n] for n in f.variables):
                raise DescriptionError.at(Given.REPORT, f"the finding {shown(f.name)} does not fit task "
                                                     f"'{self.task.name}''s variables")
        if not state.findings and all(not v.parents for v in world):
            return {z: float(p) for v in world for z, p in zip(v.states, v.cpt.tolist())}
        bare = SensingProblem.trusted(world, self.actions, {}, (), 1.0, self.task.cost_rule, state.findings,
                                      self.semantics)
        try:
            marginals = beliefs(bare, self.engine)
        except TooLarge:
            raise
        except ValueError as exc:  # the findings are impossible together
            raise DescriptionError.at(Given.REPORT, str(exc)) from None
        return {z: float(p) for v in world for z, p in zip(v.states, marginals[v.name].tolist())}

    def compile(self, state: State, requests: Sequence[Request]) -> Compiled:
        """The sensing problem of ``requests`` in ``state``.  A compiler that keeps compiled problems
        (``keep``) gives the same (shared, read-only) result for the same inputs without compiling
        again, whichever run asks."""
        if not self.keep:
            return self._compile(state, requests)
        key = (tuple(r.text for r in requests), tuple(state.variables.items()), tuple(state.beliefs.items()),
               tuple((f.name, f.variables, f.likelihood.tobytes()) for f in state.findings))
        found = self._compiled.get(key)
        if found is None:
            found = self._compile(state, requests)
            self._compiled.put(key, found)
        return found

    def _compile(self, state: State, requests: Sequence[Request]) -> Compiled:
        task = self.task
        layout = self.layout(requests)
        world = self.world(state)
        priors = self._beliefs(world, state)
        env = _environment(task, state, priors)
        sensing, batches, costs = self._sensing(layout, state, env, tuple(priors.values()))
        problem = SensingProblem.trusted(world, self.actions, self._utilities(env), sensing, self._delta(env),
                                         task.cost_rule, state.findings, self.semantics, costs)
        return Compiled(problem, MappingProxyType(dict(zip(layout.labels, layout.requests))), self.grouping,
                        MappingProxyType(priors), MappingProxyType(batches) if batches is not None else None)


def _joint_variables(task: Task, grouping: Grouping, taken: set[str]) -> tuple[tuple[ChanceVariable,
                                                                                      list[tuple[str, ...]]], ...]:
    """A chance variable for each joint utility of ``task`` (``U( a , z_1 , ..., z_k )``), and its parents'
    state combinations in its states' order.

    The variable is the combination of its parents' states, by a table of zeros and ones, and carries the
    joint utility as its own: U(a, z_1, ..., z_k) is then U_w(a, w) of an ordinary (additive) utility, and
    every engine, tree and plan values it exactly, as the influence diagram with a utility node over the k
    variables would.
    """
    from .validate import joint_groups

    names = {v.name for v in grouping.variables} | taken
    out = []
    for group in joint_groups(task, grouping):
        name = "_".join(v.name for v in group) + "_joint"
        while name in names:
            name += "_"
        names.add(name)
        combos = list(itertools.product(*(v.states for v in group)))
        table = np.zeros((len(combos), *(len(v.states) for v in group)))
        for k, combo in enumerate(itertools.product(*(range(len(v.states)) for v in group))):
            table[(k, *combo)] = 1.0
        variable = ChanceVariable(name, tuple(",".join(c) for c in combos), tuple(v.name for v in group), table)
        out.append((variable, combos))
    return tuple(out)


def _environment(task: Task, state: State, priors: Mapping[str, float]) -> dict[str, object]:
    """What expressions are evaluated among: the state variables, and ``prob(z)``, the belief in z (A.2)."""
    def prob(z: str) -> float:
        if z not in priors:
            raise ValueError(f"prob({z!r}): '{z}' is not a world state of task '{task.name}'")
        return priors[z]

    return {**state.variables, "prob": prob}


def compile_task(
    descriptions: Descriptions,
    task_name: str,
    state: State = State(),
    requests: Sequence[Request] = (),
    engine: "str | Engine" = "auto",
    semantics: str | None = None,
) -> Compiled:
    """The sensing problem of ``task_name`` in ``state`` with ``requests`` as its sensory actions.

    ``engine`` takes the findings in; ``semantics`` overrides the task's.  Compiles from scratch; a caller that compiles the same task again and again
    (the planner, a sweep) keeps a :class:`TaskCompiler` instead.

    Examples
    --------
    >>> from sensorplan.descriptions.loader import load_library
    >>> d = load_library("lottery")
    >>> c = compile_task(d, "lottery", requests=[Request("loose", {"phone": 1.0})])
    >>> [v.name for v in c.problem.variables], c.problem.actions
    (['mood'], ('L1', 'L2'))
    """
    return TaskCompiler(descriptions, task_name, engine, semantics).compile(state, requests)


def model_action(descriptions: Descriptions, compiled: Compiled, model_name: str,
                 state: State = State()) -> SensoryAction:
    """A module model as a sensory action without sensors (its EVSI needs no cost)."""
    model = descriptions.models[model_name]
    variables = compiled.grouping.testifies[model_name]

    def prob(z: str) -> float:
        return compiled.priors[z]

    env = {**state.variables, "prob": prob}
    table = _likelihood(model, variables, state, env)
    return SensoryAction(model.name, tuple(v.name for v in variables), model.report_names(), table)
