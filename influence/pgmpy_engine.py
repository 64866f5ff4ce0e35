"""The values of :mod:`sensorplan.influence.world_network` through pgmpy's inference.

One pgmpy ``DiscreteBayesianNetwork`` per problem: the world variables with their
tables, one report node per testimony (its parents the variables it speaks of),
and one node per set of variables the findings speak of (their likelihoods
multiplied, :func:`~sensorplan.influence.world_network.merged_findings`), observed,
whose table is that likelihood
(P(seen | z) and 1 - P(seen | z)), so that evidence on it multiplies the belief by
the likelihood of the report taken in.  pgmpy's ``VariableElimination`` then
supplies, for every testimony i and utility variable v, the joint P(x_i, z_v | e):
with an additive utility that is all the EVSI needs,

    EVSI_i = sum_x max_a sum_v sum_z P(x, z_v | e) U_v(a, z_v) - max_a sum_v sum_z P(z_v | e) U_v(a, z_v)

and no query ever conditions on a report of probability zero.

Example, the Godfather's mood (sec. 2.6):

>>> from sensorplan.influence import examples
>>> from sensorplan.influence.world_network import as_network
>>> v = pgmpy_valuation(as_network(examples.godfather_problem()))
>>> v.names, v.evsi.round(6).tolist()
(('perfect', 'loose'), [39.2, 27.16])
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence

import numpy as np

from . import values
from .sensing import DEFAULT_SEMANTICS, Semantics, Valuation, check_semantics
from .world_network import NetworkProblem, aims, chosen, merged_findings, scale

with warnings.catch_warnings():
    # pgmpy announces future renames of modules we do not use when it is imported.
    warnings.simplefilter("ignore", FutureWarning)
    from pgmpy import config as _pgmpy_config
    from pgmpy.factors.discrete import TabularCPD
    from pgmpy.inference import VariableElimination
    from pgmpy.models import DiscreteBayesianNetwork

_pgmpy_config.set_show_progress(False)

SEEN = "seen"


def _world_node(name: str) -> str:
    return f"world:{name}"


def _report_node(i: int) -> str:
    return f"report:{i}"


def _finding_node(k: int) -> str:
    return f"finding:{k}"


class PgmpyNetwork:
    """A :class:`NetworkProblem`'s pgmpy network and its variable-elimination engine.

    Node names are prefixed (``world:door``, ``report:0``, ``finding:0``) so that no
    request label or variable name can clash with another.
    """

    def __init__(self, problem: NetworkProblem) -> None:
        self.problem = problem
        model = DiscreteBayesianNetwork()
        cpds = []
        for v in problem.world:
            node = _world_node(v.name)
            model.add_node(node)
            cpds.append(self._cpd(node, v.states, v.cpt, [problem.variable(p) for p in v.parents]))
        for i, s in enumerate(problem.sensing):
            cpds.append(self._cpd(_report_node(i), s.reports, s.likelihood,
                                  [problem.variable(n) for n in s.variables]))
        self.findings = merged_findings(problem.findings)
        for k, f in enumerate(self.findings):
            table = np.stack([f.likelihood, 1.0 - f.likelihood])
            cpds.append(self._cpd(_finding_node(k), (SEEN, "unseen"), np.clip(table, 0.0, 1.0),
                                  [problem.variable(n) for n in f.variables]))
        for cpd in cpds:
            model.add_node(cpd.variable)
            for parent in cpd.variables[1:]:
                model.add_edge(parent, cpd.variable)
        model.add_cpds(*cpds)
        self.model = model
        self.inference = VariableElimination(model)
        self.evidence = {_finding_node(k): SEEN for k in range(len(self.findings))}

    @staticmethod
    def _cpd(node: str, states: Sequence[str], table: np.ndarray, parents: Sequence) -> TabularCPD:
        names = {node: list(states), **{_world_node(p.name): list(p.states) for p in parents}}
        return TabularCPD(node, len(states), np.asarray(table, dtype=float).reshape(len(states), -1),
                          evidence=[_world_node(p.name) for p in parents] or None,
                          evidence_card=[len(p.states) for p in parents] or None, state_names=names)

    def joint(self, nodes: Sequence[str]) -> np.ndarray:
        """P(nodes | e) from pgmpy, axes in the order asked for."""
        factor = self.inference.query(list(nodes), evidence=self.evidence or None, joint=True,
                                      show_progress=False)
        order = [factor.variables.index(n) for n in nodes]
        return np.transpose(factor.values, order)

    def marginals(self) -> dict[str, np.ndarray]:
        """P(z_v | e) for every world variable."""
        factors = self.inference.query([_world_node(v.name) for v in self.problem.world],
                                       evidence=self.evidence or None, joint=False, show_progress=False)
        return {v.name: np.asarray(factors[_world_node(v.name)].values) for v in self.problem.world}

    def report_scores(self, i: int, aim: Sequence[str]) -> np.ndarray:
        """sum_v sum_z P(x_i, z_v | e) U_v(a, z_v), shape (n, p), over the variables ``aim``."""
        s = self.problem.sensing[i]
        scores = np.zeros((len(s.reports), len(self.problem.actions)))
        for v in aim:
            table = self.problem.utilities[v]
            if not np.any(table):
                continue
            scores += self.joint([_report_node(i), _world_node(v)]) @ table.T
        return scores

    def baseline(self, aim: Sequence[str], beliefs: dict[str, np.ndarray]) -> float:
        """max_a sum_v sum_z P(z_v | e) U_v(a, z_v) over ``aim``: EU(A_0) (eq. 3.4)."""
        return float(np.max(sum((self.problem.utilities[v] @ beliefs[v] for v in aim),
                                start=np.zeros(len(self.problem.actions)))))


def pgmpy_valuation(problem: NetworkProblem, semantics: Semantics = DEFAULT_SEMANTICS) -> Valuation:
    """EVSI of every testimony of ``problem``, each P(x, z | e) from pgmpy's variable elimination."""
    check_semantics(semantics)
    net = PgmpyNetwork(problem)
    beliefs = net.marginals()
    m = len(problem.sensing)
    evsi, informed, baseline = np.zeros(m), np.zeros(m), np.zeros(m)
    cost = np.array([problem.action_cost(s) for s in problem.sensing])
    for i, s in enumerate(problem.sensing):
        aim = aims(problem, s, semantics)
        base = net.baseline(aim, beliefs)
        gain = float(net.report_scores(i, aim).max(axis=1).sum()) - base
        evsi[i] = 0.0 if values.is_round_off(gain, scale(problem, aim)) else gain
        baseline[i] = base
        informed[i] = base + evsi[i]
    return Valuation(tuple(s.name for s in problem.sensing), evsi, informed, baseline, cost)


def pgmpy_marginals(problem: NetworkProblem) -> dict[str, np.ndarray]:
    """P(z_v | e) for every world variable, from pgmpy."""
    return PgmpyNetwork(problem).marginals()


def pgmpy_together_evsi(problem: NetworkProblem, actions: Sequence[str]) -> float:
    """The EVSI of several testimonies observed together, in ``joint`` semantics, from pgmpy."""
    named = chosen(problem, actions)
    if not named:
        return 0.0
    net = PgmpyNetwork(problem)
    index = [problem.sensing.index(s) for s in named]
    everything = [v.name for v in problem.world]
    n = [len(s.reports) for s in named]
    scores = np.zeros((int(np.prod(n)), len(problem.actions)))
    for v in everything:
        if np.any(problem.utilities[v]):
            table = net.joint([*(_report_node(i) for i in index), _world_node(v)])
            scores += table.reshape(-1, table.shape[-1]) @ problem.utilities[v].T
    gain = float(scores.max(axis=1).sum()) - net.baseline(everything, net.marginals())
    return 0.0 if values.is_round_off(gain, scale(problem, everything)) else gain


def pgmpy_evpi(problem: NetworkProblem, variables: Sequence[str] | None = None) -> float:
    """The joint EVPI on ``variables`` (default: all), each P(z_S, z_v | e) from pgmpy."""
    net = PgmpyNetwork(problem)
    everything = [v.name for v in problem.world]
    names = everything if variables is None else list(variables)
    shape = [len(problem.variable(n).states) for n in names]
    scores = np.zeros((int(np.prod(shape)), len(problem.actions)))
    for v in everything:
        table = problem.utilities[v]
        if not np.any(table):
            continue
        if v in names:
            scores += _with_own(net.joint([_world_node(n) for n in names]), names.index(v), table)
        else:
            joint = net.joint([*(_world_node(n) for n in names), _world_node(v)])
            scores += joint.reshape(-1, joint.shape[-1]) @ table.T
    return float(scores.max(axis=1).sum()) - net.baseline(everything, net.marginals())


def _with_own(marginal: np.ndarray, axis: int, table: np.ndarray) -> np.ndarray:
    """sum_z P(z_S) U_v(a, z_v) for v among S: the utility of v's own axis, weighted, flattened over S."""
    u = np.moveaxis(table, 1, 0)  # (q_v, p)
    shape = [1] * marginal.ndim + [table.shape[0]]
    shape[axis] = table.shape[1]
    return (marginal[..., None] * u.reshape(shape)).reshape(-1, table.shape[0])
