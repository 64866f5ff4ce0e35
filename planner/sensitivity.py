"""One-way sensitivity of a planning cycle to every number of its task, with exact thresholds (sec. 9.3).

Every parameter of a compiled task is varied alone: the priors P(z), the utilities
U(a, z), each model's table entries P(x | z), the sensors' costs and Delta.  A prior
or a table entry moves with the other entries of its distribution co-varying in
proportion, so that it still sums to 1.  Two decisions are watched: the best
actuator action now (eq. 3.4), and the ranking and grants of the requests (eq. 4.3,
4.4).

Within one parameter every expected utility is linear in it (given evidence e, once
multiplied by P(e), itself linear: EU x P(e) is a sum over P(z, e)), and an EVSI is a sum
of maxima of linear functions minus a maximum (eq. 4.2): linear between the points
where two of those lines cross.  Those points are found by solving, not scanning.
Between them each EVSI and each cost is linear, so the points where a ratio meets
Delta or another ratio are roots of polynomials of degree at most two, found exactly
too.  The decisions are then compared on either side of every candidate point, and
the points where they differ are the thresholds.
"""

from __future__ import annotations

import itertools
import math
import sys
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, replace
from enum import Enum
from typing import Any

import numpy as np

from sensorplan.descriptions.compile import Compiled
from sensorplan.descriptions.loader import Descriptions
from sensorplan.descriptions.model import Location
from sensorplan.influence import engines
from sensorplan.influence.chance import ChanceVariable
from sensorplan.influence.engines import AUTO, Engine
from sensorplan.influence.sensing import SensingProblem
from sensorplan.influence.values import EVSI_TOLERANCE

from .grants import grant_round

#: Candidate points closer than this are one point.
POINT_TOLERANCE = 1e-12


class Kind(Enum):
    PRIOR = "prior"
    UTILITY = "utility"
    LIKELIHOOD = "likelihood"
    COST = "cost"
    DELTA = "delta"


#: Parameters of these kinds cannot move an EVSI (eq. 4.2 has no cost and no Delta): their swing is not
#: valued inside the range, and a tornado leaves them out.
NO_EVSI_KINDS = (Kind.COST, Kind.DELTA)


@dataclass(frozen=True)
class Parameter:
    """One number of the compiled task: what it is, its value, its domain and where it was written.

    ``evaluated`` is true when the number comes from a function or a state-dependent
    expression, varied here as its value at the given state.
    """

    name: str
    kind: Kind
    value: float
    low: float
    high: float
    where: Location | None
    evaluated: bool
    #: Which number: (variable, state) for a prior, (variable, action, state) for a
    #: utility, (model, report, state) for a table entry, (sensor,) for a cost.
    key: tuple[str, ...] = ()


@dataclass(frozen=True)
class Threshold:
    """Where a decision changes as one parameter moves: at ``at``, from ``before`` to ``after``.

    ``decision`` is ``act_now`` (the best actuator action now), ``grant:MODEL`` (a
    request granted or not) or ``rank`` (the order of the requests by ratio).
    """

    at: float
    decision: str
    before: str
    after: str


@dataclass(frozen=True)
class Swing:
    """A model's EVSI as one parameter moves over its value -10 % .. +10 %: its least and most there, and
    whether it is monotone.  Exact: on each piece between the crossings of the lines of the maxima the
    EVSI times P(e) is linear, and P(e) too, so the EVSI is monotone on each piece and its extremes are at
    the range's ends or at crossings inside it, where it is valued."""

    least: float
    most: float
    monotone: bool

    def change(self, now: float) -> float:
        """The largest move of the EVSI from ``now`` (its value in the task as given) over the range."""
        return max(abs(self.most - now), abs(self.least - now))


@dataclass(frozen=True)
class Sensitivity:
    """A parameter, its thresholds, and each model's EVSI at the parameter's value -10 % and +10 %, and its
    swing over that range."""

    parameter: Parameter
    thresholds: list[Threshold]
    evsi: dict[str, tuple[float, float]]
    swing: dict[str, Swing]

    def stable(self, decision: str | None = None) -> tuple[float, float]:
        """The range around the parameter's value over which ``decision`` (default: every one) stays the same."""
        at = [t.at for t in self.thresholds if decision is None or t.decision == decision]
        value = self.parameter.value
        return (max([t for t in at if t <= value], default=self.parameter.low),
                min([t for t in at if t > value], default=self.parameter.high))


def _covary(distribution: np.ndarray, index: int, t: float) -> np.ndarray:
    """``distribution`` with entry ``index`` set to t and the others scaled to keep the sum."""
    out = np.array(distribution, dtype=float)
    rest = out.sum() - out[index]
    left = 1.0 - t
    if rest > 0:
        out = out * (left / rest)
    else:  # the others were all 0: share what is left evenly
        out = np.full_like(out, left / max(len(out) - 1, 1))
    out[index] = t
    return out


def _analysed(compiled: Compiled) -> SensingProblem:
    """The compiled problem, whose findings (evidence, reports) stay as they are while a parameter moves."""
    return compiled.problem


def _evidence_weight(problem: SensingProblem, engine: "str | Engine") -> float:
    """P(e) of the problem's findings (1 with none): every value given the evidence, times this, is linear
    in one parameter again, since P(z, e) is (the network's joint is linear in each of its entries)."""
    return engines.evidence_probability(problem, engine) if problem.findings else 1.0


def parameters(descriptions: Descriptions, task_name: str, compiled: Compiled) -> list[Parameter]:
    """Every parameter of ``compiled`` (task ``task_name``), named as the command line and the JSON name them.

    The priors are the roots' P(z) and the conditional P(z | p_1, ..., p_k); a
    model's entries are ``MODEL: P(x | z)``, or ``MODEL: P(x | z_1, ..., z_k)`` for a
    model about several variables.
    """
    problem = _analysed(compiled)
    task = descriptions.task(task_name)
    out = []
    # A joint utility's variable (the combination of its parents' states) has no prior of the task's own.
    grouped = {g.name for g in compiled.grouping.variables}
    for v in problem.variables:
        if v.name not in grouped:
            continue
        parents = [problem.variable(n) for n in v.parents]
        for combo in itertools.product(*(range(len(pv.states)) for pv in parents)):
            given = tuple(pv.states[i] for pv, i in zip(parents, combo))
            for k, z in enumerate(v.states):
                expr = task.conditional_priors.get((z, *given)) if given else task.priors.get(z)
                name = f"P({z} | {', '.join(given)})" if given else f"P({z})"
                out.append(Parameter(name, Kind.PRIOR, float(v.cpt[(k, *combo)]), 0.0, 1.0,
                                     expr.where if expr else None, bool(expr and expr.names), (v.name, z, *given)))
    for v in problem.variables:
        for k, a in enumerate(problem.actions):
            for j, z in enumerate(v.states):
                joint = v.name not in grouped
                expr = task.joint_utilities.get((a, *z.split(","))) if joint else task.utilities.get((a, z))
                if expr is not None:
                    label = f"U({a}, {', '.join(z.split(','))})" if joint else f"U({a}, {z})"
                    out.append(Parameter(label, Kind.UTILITY, float(problem.utilities[v.name][k, j]),
                                         -math.inf, math.inf, expr.where, bool(expr.names), (v.name, a, z)))
    seen: set[str] = set()
    for s in problem.sensing:
        model = descriptions.models[compiled.requests[s.name].model]
        if model.name in seen:
            continue
        seen.add(model.name)
        variables = [problem.variable(n) for n in s.variables]
        for combo in itertools.product(*(range(len(v.states)) for v in variables)):
            zs = tuple(v.states[i] for v, i in zip(variables, combo))
            for i, x in enumerate(s.reports):
                expr = model.probs[(x, *zs)]
                out.append(Parameter(f"{model.name}: P({x} | {', '.join(zs)})", Kind.LIKELIHOOD,
                                     float(s.likelihood[(i, *combo)]), 0.0, 1.0, expr.where, bool(expr.names),
                                     (model.name, x, *zs)))
    out += _cost_and_delta(descriptions, task_name, compiled)
    return [p for p in out if math.isfinite(p.value)]


def _cost_and_delta(descriptions: Descriptions, task_name: str, compiled: Compiled) -> list[Parameter]:
    """``cost(SENSOR)`` of every sensor the requests share at one cost, and ``delta``."""
    problem = compiled.problem
    task = descriptions.task(task_name)
    out = []
    costs: dict[str, set[float]] = {}
    for s in problem.sensing:
        for sensor, c in zip(compiled.requests[s.name].sensors, s.costs):
            costs.setdefault(sensor, set()).add(c)
    for sensor, found in costs.items():
        expr = descriptions.sensors[sensor].cost
        value = min(found) if len(found) == 1 else float("nan")
        out.append(Parameter(f"cost({sensor})", Kind.COST, value, 0.0, math.inf, expr.where, True, (sensor,)))
    out.append(Parameter("delta", Kind.DELTA, float(problem.delta), 0.0, math.inf, task.delta.where,
                         bool(task.delta.names)))
    return out


def with_parameter(compiled: Compiled, parameter: Parameter, t: float) -> Compiled:
    """``compiled`` with ``parameter`` at ``t`` (its distribution co-varying).

    A prior or a table entry moves with the other entries of its column (its
    distribution) scaled to keep the sum; in a network the column is the one of
    the parent states, or of the states of the variables a model testifies about.
    """
    p = _analysed(compiled)
    changes: dict[str, Any] = {}
    if parameter.kind is Kind.PRIOR:
        name, z, *given = parameter.key
        v = p.variable(name)
        cpt = np.array(v.cpt)
        column: tuple[Any, ...] = (slice(None), *(p.variable(n).states.index(g) for n, g in zip(v.parents, given)))
        cpt[column] = _covary(cpt[column], v.states.index(z), t)
        changes["variables"] = tuple(ChanceVariable(v.name, v.states, v.parents, cpt) if w.name == name else w
                                     for w in p.variables)
    elif parameter.kind is Kind.UTILITY:
        name, a, z = parameter.key
        table = np.array(p.utilities[name])
        table[p.actions.index(a), _states(p, name).index(z)] = t
        changes["utilities"] = {**p.utilities, name: table}
    elif parameter.kind is Kind.LIKELIHOOD:
        model, x, *zs = parameter.key
        changed = []
        for s in p.sensing:
            if compiled.requests[s.name].model == model:
                table = np.array(s.likelihood)
                entry: tuple[Any, ...] = (slice(None), *(_states(p, n).index(z) for n, z in zip(s.variables, zs)))
                table[entry] = _covary(table[entry], s.reports.index(x), t)
                s = replace(s, likelihood=table)
            changed.append(s)
        changes["sensing"] = tuple(changed)
    elif parameter.kind is Kind.COST:
        (sensor,) = parameter.key
        changes["sensing"] = tuple(replace(s, costs=tuple(t if n == sensor else c for n, c in
                                                          zip(compiled.requests[s.name].sensors, s.costs)))
                                   for s in p.sensing)
    else:
        changes["delta"] = t
    return replace(compiled, problem=replace(p, **changes), batches=None)


def _states(problem: SensingProblem, name: str) -> tuple[str, ...]:
    return problem.variable(name).states


def _lines(f: Callable[[float], np.ndarray], low: float, high: float) -> tuple[np.ndarray, np.ndarray]:
    """Intercepts and slopes of ``f``, linear on [low, high], from two points inside."""
    a, b = _inside(low, high)
    fa = f(a)
    if not b > a:  # a piece narrower than the floats between its ends: constant on it
        return fa, np.zeros_like(fa)
    fb = f(b)
    slope = (fb - fa) / (b - a)
    return fa - slope * a, slope


def _inside(low: float, high: float) -> tuple[float, float]:
    """Two distinct points inside (low, high), which may be unbounded."""
    if math.isinf(low) and math.isinf(high):
        return -1.0, 1.0
    if math.isinf(low):
        return high - 2.0, high - 1.0
    if math.isinf(high):
        return low + 1.0, low + 2.0
    third = high / 3 - low / 3  # not (high - low) / 3, which overflows for bounds near the largest floats
    return low + third, low + 2 * third


def _crossings(intercepts: np.ndarray, slopes: np.ndarray) -> list[float]:
    """Where any two of the lines ``intercepts + slopes * t`` meet (a meeting beyond the floats is none)."""
    out = []
    for i in range(len(slopes)):
        for j in range(i + 1, len(slopes)):
            if abs(slopes[i] - slopes[j]) > 1e-15:
                at = (float(intercepts[j]) - float(intercepts[i])) / (float(slopes[i]) - float(slopes[j]))
                if math.isfinite(at):
                    out.append(at)
    return out


def _scores(problem: SensingProblem, semantics: str, engine: "str | Engine") -> list[np.ndarray]:
    """Groups of lines, one per action each, whose maxima make EU(A_0) and every EVSI (eq. 4.2), by ``engine``."""
    marginals = engines.beliefs(problem, engine)
    out = [sum((problem.utilities[v] @ p for v, p in marginals.items()), start=np.zeros(len(problem.actions)))]
    for s in problem.sensing:
        out.extend(engines.report_scores(problem, s.name, semantics, engine))
        out.append(sum((problem.utilities[v] @ marginals[v] for v in problem.aim(s, semantics)),
                       start=np.zeros(len(problem.actions))))
    return out


def _decisions(compiled: Compiled, tokens: Mapping[str, int], modules: Mapping[str, str | None],
               semantics: str, engine: "str | Engine" = AUTO) -> dict[str, str]:
    problem = _analysed(compiled)
    out = {"act_now": engines.uninformed(problem, engine)[0]}
    if problem.sensing:
        evaluations = grant_round(compiled, tokens, modules, semantics, engine=engine)
        order = sorted(range(len(evaluations)), key=lambda i: (-(evaluations[i].ratio or 0.0), i))
        out["rank"] = " > ".join(compiled.requests[evaluations[i].decision.name].model for i in order)
        for e in evaluations:
            out[f"grant:{e.request.model}"] = "granted" if e.granted else "not granted"
    return out


#: The longest a whole one-way analysis may take, by :func:`check_analysis`'s estimate.
MAX_ANALYSIS_SECONDS = 30.0
#: Valuations of the task one parameter's analysis makes (measured: 12 to 14, with the pieces' lines and
#: the decisions on either side of each candidate, and one more for each crossing inside -10 % .. +10 %,
#: where the EVSIs' swing is valued).
VALUATIONS_PER_PARAMETER = 16


def check_analysis(compiled: Compiled, count: int, semantics: str | None = None,
                   engine: "str | Engine" = AUTO, timer: Callable[[], float] = time.perf_counter) -> float:
    """The estimated seconds of the one-way analysis of ``count`` parameters, from one valuation of the
    task timed here; :class:`~sensorplan.influence.limits.TooLarge` over :data:`MAX_ANALYSIS_SECONDS`.

    The cost of a valuation grows with the requests, their reports and (on a network) the joint belief, so
    it is measured rather than counted: the largest analysis accepted finishes in about half a minute on
    the machine that runs it.
    """
    from sensorplan.influence.limits import TooLarge

    start = timer()
    engines.valuation(compiled.problem, semantics, engine)
    one = max(timer() - start, 1e-6)
    estimate = count * VALUATIONS_PER_PARAMETER * one
    if estimate > MAX_ANALYSIS_SECONDS:
        raise TooLarge(f"the one-way analysis of {count} parameters (a valuation of the task takes "
                       f"{one * 1e3:.3g} ms, about {VALUATIONS_PER_PARAMETER} a parameter)", [],
                       math.ceil(estimate), math.ceil(MAX_ANALYSIS_SECONDS), "seconds")
    return estimate


def one_way(descriptions: Descriptions, compiled: Compiled, parameter: Parameter, tokens: Mapping[str, int],
            modules: Mapping[str, str | None], semantics: str | None = None,
            engine: "str | Engine" = AUTO) -> Sensitivity:
    """The thresholds of ``parameter`` over its domain, and each model's EVSI at -10 % and +10 %.

    ``tokens`` are the sensors' free tokens and ``modules`` each request's module, as
    for :func:`~sensorplan.planner.grants.grant_round`.  ``engine`` computes every
    value: the EVSIs, the grants, and the lines whose crossings bound the pieces on
    which the EVSIs are linear.  ``semantics`` defaults to the task's.

    Examples
    --------
    NN switches from the state lottery to the family lottery at P(good) = 140/196
    (sec. 2.5):

    >>> from sensorplan.descriptions import compile_task, load_library
    >>> d = load_library("lottery")
    >>> c = compile_task(d, "lottery")
    >>> good = next(p for p in parameters(d, "lottery", c) if p.name == "P(mood_good)")
    >>> [(round(t.at, 7), t.decision, t.before, t.after) for t in one_way(d, c, good, {"phone": 1}, {}).thresholds]
    [(0.7142857, 'act_now', 'L1', 'L2')]
    """
    low, high = parameter.low, parameter.high
    semantics = compiled.problem.semantics if semantics is None else semantics

    def at(t: float) -> Compiled:
        return with_parameter(compiled, parameter, t)

    def valued(t: float) -> tuple[np.ndarray, np.ndarray]:
        v = engines.valuation(_analysed(at(t)), semantics, engine)
        return v.evsi, v.cost

    def weighted(t: float) -> tuple[np.ndarray, np.ndarray]:
        """EVSI x P(e) and C x P(e): linear on a piece, and their ratio is the ratio of eq. 4.4."""
        problem = _analysed(at(t))
        v = engines.valuation(problem, semantics, engine)
        weight = _evidence_weight(problem, engine)
        return v.evsi * weight, v.cost * weight

    # 1. Where the lines of the maxima cross: the pieces on which every EVSI is linear.
    points: list[float] = []
    if parameter.kind in (Kind.PRIOR, Kind.UTILITY, Kind.LIKELIHOOD):
        def stacked(t: float) -> np.ndarray:
            problem = _analysed(at(t))
            weight = _evidence_weight(problem, engine)
            return np.concatenate([g.ravel() for g in _scores(problem, semantics, engine)]) * weight

        width = len(_analysed(compiled).actions)
        intercepts, slopes = _lines(stacked, low, high)
        for start in range(0, len(intercepts), width):
            points += _crossings(intercepts[start:start + width], slopes[start:start + width])
    if parameter.kind is Kind.COST:
        points += [c for a in _analysed(compiled).sensing for c in a.costs]  # kinks of the max rule
    points = _clean(points, low, high)
    # 2. On each piece, where a ratio meets Delta or another ratio.
    delta_of = (lambda t: t) if parameter.kind is Kind.DELTA else (lambda t: _analysed(compiled).delta)
    edges = [low, *points, high]
    candidates = list(points)
    for lo, hi in zip(edges, edges[1:]):
        if not hi > lo:
            continue
        n0, n1 = _lines(lambda t: weighted(t)[0], lo, hi)
        d0, d1 = _lines(lambda t: weighted(t)[1], lo, hi)
        e0, e1 = _lines(lambda t: np.array([delta_of(t)]), lo, hi)
        for i in range(len(n0)):
            candidates += _roots([n0[i] - e0[0] * d0[i], n1[i] - e0[0] * d1[i] - e1[0] * d0[i], -e1[0] * d1[i]])
            for j in range(i + 1, len(n0)):
                candidates += _roots([n0[i] * d0[j] - n0[j] * d0[i], n0[i] * d1[j] + n1[i] * d0[j]
                                      - n0[j] * d1[i] - n1[j] * d0[i], n1[i] * d1[j] - n1[j] * d1[i]])
    candidates = _clean(candidates, low, high)
    # 3. The decisions on either side of every candidate: where they differ is a threshold.
    edges = [low, *candidates, high]
    middles = [x / 2 + y / 2 for x, y in (_inside(a, b) for a, b in zip(edges, edges[1:]) if b > a)]
    states = [_decisions(at(t), tokens, modules, semantics, engine) for t in middles]
    thresholds = []
    for point, before, after in zip(candidates, states, states[1:]):
        for decision in before:
            if before[decision] != after.get(decision):
                thresholds.append(Threshold(point, decision, before[decision], after[decision]))
    # +-10 % of the value, within the finite floats (a utility of 1.7e308 is a number, 1.1 times it is not).
    span = [min(max(parameter.value * f, -sys.float_info.max), sys.float_info.max) for f in (0.9, 1.1)]
    if parameter.kind in (Kind.PRIOR, Kind.LIKELIHOOD):
        span = [min(max(x, 0.0), 1.0) for x in span]
    if parameter.kind in (Kind.COST, Kind.DELTA):
        span = [max(x, 1e-12) for x in span]
    inside = [t for t in points if min(span) < t < max(span)] if parameter.kind not in NO_EVSI_KINDS else []
    along = np.array([valued(t)[0] for t in [min(span), *inside, max(span)]])
    names = [a.name for a in _analysed(compiled).sensing]
    evsi = {compiled.requests[n].model: (float(along[0, i]), float(along[-1, i])) for i, n in enumerate(names)}
    swing = {compiled.requests[n].model: _swing(along[:, i]) for i, n in enumerate(names)}
    return Sensitivity(parameter, thresholds, evsi, swing)


def _swing(values: np.ndarray) -> Swing:
    """The swing of an EVSI valued at the ends of a range and at the crossings inside it, in order."""
    steps = np.diff(values)
    tolerance = EVSI_TOLERANCE * max(1.0, float(np.max(np.abs(values))))
    monotone = bool(np.all(steps >= -tolerance) or np.all(steps <= tolerance))
    return Swing(float(values.min()), float(values.max()), monotone)


def best_action_intervals(compiled: Compiled, parameter: Parameter, low: float, high: float,
                          engine: "str | Engine" = AUTO) -> list[tuple[float, float, str]]:
    """The best actuator action now (eq. 3.4) along ``parameter`` over [low, high], exactly: the intervals
    ``(start, end, action)`` in order, each action's EU times P(e) being a line in one parameter, so that the
    best changes only where two lines cross (ties go to the first action, as the Bayes rule's).

    Examples
    --------
    >>> from sensorplan.descriptions import compile_task, load_library
    >>> d = load_library("lottery")
    >>> c = compile_task(d, "lottery")
    >>> good = next(p for p in parameters(d, "lottery", c) if p.name == "P(mood_good)")
    >>> [(round(a, 7), round(b, 7), action) for a, b, action in best_action_intervals(c, good, 0.0, 1.0)]
    [(0.0, 0.7142857, 'L1'), (0.7142857, 1.0, 'L2')]
    """
    def weighted(t: float) -> np.ndarray:
        problem = _analysed(with_parameter(compiled, parameter, t))
        return engines.action_values(problem, engine) * _evidence_weight(problem, engine)

    intercepts, slopes = _lines(weighted, low, high)
    edges = [low, *_clean(_crossings(intercepts, slopes), low, high), high]
    actions = _analysed(compiled).actions
    out: list[tuple[float, float, str]] = []
    for a, b in zip(edges, edges[1:]):
        middle = a / 2 + b / 2
        best = actions[int(np.argmax(intercepts + slopes * middle))]
        if out and out[-1][2] == best:
            out[-1] = (out[-1][0], b, best)
        else:
            out.append((a, b, best))
    return out


def _roots(coefficients: Sequence[float]) -> list[float]:
    """The real roots of c0 + c1 t + c2 t^2 (none when it is 0 everywhere)."""
    c0, c1, c2 = (float(c) for c in coefficients)
    scale = max(abs(c0), abs(c1), abs(c2), 1e-300)
    c0, c1, c2 = c0 / scale, c1 / scale, c2 / scale
    if abs(c2) < 1e-12:
        return [-c0 / c1] if abs(c1) > 1e-12 else []
    disc = c1 * c1 - 4 * c2 * c0
    if disc < 0:
        return []
    root = math.sqrt(disc)
    return [(-c1 - root) / (2 * c2), (-c1 + root) / (2 * c2)]


def _clean(points: Sequence[float], low: float, high: float) -> list[float]:
    """``points`` inside (low, high), sorted, with points closer than the tolerance merged."""
    out: list[float] = []
    for p in sorted(p for p in points if math.isfinite(p) and low < p < high):
        if not out or p - out[-1] > POINT_TOLERANCE * max(1.0, abs(p)):
            out.append(p)
    return out
