"""Which engine answers: the fast numpy paths, or pgmpy's inference.

``fast`` is :func:`sensorplan.influence.sensing.valuation` for a problem of the
paper's structure (independent variables, each model about one) and the dense
posterior of :mod:`sensorplan.influence.world_network` for a network; ``pgmpy``
is :mod:`sensorplan.influence.pgmpy_engine` for either (a paper-structured
problem is turned into a network of roots first).  ``auto`` picks ``fast`` for
the paper's structure and ``pgmpy`` for a network.  Every answer says which
engine gave it.

Examples
--------
>>> from sensorplan.influence import examples
>>> p = examples.godfather_problem()
>>> resolve(Engine.AUTO, p).value
'fast'
>>> v, used = value_all(p, "paper", Engine.PGMPY)
>>> used.value, v.evsi.round(6).tolist()
('pgmpy', [39.2, 27.16])
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace
from enum import Enum
from typing import TypeAlias

import numpy as np

from . import sensing
from .sensing import Batches, SensingProblem, SensoryAction, Semantics, Valuation
from .world_network import (NetworkProblem, Testimony, as_network, marginals, network_action_values, network_evpi,
                            network_together_evsi, network_valuation)

#: A compiled sensing problem: the paper's structure, or a network of world variables.
Problem: TypeAlias = "SensingProblem | NetworkProblem"


class Engine(Enum):
    """The engine that computes values: chosen by structure, numpy, or pgmpy's inference."""

    AUTO = "auto"
    FAST = "fast"
    PGMPY = "pgmpy"


ENGINES: tuple[str, ...] = tuple(e.value for e in Engine)


def resolve(engine: Engine, problem: "Problem | bool") -> Engine:
    """The engine that will answer for ``problem``: ``auto`` is ``fast`` for the paper's structure.

    ``problem`` may be a bool instead: whether the task's variables form a network.
    """
    if engine is not Engine.AUTO:
        return engine
    networked = problem if isinstance(problem, bool) else not isinstance(problem, SensingProblem)
    return Engine.PGMPY if networked else Engine.FAST


def with_sensing(problem: Problem, actions: Sequence[SensoryAction | Testimony]) -> Problem:
    """``problem`` with ``actions`` as its sensory actions (of the kind its structure takes)."""
    if isinstance(problem, SensingProblem):
        if not all(isinstance(a, SensoryAction) for a in actions):
            raise ValueError("a problem of the paper's structure takes sensory actions about one variable")
        return replace(problem, sensing=tuple(a for a in actions if isinstance(a, SensoryAction)))
    return replace(problem, sensing=tuple(a if isinstance(a, Testimony)
                                          else Testimony(a.name, (a.variable,), a.reports, a.likelihood, a.costs)
                                          for a in actions))


def _network(problem: Problem) -> NetworkProblem:
    return problem if isinstance(problem, NetworkProblem) else as_network(problem)


def value_all(problem: Problem, semantics: Semantics = sensing.DEFAULT_SEMANTICS, engine: Engine = Engine.AUTO,
              batches: Batches | None = None) -> tuple[Valuation, Engine]:
    """Every sensory action of ``problem`` valued (EVSI, costs), and the engine that did it.

    Examples
    --------
    The Godfather's informants (sec. 2.6) through pgmpy, and by structure:

    >>> from sensorplan.influence import examples
    >>> v, used = value_all(examples.godfather_problem(), "paper", Engine.PGMPY)
    >>> used.value, v.evsi.round(6).tolist()
    ('pgmpy', [39.2, 27.16])
    >>> value_all(examples.godfather_problem())[1].value
    'fast'
    """
    used = resolve(engine, problem)
    if used is Engine.PGMPY:
        from .pgmpy_engine import pgmpy_valuation

        return pgmpy_valuation(_network(problem), semantics), used
    if isinstance(problem, SensingProblem):
        return sensing.valuation(problem, semantics, batches), used
    return network_valuation(problem, semantics), used


def beliefs(problem: Problem, engine: Engine = Engine.AUTO) -> dict[str, np.ndarray]:
    """P(z_v | e) of every world variable, by ``engine``."""
    used = resolve(engine, problem)
    if isinstance(problem, SensingProblem) and used is Engine.FAST:
        return {v.name: v.prior for v in problem.variables}
    if used is Engine.PGMPY:
        from .pgmpy_engine import pgmpy_marginals

        return pgmpy_marginals(_network(problem))
    return marginals(_network(problem))


def together(problem: Problem, actions: Sequence[str], engine: Engine = Engine.AUTO) -> float:
    """The EVSI of several sensory actions observed together, in ``joint`` semantics, by ``engine``."""
    used = resolve(engine, problem)
    if used is Engine.PGMPY:
        from .pgmpy_engine import pgmpy_together_evsi

        return pgmpy_together_evsi(_network(problem), actions)
    if isinstance(problem, SensingProblem):
        return sensing.together_evsi(problem, actions)
    return network_together_evsi(problem, actions)


def action_values(problem: Problem) -> np.ndarray:
    """EU(a) for every actuator action under the current beliefs (eq. 2.3)."""
    if isinstance(problem, SensingProblem):
        return sensing.action_values(problem)
    return network_action_values(problem)


def uninformed(problem: Problem) -> tuple[str, float]:
    """The action taken now and its value EU(A_0) (eq. 3.4); ties to the first action."""
    expected = action_values(problem)
    best = int(np.argmax(expected))
    return problem.actions[best], float(expected[best])


def evpi(problem: Problem, variables: Sequence[str] | None = None, semantics: Semantics = sensing.DEFAULT_SEMANTICS,
         engine: Engine = Engine.AUTO) -> float:
    """The EVPI on ``variables`` (default all) in ``semantics``, by ``engine`` (cf. :func:`sensing.evpi`)."""
    used = resolve(engine, problem)
    if used is Engine.PGMPY and semantics == "joint":
        from .pgmpy_engine import pgmpy_evpi

        return pgmpy_evpi(_network(problem), variables)
    if isinstance(problem, SensingProblem):
        return sensing.evpi(problem, variables, semantics)
    return network_evpi(problem, variables, semantics)
