"""Grouping a task's flat world states into variables (DESIGN.md, sec. 6.3).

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

from .errors import Problem
from .model import ModuleModel, Task


@dataclass(frozen=True)
class Variable:
    """A world-state variable: its name and its states in the task's order."""

    name: str
    states: tuple[str, ...]


@dataclass(frozen=True)
class Grouping:
    variables: tuple[Variable, ...]
    problems: list[Problem] = field(default_factory=list)

    def variable_of(self, state: str) -> Variable:
        for v in self.variables:
            if state in v.states:
                return v
        raise KeyError(state)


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
    problems: list[Problem] = []
    for m in models:
        s = frozenset(m.state_names()) & set(order)
        if not s:
            continue
        clash = next(((other, om) for other, om in sets if other != s and other & s), None)
        if clash is not None:
            other, om = clash
            problems.append(Problem(m.world_states[0].where, (
                f"mmodel '{m.name}' groups world states {{{', '.join(sorted(s, key=order.get))}}} but mmodel "
                f"'{om.name}' groups {{{', '.join(sorted(other, key=order.get))}}}; each model's world_states "
                "must be all the values of one variable, so these must be equal or disjoint")))
            continue
        if all(other != s for other, _ in sets):
            sets.append((s, m))
    groups = [tuple(sorted(s, key=order.get)) for s, _ in sets]
    covered = set().union(*map(set, groups)) if groups else set()
    rest = tuple(z for z in task.state_names() if z not in covered)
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
