"""Compiling a task, its module models, requests and the current state into the engine.

The state holds the variables the expressions read (``uncertainty`` in metres,
``beta`` in degrees, ...) and the current beliefs P(z) in world states.  Priors come
from the state where it has them, else from the task's ``priors`` block; utilities,
probabilities, costs and Delta are evaluated with that state; each request becomes a
:class:`~sensorplan.influence.SensoryAction` whose cost is the sum over its sensors
of C_h(t_h) (eq. 4.4).  Probabilities computed by functions are checked here, at
evaluation, and any problem is reported at the expression's place.
"""

from __future__ import annotations

import difflib
import itertools
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from types import MappingProxyType

import numpy as np

from sensorplan.influence import SensingProblem, SensoryAction, StateVariable
from sensorplan.influence.chance import ChanceVariable
from sensorplan.influence.limits import TooLarge
from sensorplan.influence.world_network import Finding, NetworkProblem, Testimony, marginals

from .errors import DescriptionError, Given, listing, shown
from .expressions import RESERVED, evaluate_group
from .loader import Descriptions
from .model import Location, ModuleModel, Request, Task
from .validate import SUM_TOLERANCE
from .variables import Grouping, Variable


@dataclass(frozen=True)
class State:
    """What the world tells the planner: state variables, beliefs P(z), and reports taken in.

    ``findings`` are the reports kept as evidence in a task whose variables form
    a network; the paper's structure keeps its beliefs in ``beliefs`` instead.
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
            close = difflib.get_close_matches(key, known, n=1, cutoff=0.6)
            hint = f"; did you mean {close[0]}?" if close else ""
            raise DescriptionError.at(Given.STATE, f"unknown state {shown(key)}{hint} (task '{task.name}' reads the "
                                                 f"state variables {listing(sorted(variables)) or 'none'} and has "
                                                 f"the world states {listing(sorted(states))})")
    return State({k: v for k, v in values.items() if k not in states},
                 {k: v for k, v in values.items() if k in states})


@dataclass(frozen=True)
class Compiled:
    """A compiled task: the sensing problem and, for each sensory action, its request.

    ``problem`` is a :class:`~sensorplan.influence.SensingProblem` when the task has
    the paper's structure, else a :class:`~sensorplan.influence.world_network.NetworkProblem`;
    ``priors`` are the current beliefs in each world state (in a network, the
    posterior marginals given the findings).
    """

    problem: SensingProblem | NetworkProblem
    requests: Mapping[str, Request]
    grouping: Grouping
    priors: Mapping[str, float]
    #: The sensory actions' tables as the compiler stacked them, per variable, for
    #: :func:`sensorplan.influence.sensing.valuation` (None: let it stack them).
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
        out.update({z: min(max(p, 0.0), 1.0) for z, p in given.items()})
    return out


def _take_in(priors: dict[str, float], grouping: Grouping, findings: Sequence[Finding]) -> dict[str, float]:
    """The beliefs after the findings, by Bayes rule on each one's variable (eq. 2.7; the paper's structure)."""
    for f in findings:
        if len(f.variables) != 1 or f.variables[0] not in {v.name for v in grouping.variables} \
                or f.likelihood.shape != (len(grouping.variable(f.variables[0]).states),):
            raise DescriptionError.at(Given.REPORT, f"the finding {shown(f.name)} does not fit the task's variables")
        states = grouping.variable(f.variables[0]).states
        joint = np.array([priors[z] for z in states]) * f.likelihood
        if not joint.sum() > 0:
            raise DescriptionError.at(Given.REPORT, f"{f.name} is impossible under the beliefs before it")
        priors = {**priors, **dict(zip(states, (joint / joint.sum()).tolist()))}
    return priors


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
        close = difflib.get_close_matches(model_name, names, n=1)
        raise DescriptionError.at(Given.REPORT, f"{shown(model_name)} is not a model of task '{task_name}'"
                                                + (f"; did you mean {close[0]}?" if close else
                                                   f" (models: {listing(names)})"))
    reports = descriptions.models[model_name].report_names()
    if report not in reports:
        close = difflib.get_close_matches(report, reports, n=1)
        raise DescriptionError.at(Given.REPORT, f"{model_name}: {shown(report)} is not one of its reports"
                                                + (f"; did you mean {close[0]}?" if close else
                                                   f" ({listing(reports)})"))
    action = model_action(descriptions, compile_task(descriptions, task_name, state), model_name, state)
    variables = action.variables if isinstance(action, Testimony) else (action.variable,)
    finding = Finding(f"{model_name}: {report}", variables, action.likelihood[reports.index(report)])
    after = State(state.variables, state.beliefs, (*state.findings, finding))
    compile_task(descriptions, task_name, after)  # refuses a report impossible after the others
    return after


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


class TaskCompiler:
    """:func:`compile_task` for one task, with what does not change between cycles done once.

    The grouping of states into variables, each model's table of expressions in its
    variable's order, and the utilities' are prepared here; each cycle only
    evaluates.  A model's P(x | z) is evaluated again only when a state variable it
    reads (or, through ``prob``, a prior) has changed: the planning cycle
    re-evaluates what the state change touches and reuses the rest.
    """

    CACHE_LIMIT = 8192

    def __init__(self, descriptions: Descriptions, task_name: str) -> None:
        self.d = descriptions
        self.task = descriptions.task(task_name)
        self.grouping = descriptions.variables(self.task)
        if self.grouping.problems:
            raise DescriptionError(self.grouping.problems)
        self.actions = self.task.action_names()
        self.utility_exprs = {v.name: [[self.task.utilities.get((a, z)) for z in v.states] for a in self.actions]
                              for v in self.grouping.variables}
        self._models: dict[str, tuple] = {}
        self._tables: dict[tuple, list[float]] = {}
        self._groups: dict[str, Callable[[Mapping[str, object]], list[float]]] = {}
        self._evaluated: set[str] = set()
        self._checked: set[str] = set()
        self._costs: dict[tuple, tuple[float, ...]] = {}
        self._cost_reads: dict[str, tuple[str, ...]] = {}

    def _model(self, name: str) -> tuple:
        """(model, its first variable, the state variables it reads, whether it reads beliefs, its reports,
        its table's columns, the variables it testifies about)."""
        if name not in self._models:
            model = self.d.models[name]
            variables = self.grouping.testifies[name]
            names = frozenset().union(*(e.names for e in model.probs.values()))
            self._models[name] = (model, variables[0], tuple(sorted(names - {"prob"})), "prob" in names,
                                  model.report_names(), _columns(variables), variables)
        return self._models[name]

    def likelihood(self, name: str, state: State, env: Mapping[str, object], priors_key: tuple) -> list[float]:
        """The model's table in this state as a flat list, rows its reports."""
        model, _, reads, uses_prob, _, columns, _ = self._model(name)
        key = (name, tuple(env.get(n) for n in reads), priors_key if uses_prob else None)
        flat = self._tables.get(key)
        if flat is None:
            if len(self._tables) > self.CACHE_LIMIT:
                self._tables.clear()
            group = self._groups.get(name)
            if group is None and name in self._evaluated:
                # Evaluated again: worth one eval for the whole table from now on.
                group = self._groups[name] = evaluate_group(
                    [model.probs[(x, *c)] for x in model.report_names() for c in columns])
            self._evaluated.add(name)
            flat = self._tables[key] = _likelihood_flat(model, columns, state, env, group)
        return flat

    def costs(self, request: Request, state: State) -> tuple[float, ...]:
        """C_h(t_h) of a request, evaluated again only when a variable a cost reads has changed."""
        reads = self._cost_reads.get(request.label())
        if reads is None:
            names = frozenset().union(*(self.d.sensors[s].cost.names for s in request.times))
            reads = self._cost_reads[request.label()] = tuple(sorted(names - {"stime"}))
        key = (request.label(), tuple(state.variables.get(n) for n in reads))
        costs = self._costs.get(key)
        if costs is None:
            if len(self._costs) > self.CACHE_LIMIT:
                self._costs.clear()
            costs = self._costs[key] = request_cost(self.d, request, state)
        return costs

    def _utilities(self, env: Mapping[str, object]) -> dict[str, np.ndarray]:
        """U_v(a, z) of every variable in ``env``; zeros for a variable outside the task's aim."""
        return {name: np.array([[e.evaluate_in(env) if e is not None else 0.0 for e in row] for row in rows])
                for name, rows in self.utility_exprs.items()}

    def _delta(self, env: Mapping[str, object]) -> float:
        delta = self.task.delta.evaluate_in(env)
        if delta <= 0:
            raise DescriptionError.at(self.task.delta.where,
                                      f"task '{self.task.name}': delta = {delta:g}; Delta must be > 0 (eq. 4.3)")
        return delta

    def _checked_rows(self, state: State, requests: Sequence[Request], env: Mapping[str, object],
                      priors_key: tuple) -> tuple[list[tuple], dict[str, Request]]:
        """(label, variable, reports, flat table, costs, variables) of every request, checked."""
        rows: list[tuple] = []
        by_label: dict[str, Request] = {}
        for request in requests:
            label = request.label()
            if label in by_label:
                raise DescriptionError.at(Given.REQUEST, f"{label} is requested twice")
            if label not in self._checked:
                check_request(self.d, self.task, request)
                self._checked.add(label)
            _, var, _, _, reports, _, variables = self._model(request.model)
            costs = self.costs(request, state)
            if not sum(costs) > 0:
                raise DescriptionError.at(Given.REQUEST, f"{label}: costs nothing; the ratio of eq. 4.4 needs a "
                                                       "positive cost")
            rows.append((label, var, reports, self.likelihood(request.model, state, env, priors_key), costs,
                         variables))
            by_label[label] = request
        return rows, by_label

    def compile(self, state: State, requests: Sequence[Request]) -> Compiled:
        if self.grouping.networked:
            return self._compile_network(state, requests)
        task, grouping = self.task, self.grouping
        priors = _take_in(_priors(task, grouping.variables, state), grouping, state.findings)
        env = _environment(task, state, priors)
        variables = tuple(StateVariable(v.name, v.states, np.array([priors[z] for z in v.states]))
                          for v in grouping.variables)
        utilities = self._utilities(env)
        delta = self._delta(env)
        rows, by_label = self._checked_rows(state, requests, env, tuple(priors.values()))
        sensing, batches = _stack(rows)
        problem = SensingProblem.trusted(variables, self.actions, utilities, sensing, delta, task.cost_rule)
        return Compiled(problem, MappingProxyType(by_label), grouping, MappingProxyType(priors),
                        MappingProxyType(batches) if batches is not None else None)

    def world(self, state: State) -> tuple[ChanceVariable, ...]:
        """The world variables of a networked task in ``state``: roots with their priors, the rest
        with their conditional priors."""
        task, grouping = self.task, self.grouping
        for z in state.beliefs:
            var = grouping.variable_of(z)
            if grouping.parents[var.name]:
                raise DescriptionError.at(Given.STATE, (
                    f"{z}: variable '{var.name}' has the parents {listing(grouping.parents[var.name])} in task "
                    f"'{task.name}''s network, so its belief follows from theirs; give beliefs of root variables "
                    "only"))
        roots = [v for v in grouping.variables if not grouping.parents[v.name]]
        priors = _priors(task, roots, state)
        world = []
        for v in grouping.variables:
            parents = [grouping.variable(p) for p in grouping.parents[v.name]]
            table = (_conditional_table(task, v, parents, state) if parents
                     else np.array([priors[z] for z in v.states]))
            world.append(ChanceVariable(v.name, v.states, tuple(p.name for p in parents), table))
        return tuple(world)

    def _compile_network(self, state: State, requests: Sequence[Request]) -> Compiled:
        """The task as a :class:`NetworkProblem`: its beliefs the network's posterior given the findings."""
        task, grouping = self.task, self.grouping
        world = self.world(state)
        cards = {v.name: len(v.states) for v in world}
        for f in state.findings:
            if any(n not in cards for n in f.variables) or f.likelihood.shape != tuple(cards[n] for n in f.variables):
                raise DescriptionError.at(Given.REPORT, f"the finding {shown(f.name)} does not fit task "
                                                     f"'{task.name}''s variables")
        bare = NetworkProblem.trusted(world, self.actions, {v.name: np.zeros((len(self.actions), len(v.states)))
                                                            for v in world}, (), 1.0, task.cost_rule, state.findings)
        try:
            beliefs = marginals(bare)
        except TooLarge:
            raise
        except ValueError as exc:  # the findings are impossible together
            raise DescriptionError.at(Given.REPORT, str(exc)) from None
        priors = {z: float(p) for v in grouping.variables for z, p in zip(v.states, beliefs[v.name])}
        env = _environment(task, state, priors)
        rows, by_label = self._checked_rows(state, requests, env, tuple(priors.values()))
        sensing = [Testimony.trusted(label, tuple(v.name for v in variables), reports,
                                     np.array(flat).reshape(len(reports), *(len(v.states) for v in variables)), costs)
                   for label, _, reports, flat, costs, variables in rows]
        problem = NetworkProblem.trusted(world, self.actions, self._utilities(env), sensing, self._delta(env),
                                         task.cost_rule, state.findings)
        return Compiled(problem, MappingProxyType(by_label), grouping, MappingProxyType(priors))


def _environment(task: Task, state: State, priors: Mapping[str, float]) -> dict[str, object]:
    """What expressions are evaluated among: the state variables, and ``prob(z)``, the belief in z (A.2)."""
    def prob(z: str) -> float:
        if z not in priors:
            raise ValueError(f"prob({z!r}): '{z}' is not a world state of task '{task.name}'")
        return priors[z]

    return {**state.variables, "prob": prob}


def _stack(rows: list[tuple]) -> tuple[list[SensoryAction], dict | None]:
    """Sensory actions from (label, variable, reports, flat table, costs) rows.

    The tables of each variable are built as one array, and each action's table is
    a view of it; the stacks are returned (for :attr:`Compiled.batches`) when every
    variable's tables have one shape, else None.
    """
    by_variable: dict[str, list[int]] = {}
    for i, row in enumerate(rows):
        by_variable.setdefault(row[1].name, []).append(i)
    tables: list[np.ndarray | None] = [None] * len(rows)
    batches = {}
    uniform = True
    for name, index in by_variable.items():
        n = len(rows[index[0]][2])
        q = len(rows[index[0]][1].states)
        if all(len(rows[i][2]) == n for i in index):
            stacked = np.array([v for i in index for v in rows[i][3]]).reshape(len(index), n, q)
            stacked.flags.writeable = False
            for k, i in enumerate(index):
                tables[i] = stacked[k]
            batches[name] = (np.array(index), stacked)
        else:
            uniform = False
            for i in index:
                tables[i] = np.array(rows[i][3]).reshape(len(rows[i][2]), q)
    sensing = [SensoryAction.trusted(label, var.name, reports, table, costs)
               for (label, var, reports, _, costs, _), table in zip(rows, tables) if table is not None]
    return sensing, (batches if uniform else None)


def compile_task(
    descriptions: Descriptions,
    task_name: str,
    state: State = State(),
    requests: Sequence[Request] = (),
) -> Compiled:
    """The sensing problem of ``task_name`` in ``state`` with ``requests`` as its sensory actions.

    Compiles from scratch; a caller that compiles the same task again and again
    (the planner, a sweep) keeps a :class:`TaskCompiler` instead.

    Examples
    --------
    >>> from sensorplan.descriptions.loader import load_library
    >>> d = load_library("lottery")
    >>> c = compile_task(d, "lottery", requests=[Request("loose", {"phone": 1.0})])
    >>> [v.name for v in c.problem.variables], c.problem.actions
    (['mood'], ('L1', 'L2'))
    """
    return TaskCompiler(descriptions, task_name).compile(state, requests)


def model_action(descriptions: Descriptions, compiled: Compiled, model_name: str,
                 state: State = State()) -> SensoryAction | Testimony:
    """A module model as a sensory action without sensors (its EVSI needs no cost).

    A :class:`~sensorplan.influence.world_network.Testimony` in a networked task.
    """
    model = descriptions.models[model_name]
    variables = compiled.grouping.testifies[model_name]

    def prob(z: str) -> float:
        return compiled.priors[z]

    env = {**state.variables, "prob": prob}
    table = _likelihood(model, variables, state, env)
    if isinstance(compiled.problem, NetworkProblem):
        return Testimony(model.name, tuple(v.name for v in variables), model.report_names(), table)
    return SensoryAction(model.name, variables[0].name, model.report_names(), table)

