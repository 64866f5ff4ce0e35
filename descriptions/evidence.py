"""Evidence on any of a task's variables, as a caller gives it: hard (``VAR=STATE``) or virtual.

Hard evidence says a variable is in one state; virtual (soft) evidence gives a
likelihood P(e | z) for each of its states, as a report of an unmodelled sensor
would (pyAgrum's and Hugin's "likelihood evidence").  Either becomes a
:class:`~sensorplan.influence.sensing.Finding` on the variable, taken in as a
module's report is, so that every engine and every command (beliefs, EVSI, trees,
lookahead, sensitivity) conditions on it the same way.  Naming is the one rule of
:func:`state_of`: a variable by its name, a state by its name in that variable
(qualified states, sec. "Qualified states" of the README, need no qualifier here).

>>> from sensorplan.descriptions.loader import load_library
>>> d = load_library("night_door")
>>> grouping = d.variables(d.task("night_door"))
>>> f = hard_evidence(grouping, "night_door", "door", "door_open")
>>> f.name, f.variables, f.likelihood.tolist()
('door=door_open', ('door',), [1.0, 0.0])
>>> virtual_evidence(grouping, "night_door", "door", [("door_open", 0.9), ("door_closed", 0.2)]).likelihood.tolist()
[0.9, 0.2]
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from sensorplan.influence.sensing import Finding

from .errors import shown
from .suggestions import hint_for
from .variables import Grouping, Variable


class UnknownState(ValueError):
    """A variable or state the task does not have; the message holds the nearest names."""


def variable_of(grouping: Grouping, task: str, name: str) -> Variable:
    """The task's variable ``name``; an :class:`UnknownState` with the nearest name, or with the variable of a
    state given in its place."""
    for v in grouping.variables:
        if v.name == name:
            return v
    if name in grouping.by_state:
        owner = grouping.variable_of(name)
        raise UnknownState(f"task '{task}' has no variable {shown(name)}; {shown(name)} is a state of {owner.name}: "
                           f"write {owner.name}={owner.label(name)}")
    raise UnknownState(f"task '{task}' has no variable {shown(name)}; "
                       + hint_for(name, [v.name for v in grouping.variables], "the variables are"))


def state_of(grouping: Grouping, task: str, variable: str, state: str) -> tuple[Variable, int]:
    """The variable ``variable`` of the task and the index of its state ``state`` (by its name in the
    variable, or by its qualified name ``VAR=STATE``)."""
    v = variable_of(grouping, task, variable)
    for k, (label, identity) in enumerate(zip(v.labels, v.states)):
        if state in (label, identity):
            return v, k
    raise UnknownState(f"{shown(state)} is not a state of {v.name}; " + hint_for(state, list(v.labels), "its states are"))


def hard_evidence(grouping: Grouping, task: str, variable: str, state: str) -> Finding:
    """``variable`` is in ``state``: a finding whose likelihood is 1 there and 0 elsewhere."""
    v, k = state_of(grouping, task, variable, state)
    table = np.zeros(len(v.states))
    table[k] = 1.0
    return Finding(f"{v.name}={v.labels[k]}", (v.name,), table)


def virtual_evidence(grouping: Grouping, task: str, variable: str,
                     weights: Sequence[tuple[str, float]]) -> Finding:
    """A likelihood P(e | z) for the states of ``variable``, each in [0, 1]; a state not named has 0.

    Scaling every weight by one factor changes no posterior but does change P(e), so the weights are
    taken as given: probabilities of the evidence in each state.
    """
    v = variable_of(grouping, task, variable)
    table = np.zeros(len(v.states))
    seen: set[int] = set()
    for state, weight in weights:
        _, k = state_of(grouping, task, variable, state)
        if k in seen:
            raise UnknownState(f"{v.name}: state {v.labels[k]} is given twice")
        if not (isinstance(weight, (int, float)) and math.isfinite(weight) and 0.0 <= weight <= 1.0):
            raise UnknownState(f"{v.name}: the likelihood of {v.labels[k]} is {shown(weight)}; expected a "
                               "probability P(e | state) in [0, 1]")
        seen.add(k)
        table[k] = weight
    if not table.any():
        raise UnknownState(f"{v.name}: every likelihood is 0, so the evidence is impossible; give at least one "
                           "state a likelihood above 0")
    label = ",".join(f"{v.labels[k]}:{table[k]:g}" for k in sorted(seen))
    return Finding(f"{v.name}~{label}", (v.name,), table)
