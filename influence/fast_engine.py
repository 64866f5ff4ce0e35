"""The ``fast`` engine: exact answers in numpy (registered in :mod:`sensorplan.influence.engines`).

For the paper's structure (:attr:`~sensorplan.influence.sensing.SensingProblem.independent`)
the belief is one marginal per variable, each the prior times the findings about
it (eq. 2.7), and the requests about one variable are valued in one pass
(:func:`sensorplan.influence.values.evsi_batch`, eq. 4.2 without division).  For a
network the belief is the dense joint of :mod:`sensorplan.influence.dense`, and
each request is one matrix product; a network whose dense joint is larger than
``auto`` would value densely has its beliefs from a junction tree
(:mod:`sensorplan.influence.junction`).  When the utility depends on one variable H,
every request's EVSI comes from the pairs P(O, H | e) of the variables O it speaks
of: summed from the dense joint, or beyond it from one calibration of the tree.

Examples
--------
>>> from sensorplan.influence import examples
>>> ENGINE.valuation(examples.godfather_problem(), "joint").evsi.round(6).tolist()
[39.2, 27.16]
"""

from __future__ import annotations

import functools
import itertools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from types import MappingProxyType

import numpy as np

from . import chance, dense, junction, values
from .engines import Batches
from .limits import check_size
from .registry import AUTO_DENSE_LIMIT
from .sensing import ChanceVariable, SensingProblem, Valuation

#: Entries of the stacked weighted beliefs valued at once: requests beyond it go in further chunks.
CHUNK_ENTRIES = 2**20


def _marginals(problem: SensingProblem) -> dict[str, np.ndarray]:
    """P(z_v | e) of the paper's structure: each prior times the findings about its variable."""
    out = {v.name: v.cpt for v in problem.variables}
    for f in problem.findings:
        name = f.variables[0]
        joint = out[name] * f.likelihood
        total = float(joint.sum())
        if not total > 0:
            raise ValueError(f"{f.name} is impossible under the beliefs before it")
        out[name] = joint / total
    return out


def _other(problem: SensingProblem, marginals: dict[str, np.ndarray], exclude: Sequence[str]) -> np.ndarray:
    """EU(a) earned from every variable not in ``exclude`` (what a report about the others leaves)."""
    total = np.zeros(len(problem.actions))
    for v in problem.variables:
        if v.name not in exclude:
            total = total + problem.utilities[v.name] @ marginals[v.name]
    return total


def stack_batches(problem: SensingProblem) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """The sensory actions of the paper's structure stacked per variable (shorter tables padded with zeros)."""
    by_variable: dict[str, list[int]] = {}
    for i, s in enumerate(problem.sensing):
        by_variable.setdefault(s.variables[0], []).append(i)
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


def _aimed(problem: SensingProblem) -> list[str]:
    """The variables with a utility other than 0."""
    return [name for name, table in problem.utilities.items() if np.count_nonzero(table)]


def _hypothesis(problem: SensingProblem) -> str | None:
    """The one variable the utility depends on, when there is one and every request is about one variable:
    the case a junction tree values at network scale."""
    aimed = _aimed(problem)
    if len(aimed) != 1 or any(len(s.variables) != 1 for s in problem.sensing):
        return None
    return aimed[0]


def _beyond_dense(problem: SensingProblem) -> bool:
    """Whether the network's dense belief is larger than ``auto`` would value densely."""
    return problem.joint_entries > AUTO_DENSE_LIMIT


def values_at_network_scale(problem: SensingProblem) -> bool:
    """Whether :meth:`FastEngine.valuation` values ``problem`` beyond the dense limit: a utility on one
    hypothesis H and each request about one variable (a junction tree, at any size).  In ``paper``
    semantics a report about H is valued as in ``joint``, and one about another variable, whose own
    utilities are 0, is worth 0."""
    return _hypothesis(problem) is not None


def evpi_at_network_scale(problem: SensingProblem, variables: Sequence[str]) -> bool:
    """Whether :meth:`FastEngine.evpi` answers for ``variables`` beyond the dense limit: no utility at all
    (knowing is worth 0), or a utility on one hypothesis H, and knowing H, or one variable."""
    if not _aimed(problem):
        return True
    hypothesis = _hypothesis(problem)
    return hypothesis is not None and (hypothesis in variables or len(variables) == 1)


@dataclass(frozen=True)
class _Pairs:
    """P(O, H, e) of every variable O, shape (|O|, |H|), one above another: O's rows start at ``first[O]``
    (H's own, diagonal, are last); P(H, e); and P(e), what to divide a value by to have it given e."""

    table: np.ndarray
    first: Mapping[str, int]
    hypothesis: np.ndarray
    p_e: float

    def of(self, variable: ChanceVariable) -> np.ndarray:
        start = self.first[variable.name]
        return self.table[start:start + len(variable.states)]


def _pairs(problem: SensingProblem, hypothesis: str, beyond: bool) -> _Pairs:
    """The pairs of every variable with H: from the dense joint, or ``beyond`` it from a junction tree
    calibrated for every state of H."""
    h, order, first = _layout(chance.structure(problem.variables), hypothesis)
    if beyond:
        tree = junction.build(problem.variables, [f.variables for f in problem.findings])
        pairs = junction.pair_marginals(tree, problem.variables, hypothesis, problem.findings)
        marginal = pairs[hypothesis].diagonal()
        p_e = float(marginal.sum())
        if not p_e > 0:
            raise ValueError("the reports taken in are impossible together under the task's network")
        return _Pairs(np.concatenate([pairs[problem.variables[k].name] for k in order]), first, marginal, p_e)
    # The joint with H's axis last: each other axis's table with the last is its pairs (|O|, |H|).
    if problem.findings:
        joint = np.ascontiguousarray(np.moveaxis(dense.posterior(problem), h, -1))
    else:
        joint = dense.network_product(problem, order)
    table = dense.pair_stack(joint)
    return _Pairs(table, first, table[-joint.shape[-1]:].diagonal(), 1.0)


@functools.lru_cache(maxsize=64)
def _layout(structure: chance.Structure, hypothesis: str) -> tuple[int, tuple[int, ...], Mapping[str, int]]:
    """H's position, the variables' order with H last, and each variable's first row in the stacked pairs
    (in that order).  Read only: shared by every network of this structure."""
    h = next(k for k, (name, _, _) in enumerate(structure) if name == hypothesis)
    order = tuple(k for k in range(len(structure)) if k != h) + (h,)
    starts = itertools.accumulate((structure[k][1] for k in order), initial=0)
    return h, order, MappingProxyType({structure[k][0]: start for k, start in zip(order, starts)})


@functools.lru_cache(maxsize=64)
def _reading(blocks: tuple[tuple[int, int, int], ...]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """How requests read the stacked pairs, each request given as (its variable's first row, |O|, |X|)
    with a likelihood of |X| reports over |O| states: the row each likelihood entry (row-major, request
    after request) reads, where each report's entries start, and where each request's reports start.
    Read only: shared by every problem whose requests read alike."""
    rows = np.concatenate([first + np.tile(np.arange(o), x) for first, o, x in blocks])
    reports = np.cumsum([0] + [o for _, o, x in blocks for _ in range(x)])[:-1]
    requests = np.cumsum([0] + [x for _, _, x in blocks])[:-1]
    for a in (rows, reports, requests):
        a.setflags(write=False)
    return rows, reports, requests


class FastEngine:
    """Exact values in numpy: marginals for the paper's structure, the dense joint for a network."""

    name = "fast"

    # -- beliefs ---------------------------------------------------------------------------
    def beliefs(self, problem: SensingProblem) -> dict[str, np.ndarray]:
        if problem.independent:
            return _marginals(problem)
        if _beyond_dense(problem):
            tree = junction.build(problem.variables, [f.variables for f in problem.findings])
            return junction.marginals(tree, problem.variables, problem.findings)[0]
        joint = dense.posterior(problem)
        tables = dense.axis_marginals(joint[..., None])
        return {v.name: t[:, 0] for v, t in zip(problem.variables, tables)}

    def posterior(self, problem: SensingProblem, variables: Sequence[str]) -> np.ndarray:
        if problem.independent:
            marginals = _marginals(problem)
            check_size("the joint belief", list(variables), math.prod(len(marginals[n]) for n in variables))
            out = np.ones(())
            for n in variables:
                out = np.multiply.outer(out, marginals[n])
            return out
        if len(variables) == 1 and _beyond_dense(problem):
            return self.beliefs(problem)[variables[0]]
        return dense.marginal(problem, dense.posterior(problem), variables)

    def action_values(self, problem: SensingProblem) -> np.ndarray:
        return _other(problem, self.beliefs(problem), ())

    def report_probabilities(self, problem: SensingProblem, action: str) -> np.ndarray:
        s = problem.sensory_action(action)
        if problem.independent:
            return s.likelihood @ _marginals(problem)[s.variables[0]]
        weighted = dense.spread(problem, s.likelihood, s.variables) * dense.posterior(problem)[None, ...]
        return weighted.reshape(len(s.reports), -1).sum(axis=1)

    def report_scores(self, problem: SensingProblem, action: str, semantics: str) -> np.ndarray:
        s = problem.sensory_action(action)
        if problem.independent:
            marginals = _marginals(problem)
            name = s.variables[0]
            joint = s.likelihood * marginals[name]  # P(x, z_v | e)
            scores = joint @ problem.utilities[name].T
            if semantics == "joint":
                scores = scores + joint.sum(axis=1)[:, None] * _other(problem, marginals, (name,))[None, :]
            return scores
        joint = dense.posterior(problem)
        u = dense.utility_table(problem, problem.aim(s, semantics)).reshape(len(problem.actions), -1)
        with_report = (dense.spread(problem, s.likelihood, s.variables) * joint).reshape(len(s.reports), -1)
        return with_report @ u.T

    # -- values ----------------------------------------------------------------------------
    def valuation(self, problem: SensingProblem, semantics: str, batches: Batches | None = None) -> Valuation:
        if problem.independent:
            return self._independent_valuation(problem, semantics, batches)
        hypothesis = _hypothesis(problem)
        if hypothesis is not None:
            beyond = _beyond_dense(problem)
            if semantics == "joint" or beyond:
                return self._pair_valuation(problem, hypothesis, semantics, beyond)
        return self._dense_valuation(problem, semantics)

    def _pair_valuation(self, problem: SensingProblem, hypothesis: str, semantics: str,
                        beyond: bool) -> Valuation:
        """Every request's EVSI from P(O, H | e) of the variable O it speaks of, H the one variable the
        utility depends on: sum_x max_a sum_h P(x | o) P(o, h | e) U(a, h) (eq. 4.2).  The pairs come from
        the dense joint, or beyond it from one junction tree calibrated for every state of H
        (:mod:`.junction`); every request's P(x, h | e) is then one gather and sum over them all
        (:func:`_reading`).  In ``paper`` semantics a request about another variable than H aims at that
        variable's utilities, all 0: its EVSI and baseline are 0."""
        pairs = _pairs(problem, hypothesis, beyond)
        utility = problem.utilities[hypothesis]
        base = float((utility @ pairs.hypothesis).max()) / pairs.p_e
        m = len(problem.sensing)
        evsi = np.zeros(m)
        if m:
            rows, reports, requests = _reading(tuple((pairs.first[s.variables[0]], *s.likelihood.shape[::-1])
                                                     for s in problem.sensing))
            weights = np.concatenate([s.likelihood.reshape(-1) for s in problem.sensing])
            joint = np.add.reduceat(weights[:, None] * pairs.table[rows], reports, axis=0)  # P(x, h, e)
            informed = np.add.reduceat(np.maximum.reduce(joint @ utility.T, axis=1), requests)
            evsi = (informed if pairs.p_e == 1.0 else informed / pairs.p_e) - base
        baseline = np.full(m, base)
        if semantics != "joint":
            aside = np.array([s.variables[0] != hypothesis for s in problem.sensing], dtype=bool)
            evsi[aside], baseline[aside] = 0.0, 0.0
        evsi[values.is_round_off(evsi, float(np.abs(utility).max()))] = 0.0
        return Valuation(tuple(s.name for s in problem.sensing), evsi, baseline + evsi, baseline,
                         problem.action_costs(), semantics)

    def _dense_valuation(self, problem: SensingProblem, semantics: str) -> Valuation:
        """Every request's EVSI on the dense joint belief, the requests about the same variables (with as
        many reports) stacked and valued in one product, in chunks of at most :data:`CHUNK_ENTRIES`."""
        joint = dense.posterior(problem)
        m = len(problem.sensing)
        evsi, informed, baseline = np.zeros(m), np.zeros(m), np.zeros(m)
        by_kind: dict[tuple[tuple[str, ...], int], list[int]] = {}
        for i, s in enumerate(problem.sensing):
            by_kind.setdefault((s.variables, len(s.reports)), []).append(i)
        tables: dict[tuple[str, ...], tuple[np.ndarray, float, float]] = {}
        for (variables, n), index in by_kind.items():
            aim = problem.aim(problem.sensing[index[0]], semantics)
            if aim not in tables:
                u = dense.utility_table(problem, aim).reshape(len(problem.actions), -1)
                tables[aim] = (u, float(np.max(u @ joint.reshape(-1))), problem.utility_scale(aim))
            u, base, scale = tables[aim]
            step = max(1, CHUNK_ENTRIES // (n * joint.size))
            for start in range(0, len(index), step):
                part = index[start:start + step]
                stacked = np.stack([problem.sensing[i].likelihood for i in part])
                weighted = (dense.spread(problem, stacked, variables) * joint).reshape(len(part), n, -1)
                gains = (weighted @ u.T).max(axis=2).sum(axis=1) - base
                gains = np.where(values.is_round_off(gains, scale), 0.0, gains)
                evsi[part] = gains
                baseline[part] = base
                informed[part] = base + gains
        return Valuation(tuple(s.name for s in problem.sensing), evsi, informed, baseline, problem.action_costs(),
                         semantics)

    def _independent_valuation(self, problem: SensingProblem, semantics: str,
                               batches: Batches | None) -> Valuation:
        marginals = _marginals(problem)
        m = len(problem.sensing)
        cost = problem.action_costs()
        stacks = stack_batches(problem) if batches is None else batches
        names = tuple(s.name for s in problem.sensing)
        if len(stacks) == 1:  # every request about one variable, in order: nothing to scatter
            ((name, (_, stacked)),) = stacks.items()
            gains, best = self._batch(problem, marginals, name, stacked, semantics)
            baseline = np.full(m, best)
            return Valuation(names, gains, baseline + gains, baseline, cost, semantics)
        evsi, informed, baseline = np.zeros(m), np.zeros(m), np.zeros(m)
        for name, (index, stacked) in stacks.items():
            gains, best = self._batch(problem, marginals, name, stacked, semantics)
            evsi[index] = gains
            baseline[index] = best
            informed[index] = best + gains
        return Valuation(names, evsi, informed, baseline, cost, semantics)

    @staticmethod
    def _batch(problem: SensingProblem, marginals: dict[str, np.ndarray], name: str, stacked: np.ndarray,
               semantics: str) -> tuple[np.ndarray, float]:
        """The EVSIs of the stacked tables about variable ``name`` (eq. 4.2), and the baseline EU(A_0)."""
        prior = marginals[name]
        utility = problem.utilities[name]
        other = _other(problem, marginals, (name,)) if semantics == "joint" else None
        if other is not None and not other.any():
            other = None  # the other variables earn nothing whatever the action: the paper's formula
        base = utility @ prior
        return values.evsi_batch(prior, stacked, utility, other), float(np.max(base if other is None else
                                                                               base + other))

    def together_evsi(self, problem: SensingProblem, actions: Sequence[str]) -> float:
        named = [problem.sensory_action(a) for a in actions]
        if problem.independent:
            return self._independent_together(problem, named)
        joint = dense.posterior(problem)
        check_size("the EVSI of requests together", [*(s.name for s in named), "world"],
                   math.prod(len(s.reports) for s in named) * joint.size, kind="names")
        weight = joint
        for k, s in enumerate(named):
            table = dense.spread(problem, s.likelihood, s.variables)
            weight = weight[None, ...] * table.reshape((len(s.reports),) + (1,) * k + table.shape[1:])
        u = dense.utility_table(problem).reshape(len(problem.actions), -1)
        scores = weight.reshape(-1, joint.size) @ u.T
        gain = float(scores.max(axis=1).sum()) - float(np.max(u @ joint.reshape(-1)))
        return 0.0 if values.is_round_off(gain, problem.utility_scale()) else gain

    def _independent_together(self, problem: SensingProblem, named: list) -> float:
        """sum_x max_a sum_z P(z) P(x | z) U(a, z) - EU(A_0) over the joint states of the variables spoken of."""
        marginals = _marginals(problem)
        variables = list(dict.fromkeys(s.variables[0] for s in named))
        q = [len(marginals[v]) for v in variables]
        n = [len(s.reports) for s in named]
        check_size("the EVSI of requests together", [*variables, *(s.name for s in named)],
                   math.prod(n) * math.prod(q), kind="names")
        check_size("the EVSI of requests together", ["actuator actions", *variables],
                   len(problem.actions) * math.prod(q))
        z_axes = list(range(len(variables)))
        x_axes = list(range(len(variables), len(variables) + len(named)))
        operands: list = []
        for v, axis in zip(variables, z_axes):
            operands += [marginals[v], [axis]]
        for s, axis in zip(named, x_axes):
            operands += [s.likelihood, [axis, z_axes[variables.index(s.variables[0])]]]
        joint = np.einsum(*operands, x_axes + z_axes).reshape(math.prod(n), math.prod(q))
        utility = np.zeros((len(problem.actions), *q))
        for v, axis in zip(variables, z_axes):
            shape = [len(problem.actions)] + [1] * len(variables)
            shape[1 + axis] = q[axis]
            utility = utility + problem.utilities[v].reshape(shape)
        other = _other(problem, marginals, variables)
        scores = joint @ utility.reshape(len(problem.actions), -1).T + joint.sum(axis=1)[:, None] * other[None, :]
        gain = float(scores.max(axis=1).sum()) - float(np.max(_other(problem, marginals, ())))
        return 0.0 if values.is_round_off(gain, problem.utility_scale()) else gain

    def evpi(self, problem: SensingProblem, variables: Sequence[str]) -> float:
        if problem.independent:
            return self._independent_evpi(problem, list(variables))
        if _beyond_dense(problem) and evpi_at_network_scale(problem, variables):
            if not _aimed(problem):
                return 0.0
            # The utility depends on H alone: knowing H is worth all that knowing anything can be.
            hypothesis = _hypothesis(problem)
            assert hypothesis is not None
            pairs = _pairs(problem, hypothesis, True)
            p_e = pairs.p_e
            known = hypothesis if hypothesis in variables else variables[0]
            joint = pairs.of(problem.variable(known))  # P(known, h, e)
            utility = problem.utilities[hypothesis]
            informed = float((joint @ utility.T).max(axis=1).sum())
            return (informed - float(np.max(utility @ joint.sum(axis=0)))) / p_e
        joint = dense.posterior(problem)
        where = dense.axes(problem)
        u = dense.utility_table(problem)
        hidden = tuple(1 + i for n, i in where.items() if n not in variables)
        informed = float((u * joint[None, ...]).sum(axis=hidden).max(axis=0).sum())
        return informed - float(np.max(u.reshape(len(problem.actions), -1) @ joint.reshape(-1)))

    def _independent_evpi(self, problem: SensingProblem, names: list[str]) -> float:
        marginals = _marginals(problem)
        check_size("the joint EVPI", names, len(problem.actions) * math.prod(len(marginals[n]) for n in names))
        value = _other(problem, marginals, names).reshape((-1,) + (1,) * len(names))
        weight = np.ones(())
        for i, n in enumerate(names):
            shape = [1] * len(names)
            shape[i] = len(marginals[n])
            value = value + problem.utilities[n].reshape((len(problem.actions), *shape))
            weight = weight * marginals[n].reshape(shape)
        informed = float(np.sum(weight * value.max(axis=0)))
        return informed - float(np.max(_other(problem, marginals, ())))


#: The registered instance.
ENGINE = FastEngine()
