"""A discrete chance variable and its conditional probability table, in numpy alone.

The building block of the influence diagrams (:mod:`sensorplan.influence.diagram`)
and of the sensing problems (:mod:`sensorplan.influence.sensing`); kept apart
from the pgmpy adapter so that what needs only the tables never imports pgmpy.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from .values import PROBABILITY_TOLERANCE, normalised


@dataclass(frozen=True)
class ChanceVariable:
    """A discrete chance variable with its conditional probability table.

    ``cpt[x, p1, p2, ...]`` is P(variable = x | parent_1 = p1, parent_2 = p2, ...):
    axis 0 is the variable itself, then one axis per parent in ``parents`` order
    (pgmpy's layout, and the layout of the paper's tables 2.1, B.1, C.1 and D.1,
    whose rows are reports and whose columns are world states).
    """

    name: str
    states: tuple[str, ...]
    parents: tuple[str, ...]
    cpt: np.ndarray = field(repr=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "states", tuple(self.states))
        object.__setattr__(self, "parents", tuple(self.parents))
        object.__setattr__(self, "cpt", np.asarray(self.cpt, dtype=float))
        if len(self.states) < 1 or len(set(self.states)) != len(self.states):
            raise ValueError(f"variable {self.name!r}: states must be distinct and non-empty")
        if self.name in self.parents or len(set(self.parents)) != len(self.parents):
            raise ValueError(f"variable {self.name!r}: parents must be distinct and not itself")
        if self.cpt.ndim != 1 + len(self.parents) or self.cpt.shape[0] != len(self.states):
            raise ValueError(
                f"variable {self.name!r}: table of shape {self.cpt.shape} does not have "
                f"{len(self.states)} rows and one axis per parent {self.parents}"
            )
        if not np.all(np.isfinite(self.cpt)):
            raise ValueError(f"variable {self.name!r}: the {'prior' if not self.parents else 'table'} has a NaN "
                             "or infinite entry")
        low = float(self.cpt.min()) if self.cpt.size else 0.0
        if low < -PROBABILITY_TOLERANCE:
            raise ValueError(f"variable {self.name!r}: probabilities must be >= 0")
        columns = self.cpt.sum(axis=0)
        off = float(np.abs(columns - 1.0).max()) if np.size(columns) else 0.0
        if off > PROBABILITY_TOLERANCE:
            raise ValueError(
                f"variable {self.name!r}: P({self.name} | parents) does not sum to 1 "
                f"(sums {np.unique(np.round(columns, 12)).tolist()})"
            )
        if off or low < 0.0:  # within the tolerance, not exact: renormalised, once, here
            object.__setattr__(self, "cpt", normalised(self.cpt))

    @classmethod
    def root(cls, name: str, states, prior) -> "ChanceVariable":
        """A variable with no parents: its table is its prior P(z)."""
        return cls(name, tuple(states), (), prior)

    @property
    def prior(self) -> np.ndarray:
        """P(z) of a variable with no parents (a ``ValueError`` for one with parents)."""
        if self.parents:
            raise ValueError(f"variable {self.name!r} has parents {self.parents}; its table is P(z | parents)")
        return self.cpt

    @property
    def card(self) -> int:
        """The number of states."""
        return len(self.states)


#: A network's structure: each variable's name, number of states and parents, in order.  What a junction
#: tree and a dense product's plan depend on, not the tables' numbers.
Structure = tuple[tuple[str, int, tuple[str, ...]], ...]


def structure(variables: Sequence[ChanceVariable]) -> Structure:
    """The :data:`Structure` of a network of ``variables``.

    >>> rain = ChanceVariable.root("rain", ("yes", "no"), np.array([0.2, 0.8]))
    >>> structure((rain, ChanceVariable("wet", ("yes", "no"), ("rain",), np.eye(2))))
    (('rain', 2, ()), ('wet', 2, ('rain',)))
    """
    return tuple((v.name, len(v.states), v.parents) for v in variables)
