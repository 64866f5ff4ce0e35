"""A third engine, by brute-force enumeration of every joint state: the oracle the other engines are held to.

It is one file and one call (:func:`register_oracle`), and every command's
``--engine oracle`` then takes it: the proof that an engine plugs in without
changing the system.  Plain Python loops over ``itertools.product``, no
vectorisation shared with the ``fast`` engine, and no pgmpy.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence

import numpy as np

from sensorplan.influence import engines
from sensorplan.influence.sensing import SensingProblem, Valuation


def _joint(problem: SensingProblem) -> list[tuple[dict[str, int], float]]:
    """Every joint state of the variables with its probability given the findings."""
    names = [v.name for v in problem.variables]
    rows = []
    for combo in itertools.product(*(range(len(v.states)) for v in problem.variables)):
        state = dict(zip(names, combo))
        p = 1.0
        for v in problem.variables:
            p *= float(v.cpt[(state[v.name], *(state[q] for q in v.parents))])
        for f in problem.findings:
            p *= float(f.likelihood[tuple(state[n] for n in f.variables)])
        rows.append((state, p))
    total = sum(p for _, p in rows)
    if not total > 0:
        raise ValueError("the reports taken in are impossible together under the task's network")
    return [(state, p / total) for state, p in rows]


def _utility(problem: SensingProblem, k: int, state: dict[str, int], aim: Sequence[str]) -> float:
    return sum(float(problem.utilities[v][k, state[v]]) for v in aim)


class OracleEngine:
    """Exact answers by enumerating every joint state of the world."""

    name = "oracle"

    def beliefs(self, problem: SensingProblem) -> dict[str, np.ndarray]:
        out = {v.name: np.zeros(len(v.states)) for v in problem.variables}
        for state, p in _joint(problem):
            for name, i in state.items():
                out[name][i] += p
        return out

    def posterior(self, problem: SensingProblem, variables: Sequence[str]) -> np.ndarray:
        out = np.zeros(tuple(len(problem.variable(n).states) for n in variables))
        for state, p in _joint(problem):
            out[tuple(state[n] for n in variables)] += p
        return out

    def action_values(self, problem: SensingProblem) -> np.ndarray:
        everything = [v.name for v in problem.variables]
        return np.array([sum(p * _utility(problem, k, state, everything) for state, p in _joint(problem))
                         for k in range(len(problem.actions))])

    def report_probabilities(self, problem: SensingProblem, action: str) -> np.ndarray:
        s = problem.sensory_action(action)
        out = np.zeros(len(s.reports))
        for state, p in _joint(problem):
            for j in range(len(s.reports)):
                out[j] += p * float(s.likelihood[(j, *(state[n] for n in s.variables))])
        return out

    def report_scores(self, problem: SensingProblem, action: str, semantics: str) -> np.ndarray:
        s = problem.sensory_action(action)
        aim = problem.aim(s, semantics)
        out = np.zeros((len(s.reports), len(problem.actions)))
        for state, p in _joint(problem):
            for j in range(len(s.reports)):
                px = p * float(s.likelihood[(j, *(state[n] for n in s.variables))])
                for k in range(len(problem.actions)):
                    out[j, k] += px * _utility(problem, k, state, aim)
        return out

    def valuation(self, problem: SensingProblem, semantics: str, batches=None) -> Valuation:
        marginals = self.beliefs(problem)
        return engines.valuation_by_scores(problem, semantics, marginals,
                                           lambda i: self.report_scores(problem, problem.sensing[i].name, semantics))

    def together_evsi(self, problem: SensingProblem, actions: Sequence[str]) -> float:
        named = [problem.sensory_action(a) for a in actions]
        everything = [v.name for v in problem.variables]
        joint = _joint(problem)
        informed = 0.0
        for reports in itertools.product(*(range(len(s.reports)) for s in named)):
            scores = [0.0] * len(problem.actions)
            for state, p in joint:
                px = p
                for s, j in zip(named, reports):
                    px *= float(s.likelihood[(j, *(state[n] for n in s.variables))])
                for k in range(len(problem.actions)):
                    scores[k] += px * _utility(problem, k, state, everything)
            informed += max(scores)
        return informed - float(np.max(self.action_values(problem)))

    def evpi(self, problem: SensingProblem, variables: Sequence[str]) -> float:
        everything = [v.name for v in problem.variables]
        groups: dict[tuple[int, ...], list[float]] = {}
        for state, p in _joint(problem):
            row = groups.setdefault(tuple(state[n] for n in variables), [0.0] * len(problem.actions))
            for k in range(len(problem.actions)):
                row[k] += p * _utility(problem, k, state, everything)
        return sum(max(r) for r in groups.values()) - float(np.max(self.action_values(problem)))


def register_oracle() -> None:
    """Register the oracle as ``--engine oracle``."""
    engines.register(OracleEngine())
