"""The engines by name: the protocol an engine keeps, and the registry ``--engine`` reads (no numpy).

An engine is an object with the methods of :class:`Engine`, registered under its
name with :func:`register`; :func:`sensorplan.influence.engines.choose` is the one
place that picks one for a problem.  Kept apart from the questions themselves so
that a command line can list the engines without loading the maths.
"""

from __future__ import annotations

import importlib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol, TypeAlias, runtime_checkable

if TYPE_CHECKING:
    import numpy as np

    from .sensing import SensingProblem, Valuation

#: Stacked tables a compiler already has: ``batches[v] = (indices into problem.sensing,
#: likelihoods of shape (k, n, q))``.  An engine may use them or ignore them.
Batches: TypeAlias = "Mapping[str, tuple[np.ndarray, np.ndarray]]"

#: ``auto`` picks ``fast`` for a network while its dense joint belief has at most
#: this many entries, and beyond, the fast engine's junction tree where it answers and
#: ``pgmpy`` for the rest.  Measured by ``benchmarks/run.py
#: --section engines`` on chains of binary variables with 10 requests: the dense
#: belief is 3.8x faster at 2**16 entries, even at 2**18, and 3x slower at 2**20.
AUTO_DENSE_LIMIT = 2**16

AUTO = "auto"


@runtime_checkable
class Engine(Protocol):
    """The questions an engine answers about a :class:`SensingProblem`, exactly.

    ``semantics`` is always given (``joint`` or ``paper``); every answer is given
    the problem's findings e.
    """

    name: str

    def beliefs(self, problem: SensingProblem) -> dict[str, np.ndarray]:
        """P(z_v | e) of every variable."""

    def posterior(self, problem: SensingProblem, variables: Sequence[str]) -> np.ndarray:
        """P(Z_S | e), the joint over ``variables``, axes in the order given."""

    def action_values(self, problem: SensingProblem) -> np.ndarray:
        """EU(a) of every actuator action (eq. 2.3)."""

    def report_probabilities(self, problem: SensingProblem, action: str) -> np.ndarray:
        """P(x | e) of every report of the sensory action ``action``."""

    def report_scores(self, problem: SensingProblem, action: str, semantics: str) -> np.ndarray:
        """sum_Z P(x_j, Z | e) U(a_k, Z) over the variables the semantics aims at, shape (n, p)."""

    def valuation(self, problem: SensingProblem, semantics: str, batches: Batches | None = None) -> Valuation:
        """Every sensory action's EVSI (eq. 4.2), EU informed and baseline, and cost."""

    def together_evsi(self, problem: SensingProblem, actions: Sequence[str]) -> float:
        """The EVSI of ``actions`` observed together, in ``joint`` semantics (sec. 4.4.1)."""

    def evpi(self, problem: SensingProblem, variables: Sequence[str]) -> float:
        """The value of knowing ``variables`` before acting, every utility summed (the ``paper`` semantics'
        EVPI is this one of a problem with fewer utilities: :func:`evpi`)."""


@dataclass(frozen=True)
class Choice:
    """The engine that answers for a problem, and why it was chosen."""

    engine: Engine
    reason: str

    @property
    def name(self) -> str:
        return self.engine.name


#: Registered engines: an instance, or where to import one from (``module:attribute``).
_REGISTRY: dict[str, "Engine | str"] = {
    "fast": "sensorplan.influence.fast_engine:ENGINE",
    "pgmpy": "sensorplan.influence.pgmpy_engine:ENGINE",
}


def register(engine: "Engine | str", name: str | None = None) -> None:
    """Register ``engine`` under its name (or ``name``), replacing one of that name.

    ``engine`` is an object with :class:`Engine`'s methods, or ``"module:attribute"``
    naming one, imported when it first answers.  Every command's ``--engine`` then
    takes the name.

    Examples
    --------
    >>> from sensorplan.influence.fast_engine import FastEngine
    >>> register(FastEngine(), "numpy")
    >>> "numpy" in names()
    True
    >>> unregister("numpy")
    """
    key = name if name is not None else getattr(engine, "name", None)
    if not isinstance(key, str) or not key.isidentifier() or key == AUTO:
        raise ValueError(f"an engine needs a name that is an identifier other than {AUTO!r}, got {key!r}")
    if not isinstance(engine, str) and not isinstance(engine, Engine):
        raise TypeError(f"engine {key!r} does not have the methods of an Engine")
    _REGISTRY[key] = engine


def unregister(name: str) -> None:
    """Remove the engine registered as ``name``; an unknown name is a ``ValueError``."""
    if name not in _REGISTRY:
        raise ValueError(f"no engine named {name!r} to unregister; the engines are {', '.join(_REGISTRY)}")
    del _REGISTRY[name]


def names() -> tuple[str, ...]:
    """The names ``--engine`` takes: ``auto`` and every registered engine."""
    return (AUTO, *_REGISTRY)


def engine(name: str) -> Engine:
    """The engine registered as ``name``, imported on first use; unknown names are a ``ValueError``."""
    found = _REGISTRY.get(name)
    if found is None:
        raise ValueError(f"no engine named {name!r}; the engines are {', '.join(names())}")
    if isinstance(found, str):
        module, _, attribute = found.partition(":")
        found = _REGISTRY[name] = getattr(importlib.import_module(module), attribute)
    return found
