"""A model's table per bin cell, as the planner is given it: its entries written as expressions.

A learned table is one table P(x | z) per cell of the binned state variables; an
entry is then one expression that reads them (``0.81 if uncertainty <= 0.2 else
(0.35)``), the form ``sensorplan learn -o`` writes and ``--learn`` plans with
(:func:`with_learned`).
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from .bins import Bins

if TYPE_CHECKING:
    from sensorplan.descriptions.loader import Descriptions

    from .learner import ModelShape


@dataclass(frozen=True)
class ModelTable:
    """A model's table: ``values[x, z_1, ..., z_k, b_1, ..., b_m]`` = P(x | z, bins)."""

    shape: "ModelShape"
    bins: tuple[Bins, ...]
    values: np.ndarray


def number(p: float) -> str:
    """A probability in full (``repr``): read back, it is the same float."""
    return repr(float(p))


def entry_source(table: ModelTable, x: int, z: tuple[int, ...]) -> str:
    """The entry P(x | z) over the bins, as nested conditionals (the last bin of each variable is the else)."""
    bins = table.bins

    def over(level: int, chosen: tuple[int, ...]) -> str:
        if level == len(bins):
            return number(table.values[(x, *z, *chosen)])
        b = bins[level]
        text = over(level + 1, (*chosen, b.count - 1))
        for k in range(b.count - 2, -1, -1):
            inner = over(level + 1, (*chosen, k))
            inner = inner if level + 1 == len(bins) else f"({inner})"  # a conditional inside one is bracketed
            text = f"{inner} if {b.variable} <= {b.edges[k]!r} else ({text})"
        return text

    return over(0, ())


def sources(table: ModelTable) -> dict[tuple[str, ...], str]:
    """Every entry's expression, by (report, state of each variable) as the model's ``probs`` keys it."""
    s = table.shape
    return {(report, *(states[k] for states, k in zip(s.states, z))): entry_source(table, x, z)
            for z in itertools.product(*(range(len(states)) for states in s.states))
            for x, report in enumerate(s.reports)}


def with_learned(descriptions: "Descriptions", tables: Sequence[ModelTable]) -> "Descriptions":
    """``descriptions`` with these models' tables in place of the files' (the files and digest unchanged).

    Examples
    --------
    >>> from sensorplan.descriptions import load_library
    >>> from sensorplan.learning.learner import ModelShape
    >>> d = load_library("lottery")
    >>> shape = ModelShape("perfect", ("says_good", "says_bad"), ("mood",), (("mood_good", "mood_bad"),))
    >>> learned = with_learned(d, [ModelTable(shape, (), np.array([[0.9, 0.2], [0.1, 0.8]]))])
    >>> learned.models["perfect"].probs[("says_bad", "mood_bad")].evaluate({})
    0.8
    """
    from sensorplan.descriptions.replaced import with_tables

    return with_tables(descriptions, {t.shape.model: sources(t) for t in tables})
