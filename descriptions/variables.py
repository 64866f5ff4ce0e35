"""Grouping a task's flat world states into variables (docs/architecture.md, "Semantics"; sec. 6.3).

The paper lists a task's world states flat (``pos_cor pos_wrong door_open
door_closed``).  Each module model's ``world_states`` set names one variable's
values, so the states group by the models that speak of them: the door task has
``pos`` = {pos_cor, pos_wrong} and ``door`` = {door_open, door_closed}.  States no
model speaks of form one more variable together.  Two models whose sets overlap
without being equal cannot both be one variable's values, and are refused.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass, field

from .errors import Problem, listing
from .model import ModuleModel, Task


@dataclass(frozen=True)
class Variable:
    """A world-state variable: its name and its states in the task's order."""

    name: str
    states: tuple[str, ...]


@dataclass(frozen=True)
class Grouping:
    """A task's variables, and the problems found while grouping its states."""

    variables: tuple[Variable, ...]
    problems: list[Problem] = field(default_factory=list)
    #: World state -> its variable, made at construction.
    by_state: dict[str, Variable] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "by_state", {z: v for v in self.variables for z in v.states})

    def variable_of(self, state: str) -> Variable:
        return self.by_state[state]


def variable_name(states: Sequence[str]) -> str:
    """The states' common prefix without its trailing '_' (``door_open door_closed`` -> ``door``),
    or the states joined by ``_or_`` when they share none."""
    prefix = os.path.commonprefix(list(states)).rstrip("_")
    if len(states) > 1 and prefix and all(s != prefix for s in states):
        return prefix
    return "_or_".join(states)


def group_states(task: Task, models: Sequence[ModuleModel]) -> Grouping:
    """The variables of ``task`` given the module models that serve it."""
    order = {z: i for i, z in enumerate(task.state_names())}
    sets: list[tuple[frozenset[str], ModuleModel]] = []
    known: set[frozenset[str]] = set()
    owner: dict[str, int] = {}  # world state -> index in sets of the group it is in
    problems: list[Problem] = []
    for m in models:
        s = frozenset(z for z in m.state_names() if z in order)
        if not s or s in known:
            continue
        clash = min((owner[z] for z in s if z in owner), default=None)
        if clash is not None:
            other, om = sets[clash]
            problems.append(Problem(m.world_states[0].where, (
                f"mmodel '{m.name}' groups world states {{{listing(sorted(s, key=order.__getitem__))}}} but mmodel "
                f"'{om.name}' groups {{{listing(sorted(other, key=order.__getitem__))}}}; each model's world_states "
                "must be all the values of one variable, so these must be equal or disjoint")))
            continue
        known.add(s)
        owner.update((z, len(sets)) for z in s)
        sets.append((s, m))
    groups = [tuple(sorted(s, key=order.__getitem__)) for s, _ in sets]
    rest = tuple(z for z in task.state_names() if z not in owner)
    if rest:
        groups.append(rest)
    groups.sort(key=lambda g: order[g[0]])
    taken = {m.name for m in models}
    variables = []
    for g in groups:
        name = variable_name(g)
        while name in taken or name in order:
            name += "_state"
        taken.add(name)
        variables.append(Variable(name, g))
    return Grouping(tuple(variables), problems)
