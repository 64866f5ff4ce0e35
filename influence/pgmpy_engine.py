"""The ``pgmpy`` engine: every answer from pgmpy's variable elimination (registered in
:mod:`sensorplan.influence.engines`).

One pgmpy ``DiscreteBayesianNetwork`` per problem: the world variables with their
tables, one report node per sensory action (its parents the variables it speaks
of), and one node per set of variables the findings speak of (their likelihoods
multiplied, :func:`merged_findings`), observed, whose table is that likelihood
(P(seen | z) and 1 - P(seen | z)), so that evidence on it multiplies the belief by
the likelihood of the report taken in.  pgmpy's ``VariableElimination`` then
supplies, for every sensory action i and utility variable v, the joint
P(x_i, z_v | e): with an additive utility that is all the EVSI needs,

    EVSI_i = sum_x max_a sum_v sum_z P(x, z_v | e) U_v(a, z_v) - max_a sum_v sum_z P(z_v | e) U_v(a, z_v)

and no query ever conditions on a report of probability zero.

Example, the Godfather's mood (sec. 2.6):

>>> from sensorplan.influence import examples
>>> ENGINE.valuation(examples.godfather_problem(), "joint").evsi.round(6).tolist()
[39.2, 27.16]
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence

import numpy as np

from . import values
from .engines import Batches, valuation_by_scores
from .limits import check_size
from .sensing import Finding, SensingProblem, Valuation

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


class PgmpyNetwork:
    """A :class:`SensingProblem`'s pgmpy network and its variable-elimination engine.

    Node names are prefixed (``world:door``, ``report:0``, ``finding:0``) so that no
    request label or variable name can clash with another.
    """

    def __init__(self, problem: SensingProblem) -> None:
        self.problem = problem
        model = DiscreteBayesianNetwork()
        cpds = []
        for v in problem.variables:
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
        """P(z_v | e) for every world variable, one elimination each: pgmpy's query of several variables at
        once (``joint=False`` too) contracts their joint first, which for a network of dozens of variables
        would not fit in memory."""
        out = {}
        for v in self.problem.variables:
            factor = self.inference.query([_world_node(v.name)], evidence=self.evidence or None,
                                          show_progress=False)
            out[v.name] = np.asarray(factor.values)
        return out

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


class PgmpyEngine:
    """Every answer from pgmpy's ``VariableElimination`` on the problem's ``DiscreteBayesianNetwork``."""

    name = "pgmpy"

    def _net(self, problem: SensingProblem) -> PgmpyNetwork:
        net = PgmpyNetwork(problem)
        if net.findings and not _possible(net):
            raise ValueError("the reports taken in are impossible together under the task's network")
        return net

    def beliefs(self, problem: SensingProblem) -> dict[str, np.ndarray]:
        return self._net(problem).marginals()

    def posterior(self, problem: SensingProblem, variables: Sequence[str]) -> np.ndarray:
        if not variables:
            return np.ones(())
        return self._net(problem).joint([_world_node(n) for n in variables])

    def action_values(self, problem: SensingProblem) -> np.ndarray:
        marginals = self.beliefs(problem)
        return sum((problem.utilities[v] @ p for v, p in marginals.items()), start=np.zeros(len(problem.actions)))

    def report_probabilities(self, problem: SensingProblem, action: str) -> np.ndarray:
        i = problem.sensing.index(problem.sensory_action(action))
        return self._net(problem).joint([_report_node(i)])

    def report_scores(self, problem: SensingProblem, action: str, semantics: str) -> np.ndarray:
        s = problem.sensory_action(action)
        return self._net(problem).report_scores(problem.sensing.index(s), problem.aim(s, semantics))

    def valuation(self, problem: SensingProblem, semantics: str, batches: Batches | None = None) -> Valuation:
        net = self._net(problem)
        return valuation_by_scores(problem, semantics, net.marginals() if problem.sensing else {},
                                   lambda i: net.report_scores(i, problem.aim(problem.sensing[i], semantics)))

    def together_evsi(self, problem: SensingProblem, actions: Sequence[str]) -> float:
        named = [problem.sensory_action(a) for a in actions]
        net = self._net(problem)
        index = [problem.sensing.index(s) for s in named]
        everything = [v.name for v in problem.variables]
        n = [len(s.reports) for s in named]
        scores = np.zeros((int(np.prod(n)), len(problem.actions)))
        for v in everything:
            if np.any(problem.utilities[v]):
                table = net.joint([*(_report_node(i) for i in index), _world_node(v)])
                scores += table.reshape(-1, table.shape[-1]) @ problem.utilities[v].T
        gain = float(scores.max(axis=1).sum()) - net.baseline(everything, net.marginals())
        return 0.0 if values.is_round_off(gain, problem.utility_scale()) else gain

    def evpi(self, problem: SensingProblem, variables: Sequence[str]) -> float:
        net = self._net(problem)
        names = list(variables)
        everything = [v.name for v in problem.variables]
        aimed = [v for v in everything if np.any(problem.utilities[v])]
        if set(aimed) <= set(names):  # knowing what the utility depends on, the rest is worth nothing more
            names = [n for n in names if n in aimed]
        shape = [len(problem.variable(n).states) for n in names]
        check_size("the EVPI's joint belief", names, int(np.prod(shape)) * len(problem.actions))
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


def _possible(net: PgmpyNetwork) -> bool:
    """Whether the findings have a positive probability together."""
    nodes = list(net.evidence)
    factor = net.inference.query(nodes, joint=True, show_progress=False)
    index = tuple(factor.state_names[n].index(SEEN) for n in factor.variables)
    return bool(factor.values[index] > 0)


def _with_own(marginal: np.ndarray, axis: int, table: np.ndarray) -> np.ndarray:
    """sum_z P(z_S) U_v(a, z_v) for v among S: the utility of v's own axis, weighted, flattened over S."""
    u = np.moveaxis(table, 1, 0)  # (q_v, p)
    shape = [1] * marginal.ndim + [table.shape[0]]
    shape[axis] = table.shape[1]
    return (marginal[..., None] * u.reshape(shape)).reshape(-1, table.shape[0])


#: The registered instance.
ENGINE = PgmpyEngine()
