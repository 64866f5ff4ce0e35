"""Naming states the way an existing model does: network files, quoted states and ``VAR = STATE``.

A task that declares its variables, or takes them from a network file, may name a
state by its name in its variable (``yes``, ``"0-3_days"``) or qualified by the
variable (``smoke = yes``).  Every state is known to the rest of the system by one
name, unique across the task: its own name when no other variable of the task has
a state of that name, else ``VAR=STATE``.  This module reads the task's network
(:mod:`sensorplan.descriptions.networks`), gives every state that name, and
rewrites every entry that names a state (utilities, priors, the tables and world
states of the models serving the task) to it.  A name shared by two variables must
be qualified, and is refused where it is not; a qualified name whose variable or
state does not exist is refused with the nearest name.  Today's files, whose states
are identifiers unique across variables, pass through unchanged.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path

from sensorplan.influence.chance import ChanceVariable

from .errors import Problem, listing
from .model import DescriptionFile, Expression, Location, ModuleModel, Name, Task, VariableDeclaration
from .networks import Network, NetworkError, NetworkText, network_text, parse_network
from .suggestions import Suggestions


@dataclass(frozen=True)
class _Naming:
    """A task's variables with the name each state is known by."""

    task: str
    #: variable -> its states' own names, in order.
    labels: Mapping[str, tuple[str, ...]]
    #: (variable, own name) -> the state's name in the task.
    known: Mapping[tuple[str, str], str]
    #: own name -> the variables that have a state of that name.
    owners: Mapping[str, tuple[str, ...]]
    #: state's name in the task -> its variable.
    variable_of: Mapping[str, str]

    @classmethod
    def of(cls, task: str, labels: Mapping[str, tuple[str, ...]]) -> "_Naming":
        count = Counter(s for states in labels.values() for s in states)
        known = {(v, s): (s if count[s] == 1 else f"{v}={s}") for v, states in labels.items() for s in states}
        owners: dict[str, list[str]] = {}
        for v, states in labels.items():
            for s in states:
                owners.setdefault(s, []).append(v)
        return cls(task, labels, known, {s: tuple(vs) for s, vs in owners.items()},
                   {name: v for (v, _), name in known.items()})

    def resolve(self, name: Name, problems: list[Problem]) -> Name:
        """``name`` as the task knows the state it names; a problem when it cannot be."""
        if name.variable is not None:
            variable, state = name.variable, name.text[len(name.variable) + 1:]
            if variable not in self.labels:
                problems.append(Problem(name.where, f"task '{self.task}': '{name.text}' names no variable of the "
                                                    f"task: it has no variable '{variable}'"
                                                    + Suggestions(self.labels).hint(variable)))
                return name
            if state not in self.labels[variable]:
                problems.append(Problem(name.where, f"task '{self.task}': '{state}' is not a state of variable "
                                                    f"'{variable}'" + Suggestions(self.labels[variable]).hint(state)
                                                    + f" (its states: {listing(self.labels[variable])})"))
                return name
            return Name(self.known[(variable, state)], name.where)
        owners = self.owners.get(name.text, ())
        if len(owners) > 1 and name.text not in self.variable_of:
            problems.append(Problem(name.where, f"task '{self.task}': '{name.text}' is a state of {len(owners)} "
                                                f"variables ({listing(owners)}); name it with its variable, e.g. "
                                                f"{owners[0]} = {name.text}"))
        return name


def _qualified_in(task: Task, models: Sequence[ModuleModel]) -> Name | None:
    """The first state written ``VAR = STATE`` in the task or its models."""
    for n in _state_names(task, models):
        if n.variable is not None:
            return n
    return None


def _state_names(task: Task, models: Sequence[ModuleModel]):
    yield from task.world_states
    for expr in (*task.utilities.values(), *task.joint_utilities.values()):
        yield from expr.head[1:]
    for expr in (*task.priors.values(), *task.conditional_priors.values()):
        yield from expr.head
    for m in models:
        yield from m.world_states
        for expr in m.probs.values():
            yield from expr.head[1:]


def _entries(entries: Mapping[tuple[str, ...], Expression], skip: int, letter: str, naming: _Naming,
             problems: list[Problem]) -> dict[tuple[str, ...], Expression]:
    """``entries`` with every state of their heads (after the first ``skip`` names) resolved."""
    out: dict[tuple[str, ...], Expression] = {}
    for expr in entries.values():
        head = (*expr.head[:skip], *(naming.resolve(n, problems) for n in expr.head[skip:]))
        key = tuple(n.text for n in head)
        if key in out:
            problems.append(Problem(head[0].where, f"{letter}( {' , '.join(key)} ) is given "
                                                   f"twice (first at {out[key].head[0].where})"))
            continue
        out[key] = replace(expr, head=head)
    return out


def _network(task: Task, trusted: Mapping[str, bool], problems: list[Problem],
             texts: dict[tuple[str, str], NetworkText]) -> Network | None:
    """The task's network, beside the description file that names it and read as that file is trusted: from
    ``texts`` when it was read before (a study's worker loads what its client read), else read now and kept
    there."""
    assert task.network is not None
    written, path = task.network.source.strip(), task.network.where.file
    try:
        key = (path, written)
        if key not in texts:
            texts[key] = network_text(written, Path(path).parent, trusted.get(path, False))
        return parse_network(written, texts[key])
    except NetworkError as exc:
        problems.append(Problem(task.network.where, f"task '{task.name}': network {exc}"))
        return None


def _task(task: Task, models: list[ModuleModel], trusted: Mapping[str, bool], problems: list[Problem],
          texts: dict[tuple[str, str], NetworkText]) -> tuple[Task, list[ModuleModel]]:
    network = _network(task, trusted, problems, texts) if task.network is not None else None
    if task.network is not None and network is None:
        return task, models
    if not task.variables and network is None:
        for m in models:
            if m.observes is not None:
                problems.append(Problem(m.observes.where, f"mmodel '{m.name}' observes '{m.observes.text}', but task "
                                                          f"'{task.name}' declares no variables; add a variables {{ }} "
                                                          "block or a network"))
        qualified = _qualified_in(task, models)
        if qualified is not None:
            problems.append(Problem(qualified.where, f"task '{task.name}': '{qualified.text}' names a state by its "
                                                     "variable, but the task declares no variables; add a "
                                                     "variables { } block or a network, or write the state alone"))
        return task, models
    labels: dict[str, tuple[str, ...]] = {}
    where: Location = task.network.where if task.network is not None else task.where
    if network is not None:
        labels.update((v.name, v.states) for v in network.variables)
        for name in (*(m.name for m in models), *task.action_names()):
            if name in labels:
                problems.append(Problem(where, f"task '{task.name}': the network's variable '{name}' has the name "
                                               "of an actuator action or a model of the task; rename one"))
    listed = {z.text for z in task.world_states if z.variable is None}
    first: dict[str, str] = {}
    for declared in task.variables:
        for z in declared.states:
            if z.text in first and z.text in listed:  # the paper's flat list names it once: a slip, said once
                problems.append(Problem(z.where, f"task '{task.name}': world state '{z.text}' is in two variables, "
                                                 f"'{first[z.text]}' and '{declared.name.text}'; a state two "
                                                 "variables share is named VAR = STATE wherever it is used"))
                return task, models
            first.setdefault(z.text, declared.name.text)
    for declared in task.variables:
        if declared.name.text in labels:
            problems.append(Problem(declared.name.where, f"task '{task.name}': variable '{declared.name.text}' is "
                                                         f"also in the network {task.network.source if task.network else ''}; "
                                                         "declare a variable of the task's own under another name"))
            continue
        labels[declared.name.text] = declared.state_names()
    naming = _Naming.of(task.name, labels)
    network_names = {v.name for v in network.variables} if network is not None else set()
    variables = [VariableDeclaration(d.name, tuple(Name(naming.known.get((d.name.text, z.text), z.text), z.where)
                                                   for z in d.states))
                 for d in task.variables if d.name.text not in network_names]
    tables: dict[str, ChanceVariable] = {}
    own = [naming.resolve(z, problems) for z in task.world_states]
    if network is not None:
        for v in network.variables:
            states = tuple(naming.known[(v.name, s)] for s in v.states)
            variables.append(VariableDeclaration(Name(v.name, where), tuple(Name(s, where) for s in states)))
            tables[v.name] = ChanceVariable(v.name, states, v.parents, v.cpt)
        listed = {z.text for z in own}
        own += [z for d in variables for z in d.states if z.text not in listed]
        for expr in (*task.priors.values(), *task.conditional_priors.values()):
            variable = naming.variable_of.get(naming.resolve(expr.head[0], []).text)
            if variable in network_names:
                problems.append(Problem(expr.head[0].where, f"task '{task.name}': the network gives variable "
                                                            f"'{variable}' its table; a prior for it here conflicts "
                                                            "with the file"))
    priors = _entries({(k,): e for k, e in task.priors.items()}, 0, "P", naming, problems)
    resolved = replace(
        task,
        world_states=tuple(own),
        variables=tuple(variables),
        utilities=_entries(task.utilities, 1, "U", naming, problems),
        joint_utilities=_entries(task.joint_utilities, 1, "U", naming, problems),
        priors={k[0]: e for k, e in priors.items()},
        conditional_priors=_entries(task.conditional_priors, 0, "P", naming, problems),
        tables=tables,
    )
    served = [_observing(m, naming, problems) if m.observes is not None else
              replace(m, world_states=tuple(naming.resolve(z, problems) for z in m.world_states),
                      probs=_entries(m.probs, 1, "P", naming, problems)) for m in models]
    return resolved, served


def _observing(m: ModuleModel, naming: _Naming, problems: list[Problem]) -> ModuleModel:
    """A model that ``observes { VAR }``: its reports are VAR's states (by their own names), exactly."""
    assert m.observes is not None
    variable = m.observes.text
    if variable not in naming.labels:
        problems.append(Problem(m.observes.where, f"mmodel '{m.name}' observes '{variable}', which is not a variable "
                                                  f"of task '{naming.task}'" + Suggestions(naming.labels).hint(variable)))
        return m
    where = m.observes.where
    labels = naming.labels[variable]
    states = tuple(Name(naming.known[(variable, s)], where) for s in labels)
    reports = tuple(Name(s, where) for s in labels)
    probs: dict[tuple[str, ...], Expression] = {(x.text, z.text): Expression("1" if i == j else "0", where, head=(x, z))
             for i, x in enumerate(reports) for j, z in enumerate(states)}
    return replace(m, reports=reports, world_states=states, probs=probs)


def resolve_states(files: Sequence[DescriptionFile], trusted: Sequence[bool],
                   texts: dict[tuple[str, str], NetworkText] | None = None) -> tuple[list[DescriptionFile],
                                                                                    list[Problem]]:
    """The files with every task's network read and every state named as its task knows it.

    ``texts`` holds the network texts by (description file, network as written): those given are used, not
    read again, and those read are added.  A model is resolved by the first task (in file order) whose
    modules it serves.
    """
    texts = {} if texts is None else texts
    problems: list[Problem] = []
    models = {m.name: m for f in files for m in f.models}
    new_models: dict[str, ModuleModel] = {}
    new_tasks: dict[tuple[str, str], Task] = {}
    trust = {f.path: t for f, t in zip(files, trusted, strict=True)}
    for f in files:
        for t in f.tasks:
            mine = [m for m in models.values() if m.module(t.module_set()) is not None and m.name not in new_models]
            task, served = _task(t, mine, trust, problems, texts)
            new_tasks[(f.path, t.name)] = task
            new_models.update((m.name, m) for m in served if m is not models[m.name])
    out = [replace(f, tasks=tuple(new_tasks[(f.path, t.name)] for t in f.tasks),
                   models=tuple(new_models.get(m.name, m) for m in f.models)) for f in files]
    return out, problems
