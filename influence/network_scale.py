"""``auto``'s engine for a network beyond the dense limit: each question to the engine that answers it fastest.

Beyond :data:`~sensorplan.influence.registry.AUTO_DENSE_LIMIT` entries the ``fast``
engine has no dense joint, but its junction tree (:mod:`.junction`) still gives
every variable's posterior, EU(a) of every action, and, for a utility on one
hypothesis H, the value of observing any variable and the EVPI, in either semantics
(one calibration for all of them, sec. 3.3, eq. 4.2).  Everything else (a report's probabilities and
scores, requests together, a utility on several variables) goes to ``pgmpy``, which
is imported only when one such question comes.  Both are exact, so the answers are
the same as either engine's alone.

Examples
--------
>>> import numpy as np
>>> from sensorplan.influence.sensing import ChanceVariable, SensingProblem, SensoryAction
>>> chain = [ChanceVariable.root("v0", ("a", "b"), np.array([0.5, 0.5]))] + [
...     ChanceVariable(f"v{i}", ("a", "b"), (f"v{i - 1}",), np.array([[0.9, 0.2], [0.1, 0.8]])) for i in range(1, 17)]
>>> see = SensoryAction("see", ("v16",), ("a", "b"), np.eye(2))
>>> problem = SensingProblem(tuple(chain), ("go", "stay"), {"v0": np.array([[1.0, -1.0], [0.0, 0.0]])}, (see,))
>>> from sensorplan.influence.engines import engine
>>> NetworkScale().valuation(problem, "joint").evsi.round(6).tolist()
[0.001662]
>>> engine("pgmpy").valuation(problem, "joint").evsi.round(6).tolist()
[0.001662]
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from . import fast_engine
from .registry import Batches, Engine, engine
from .sensing import SensingProblem, Valuation


class NetworkScale:
    """The ``fast`` engine's junction tree where it answers beyond the dense limit, ``pgmpy`` elsewhere."""

    name = "fast+pgmpy"

    def __init__(self) -> None:
        self.fast = fast_engine.FastEngine()

    @staticmethod
    def _pgmpy() -> Engine:
        return engine("pgmpy")

    def beliefs(self, problem: SensingProblem) -> dict[str, np.ndarray]:
        return self.fast.beliefs(problem)

    def posterior(self, problem: SensingProblem, variables: Sequence[str]) -> np.ndarray:
        if len(variables) == 1:
            return self.fast.posterior(problem, variables)
        return self._pgmpy().posterior(problem, variables)

    def action_values(self, problem: SensingProblem) -> np.ndarray:
        return self.fast.action_values(problem)

    def report_probabilities(self, problem: SensingProblem, action: str) -> np.ndarray:
        return self._pgmpy().report_probabilities(problem, action)

    def report_scores(self, problem: SensingProblem, action: str, semantics: str) -> np.ndarray:
        return self._pgmpy().report_scores(problem, action, semantics)

    def valuation(self, problem: SensingProblem, semantics: str, batches: Batches | None = None) -> Valuation:
        if fast_engine.values_at_network_scale(problem):
            return self.fast.valuation(problem, semantics, batches)
        return self._pgmpy().valuation(problem, semantics, batches)

    def together_evsi(self, problem: SensingProblem, actions: Sequence[str]) -> float:
        return self._pgmpy().together_evsi(problem, actions)

    def evpi(self, problem: SensingProblem, variables: Sequence[str]) -> float:
        if fast_engine.evpi_at_network_scale(problem, variables):
            return self.fast.evpi(problem, variables)
        return self._pgmpy().evpi(problem, variables)
