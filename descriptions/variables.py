"""Grouping a task's flat world states into variables (docs/architecture.md, "Semantics"; sec. 6.3).

The paper lists a task's world states flat (``pos_cor pos_wrong door_open
door_closed``).  Each module model's ``world_states`` set names one variable's
values, so the states group by the models that speak of them: the door task has
``pos`` = {pos_cor, pos_wrong} and ``door`` = {door_open, door_closed}.  States no
model speaks of form one more variable together.  Two models whose sets overlap
without being equal cannot both be one variable's values, and are refused.

A task may instead declare its variables (``variables { door { door_open
door_closed } ... }``); then a model may testify about several of them, its
``world_states`` listing all the states of each.  Conditional priors
(``P( door_open | is_night )``) make the variables a Bayesian network:
:func:`network_parents` reads each variable's parents from them.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

from .errors import Problem, listing
from .model import Expression, ModuleModel, Name, Task
from .suggestions import Suggestions


@dataclass(frozen=True)
class Variable:
    """A world-state variable: its name and its states in the task's order.

    ``states`` are the states as the task knows them, unique across its variables;
    ``labels`` are their names within the variable, as a network file or a quoted
    state spells them (the same as ``states`` unless a name is shared by two
    variables, when the state is known as ``VAR=STATE``).
    """

    name: str
    states: tuple[str, ...]
    labels: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        if not self.labels:
            object.__setattr__(self, "labels", self.states)

    def label(self, state: str) -> str:
        """The name of ``state`` (one of :attr:`states`) within this variable."""
        return self.labels[self.states.index(state)]


@dataclass(frozen=True)
class Grouping:
    """A task's variables, and the problems found while grouping its states.

    ``testifies[m]`` are the variables model ``m`` reports on, in the order its
    world states list them (one, unless the task declares its variables);
    ``parents[v]`` are variable ``v``'s parents in the task's network, in the
    order its conditional priors name them (none for a root).
    """

    variables: tuple[Variable, ...]
    problems: list[Problem] = field(default_factory=list)
    testifies: dict[str, tuple[Variable, ...]] = field(default_factory=dict)
    parents: dict[str, tuple[str, ...]] = field(default_factory=dict)
    #: World state -> its variable, made at construction.
    by_state: dict[str, Variable] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "by_state", {z: v for v in self.variables for z in v.states})

    def variable_of(self, state: str) -> Variable:
        return self.by_state[state]

    def variable(self, name: str) -> Variable:
        return next(v for v in self.variables if v.name == name)

    @property
    def networked(self) -> bool:
        """True unless the task has the paper's structure: independent variables, each model about one."""
        return any(self.parents.values()) or any(len(vs) > 1 for vs in self.testifies.values())


def qualified(variable: str, state: str) -> str:
    """``VAR=STATE`` for a state of ``variable``, as the task knows it (which may be qualified already).

    >>> qualified("mood", "mood_good"), qualified("asia", "asia=yes")
    ('mood=mood_good', 'asia=yes')
    """
    return state if state.startswith(variable + "=") else f"{variable}={state}"


def own_name(variable: str, state: str) -> str:
    """A state of ``variable`` by its own name: ``qualified``'s inverse.

    >>> own_name("asia", "asia=yes"), own_name("mood", "mood_good")
    ('yes', 'mood_good')
    """
    return state[len(variable) + 1:] if state.startswith(variable + "=") else state


def variable_name(states: Sequence[str]) -> str:
    """The states' common prefix without its trailing '_' (``door_open door_closed`` -> ``door``),
    or the states joined by ``_or_`` when they share none."""
    prefix = os.path.commonprefix(list(states)).rstrip("_")
    if len(states) > 1 and prefix and all(s != prefix for s in states):
        return prefix
    return "_or_".join(states)


def group_states(task: Task, models: Sequence[ModuleModel]) -> Grouping:
    """The variables of ``task`` given the module models that serve it, and their network."""
    grouping = _declared(task, models) if task.variables else _grouped(task, models)
    if grouping.problems:
        return grouping
    parents, problems = network_parents(task, grouping)
    return Grouping(grouping.variables, problems, grouping.testifies, parents)


def _declared(task: Task, models: Sequence[ModuleModel]) -> Grouping:
    """The variables as the task declares them; each model must speak of whole variables."""
    problems: list[Problem] = []
    own = dict.fromkeys(task.state_names())
    suggest = Suggestions(own)
    first: dict[str, str] = {}
    variables = []
    for declared in task.variables:
        states = []
        for z in declared.states:
            if z.text not in own:
                problems.append(Problem(z.where, f"task '{task.name}': variable '{declared.name.text}' lists "
                                                 f"'{z.text}', which is not one of the task's world states"
                                                 + suggest.hint(z.text)))
            elif z.text in first:
                problems.append(Problem(z.where, f"task '{task.name}': world state '{z.text}' is in two variables, "
                                                 f"'{first[z.text]}' and '{declared.name.text}'"))
            else:
                first[z.text] = declared.name.text
                states.append(z.text)
        qualifier = declared.name.text + "="
        variables.append(Variable(declared.name.text, tuple(states),
                                  tuple(z[len(qualifier):] if z.startswith(qualifier) else z for z in states)))
    for z in task.world_states:
        if z.text not in first:
            problems.append(Problem(z.where, f"task '{task.name}': world state '{z.text}' is in no variable of "
                                             "its variables block"))
    grouping = Grouping(tuple(variables))
    testifies: dict[str, tuple[Variable, ...]] = {}
    for m in models:
        listed = [z for z in m.state_names() if z in grouping.by_state]
        spoken = tuple(dict.fromkeys(grouping.by_state[z] for z in listed))
        for v in spoken:
            missing = [z for z in v.states if z not in listed]
            if missing:
                problems.append(Problem(m.world_states[0].where, (
                    f"mmodel '{m.name}' lists some states of variable '{v.name}' but not {listing(missing)}; "
                    "a model's world_states must be all the states of each variable it reports on")))
        order = [grouping.by_state[z].name for z in listed]
        if order != sorted(order, key=[v.name for v in spoken].index):
            problems.append(Problem(m.world_states[0].where, (
                f"mmodel '{m.name}' mixes the states of variables {listing(v.name for v in spoken)}; list all the "
                "states of one variable, then of the next")))
        if spoken:
            testifies[m.name] = spoken
    return Grouping(grouping.variables, problems, testifies)


def network_parents(task: Task, grouping: Grouping) -> tuple[dict[str, tuple[str, ...]], list[Problem]]:
    """Each variable's parents, read from the task's conditional priors, and what is wrong with them.

    ``P( z | p_1 , ..., p_k )`` makes the variables of p_1 ... p_k, in that order,
    the parents of z's variable.  Every entry of a variable must name the same
    parents, a conditioning state must be a world state of another variable, a
    variable cannot have plain and conditional priors both, and the parents must
    not make a cycle.
    """
    problems: list[Problem] = []
    parents: dict[str, tuple[str, ...]] = {v.name: task.tables[v.name].parents if v.name in task.tables else ()
                                           for v in grouping.variables}
    first: dict[str, Expression] = {}
    own = Suggestions(task.state_names())
    for key, expr in task.conditional_priors.items():
        entry = f"P( {key[0]} | {' , '.join(key[1:])} )"
        names = expr.head
        if key[0] not in grouping.by_state:
            problems.append(_not_a_state(names[0], own, entry, task))
            continue
        child = grouping.by_state[key[0]].name
        found: list[str] = []
        for name in names[1:]:
            if name.text not in grouping.by_state:
                problems.append(_not_a_state(name, own, entry, task))
                break
            variable = grouping.by_state[name.text].name
            if variable == child:
                problems.append(Problem(name.where, f"{entry}: '{name.text}' is a state of '{child}' itself; a "
                                                    "variable cannot condition on itself"))
                break
            if variable in found:
                problems.append(Problem(name.where, f"{entry}: '{name.text}' is a second state of variable "
                                                    f"'{variable}'; name one state of each parent"))
                break
            found.append(variable)
        else:
            if child in first and tuple(found) != parents[child]:
                problems.append(Problem(names[0].where, (
                    f"{entry} conditions on {listing(found)}, but the entry at {first[child].where} on "
                    f"{listing(parents[child])}; every entry of variable '{child}' names the same parents in "
                    "the same order")))
                continue
            first.setdefault(child, expr)
            parents[child] = tuple(found)
    for v in grouping.variables:
        plain = [z for z in v.states if z in task.priors]
        if plain and v.name in first:
            problems.append(Problem(task.priors[plain[0]].where, (
                f"task '{task.name}': variable '{v.name}' has the plain prior P( {plain[0]} ) and the conditional "
                f"one at {first[v.name].where}; give one or the other")))
    if not problems:
        cycle = _cycle(parents)
        if cycle:
            problems.append(Problem(first[cycle[0]].where, (
                f"task '{task.name}': the conditional priors make a cycle, {' -> '.join([*cycle, cycle[0]])}; "
                "the variables' network must be acyclic")))
    return parents, problems


def _not_a_state(name: Name, suggest: Suggestions, entry: str, task: Task) -> Problem:
    return Problem(name.where, f"{entry}: '{name.text}' is not a world state of task '{task.name}'"
                               + suggest.hint(name.text))


def _cycle(parents: Mapping[str, tuple[str, ...]]) -> list[str]:
    """A cycle of the parent graph, as a list of variables from a parent to its child (empty: none)."""
    colour: dict[str, int] = {}
    for start in parents:
        if colour.get(start):
            continue
        stack: list[tuple[str, int]] = [(start, 0)]
        path: list[str] = []
        while stack:
            node, i = stack.pop()
            if i == 0:
                colour[node] = 1
                path.append(node)
            ps = parents.get(node, ())
            if i < len(ps):
                stack.append((node, i + 1))
                nxt = ps[i]
                if colour.get(nxt) == 1:
                    return list(reversed(path[path.index(nxt):]))
                if not colour.get(nxt):
                    stack.append((nxt, 0))
            else:
                colour[node] = 2
                path.pop()
    return []


def _grouped(task: Task, models: Sequence[ModuleModel]) -> Grouping:
    """The paper's grouping: the states as the models speak of them."""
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
    grouping = Grouping(tuple(variables), problems)
    testifies: dict[str, tuple[Variable, ...]] = {m.name: (grouping.by_state[z],) for m in models
                                                  for z in m.state_names()[:1] if z in grouping.by_state}
    return Grouping(grouping.variables, problems, testifies)
