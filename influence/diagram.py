"""Influence diagrams: a chance network, decisions taken in order, additive utilities.

An :class:`InfluenceDiagram` is the decision problem of chapters 2-3 in its compact
form.  Its chance part is a :class:`~sensorplan.influence.network.ChanceNetwork`
(pgmpy underneath); its decisions are taken in the order given, each after
observing the chance variables it lists (no forgetting: a later decision also
knows everything an earlier one knew and what was chosen); its utility is the sum
of its utility tables.

Example: fig. 2.2, NN's choice between two lotteries.

>>> import numpy as np
>>> z = ChanceVariable("z", ("z1", "z2"), ("lottery",), np.array([[0.5, 0.4], [0.5, 0.6]]))
>>> d = InfluenceDiagram(
...     chance=[z],
...     decisions=[Decision("lottery", ("a1", "a2"))],
...     utilities=[UtilityTable("prize", ("lottery", "z"), np.array([[100, 20], [500, 10]]))],
... )
>>> d.temporal_order()
[('decision', 'lottery'), ('chance', 'z')]
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from .network import ChanceNetwork, ChanceVariable


@dataclass(frozen=True)
class Decision:
    """A decision variable: its actions and the chance variables observed before it."""

    name: str
    actions: tuple[str, ...]
    observes: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        object.__setattr__(self, "actions", tuple(self.actions))
        object.__setattr__(self, "observes", tuple(self.observes))
        if len(self.actions) < 1 or len(set(self.actions)) != len(self.actions):
            raise ValueError(f"decision {self.name!r}: actions must be distinct and non-empty")


@dataclass(frozen=True)
class UtilityTable:
    """One additive term of the utility: ``table[i, j, ...]`` over ``parents``.

    Parents are decisions and chance variables, one axis each, in order.
    """

    name: str
    parents: tuple[str, ...]
    table: np.ndarray = field(repr=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "parents", tuple(self.parents))
        object.__setattr__(self, "table", np.asarray(self.table, dtype=float))
        if self.table.ndim != len(self.parents):
            raise ValueError(f"utility {self.name!r}: table needs one axis per parent {self.parents}")
        if not np.all(np.isfinite(self.table)):
            raise ValueError(f"utility {self.name!r}: utilities must be finite")


class InfluenceDiagram:
    """Chance variables, decisions in temporal order and additive utility tables.

    The diagram is validated once here (the boundary): names, table shapes, and
    that nothing a decision observes can be influenced by that decision or a later
    one.
    """

    def __init__(
        self,
        chance: Sequence[ChanceVariable],
        decisions: Sequence[Decision],
        utilities: Sequence[UtilityTable],
    ) -> None:
        self.decisions: tuple[Decision, ...] = tuple(decisions)
        self.utilities: tuple[UtilityTable, ...] = tuple(utilities)
        names = [d.name for d in self.decisions]
        if len(set(names)) != len(names):
            raise ValueError("decision names must be unique")
        self.network = ChanceNetwork(chance, {d.name: d.actions for d in self.decisions})
        if not self.utilities:
            raise ValueError("an influence diagram needs at least one utility table")
        for u in self.utilities:
            for p in u.parents:
                if p not in self.network:
                    raise ValueError(f"utility {u.name!r}: unknown parent {p!r}")
            expected = tuple(self.network.card(p) for p in u.parents)
            if u.table.shape != expected:
                raise ValueError(f"utility {u.name!r}: table shape {u.table.shape}, expected {expected}")
        self._check_information()

    def _check_information(self) -> None:
        later_influence: set[str] = set()
        for d in reversed(self.decisions):
            later_influence |= self.network.descendants(d.name)
            for x in d.observes:
                if x not in self.network.variables:
                    raise ValueError(f"decision {d.name!r} observes unknown chance variable {x!r}")
                if x in later_influence:
                    raise ValueError(
                        f"decision {d.name!r} observes {x!r}, which it or a later decision influences"
                    )

    # -- derived views -------------------------------------------------------------
    @property
    def chance_variables(self) -> tuple[str, ...]:
        return self.network.variables

    def states(self, name: str) -> tuple[str, ...]:
        """States of a chance variable or actions of a decision."""
        return self.network.states(name)

    def decision(self, name: str) -> Decision:
        for d in self.decisions:
            if d.name == name:
                return d
        raise KeyError(name)

    def information_sets(self) -> list[tuple[str, ...]]:
        """The chance variables first known before each decision, then the rest.

        ``result[k]`` are those observed just before decision k (and not earlier);
        the last entry holds the variables never observed.  This is the temporal
        order of the decision tree of the diagram.
        """
        seen: set[str] = set()
        groups: list[tuple[str, ...]] = []
        for d in self.decisions:
            new = tuple(v for v in self.chance_variables if v in d.observes and v not in seen)
            seen.update(new)
            groups.append(new)
        groups.append(tuple(v for v in self.chance_variables if v not in seen))
        return groups

    def temporal_order(self) -> list[tuple[str, str]]:
        """``(kind, name)`` pairs from the root of the decision tree to its leaves."""
        order: list[tuple[str, str]] = []
        groups = self.information_sets()
        for d, group in zip(self.decisions, groups):
            order += [("chance", v) for v in group]
            order.append(("decision", d.name))
        order += [("chance", v) for v in groups[-1]]
        return order

    def utility_array(self) -> np.ndarray:
        """The total utility over (decisions..., chance variables...), the joint's axes."""
        names = [d.name for d in self.decisions] + list(self.chance_variables)
        shape = tuple(self.network.card(n) for n in names)
        total = np.zeros(shape)
        for u in self.utilities:
            order = sorted(range(len(u.parents)), key=lambda i: names.index(u.parents[i]))
            table = np.transpose(u.table, order)
            present = {u.parents[i] for i in order}
            view = table.reshape(tuple(shape[i] if n in present else 1 for i, n in enumerate(names)))
            total = total + view
        return total

    def joint_array(self) -> np.ndarray:
        """P(chance variables | decisions) over (decisions..., chance variables...)."""
        return self.network.joint()

    # -- variations ----------------------------------------------------------------
    def with_observation(
        self, variables: Sequence[str], before: str | None = None, extra: Sequence[ChanceVariable] = ()
    ) -> "InfluenceDiagram":
        """A copy in which decision ``before`` (default: the first) also observes ``variables``.

        ``extra`` adds new chance variables first (an observation that is not yet in
        the diagram, such as a sensor report).
        """
        target = before if before is not None else self.decisions[0].name
        self.decision(target)
        decisions = []
        reached = False
        for d in self.decisions:
            reached = reached or d.name == target
            if reached:
                d = Decision(d.name, d.actions, tuple(dict.fromkeys((*d.observes, *variables))))
            decisions.append(d)
        chance = [self.network.variable(v) for v in self.chance_variables] + list(extra)
        return InfluenceDiagram(chance, decisions, self.utilities)
