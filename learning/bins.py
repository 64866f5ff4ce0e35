"""Bins of a state variable (``--bins uncertainty=0.2,0.6``): a learned table's entries per bin.

A model's table may read state variables (the door finder's P(pos_ok | pos_wrong)
grows with the uncertainty, fig. B.4); a table learned from runs is then one table
per bin of each binned variable.  Bin k holds the values v with
``edges[k-1] < v <= edges[k]`` (the first from minus infinity, the last to plus
infinity), as the written table reads it: ``a if uncertainty <= 0.2 else (...)``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

#: The most bin cells (the product of every binned variable's bins) a table is learned over: each cell's prior
#: table is read from the files, one compilation each.
MAX_CELLS = 4096


@dataclass(frozen=True)
class Bins:
    """A state variable's bin edges, increasing and finite.

    Examples
    --------
    >>> b = Bins.parse("uncertainty=0.2,0.6")
    >>> b.count, b.index(np.array([0.1, 0.2, 0.5, 3.0])).tolist()
    (3, [0, 0, 1, 2])
    >>> b.label(0), b.label(2)
    ('uncertainty <= 0.2', 'uncertainty > 0.6')
    """

    variable: str
    edges: tuple[float, ...]

    def __post_init__(self) -> None:
        if not self.edges:
            raise ValueError(f"{self.variable}: give at least one edge")
        if not all(math.isfinite(e) for e in self.edges):
            raise ValueError(f"{self.variable}: every edge must be a finite number")
        if any(b <= a for a, b in zip(self.edges, self.edges[1:])):
            raise ValueError(f"{self.variable}: the edges must increase")

    @classmethod
    def parse(cls, text: str) -> "Bins":
        """``VAR=E1,E2,...``; a ``ValueError`` says what is wrong."""
        name, sep, rest = text.partition("=")
        name = name.strip()
        if not sep or not name:
            raise ValueError(f"{text!r} is not VAR=EDGES (e.g. uncertainty=0.2,0.6)")
        edges = []
        for part in rest.split(","):
            try:
                edges.append(float(part))
            except ValueError:
                raise ValueError(f"{name}: {part.strip()!r} is not a number") from None
        return cls(name, tuple(edges))

    def to_json(self) -> dict:
        """The bins as a study's description and a learning state file keep them."""
        return {"variable": self.variable, "edges": list(self.edges)}

    @property
    def count(self) -> int:
        return len(self.edges) + 1

    def index(self, values: np.ndarray) -> np.ndarray:
        """Each value's bin."""
        return np.searchsorted(np.array(self.edges), values, side="left")

    def label(self, k: int) -> str:
        """Bin k as a condition."""
        if k == 0:
            return f"{self.variable} <= {self.edges[0]:g}"
        if k == len(self.edges):
            return f"{self.variable} > {self.edges[-1]:g}"
        return f"{self.edges[k - 1]:g} < {self.variable} <= {self.edges[k]:g}"

    def middle(self, k: int) -> float:
        """Where bin k's prior table is read when it has no data: its middle, or an open bin's edge."""
        if k == 0:
            return self.edges[0]
        if k == len(self.edges):
            return self.edges[-1]
        return (self.edges[k - 1] + self.edges[k]) / 2


def check_bins(bins: "Sequence[Bins]") -> None:
    """At most :data:`MAX_CELLS` cells over all the binned variables; a ``ValueError`` says how many."""
    cells = math.prod(b.count for b in bins)
    if cells > MAX_CELLS:
        raise ValueError(f"{cells} bin cells over {', '.join(b.variable for b in bins)}; at most {MAX_CELLS} (fewer "
                         "edges)")
