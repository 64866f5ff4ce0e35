"""A task that extends another: ``task "b" extends "a" { ... }`` is task a with the blocks b writes.

A variant of a task (the same utilities and priors with other modules, another
semantics, another delta) is written as what differs, not as a copy whose two
halves drift apart.  Each block the extending task writes (``modules { }``,
``utilities { }``, ``delta = "..."``, ...) replaces the same block of the task it
extends, whole: a ``utilities`` block is all of the task's utilities, so that
what a task is can be read from two places at most.  Everything else is the base's,
as the base wrote it; an expression keeps the functions of the file it is written
in, and a network file is found beside the description file that names it.

The base may be in any of the files loaded, before or after; it may extend another
in turn.  An unknown base, or a chain that comes back to where it started, is a
problem at the ``extends``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace

from .errors import Problem
from .model import DescriptionFile, Task
from .suggestions import nearest

#: The fields of :class:`~.model.Task` that each block of the language sets.
BLOCK_FIELDS = {
    "modules": ("modules",),
    "actuator_actions": ("actuator_actions",),
    "world_states": ("world_states",),
    "variables": ("variables",),
    "delta": ("delta",),
    "cost_rule": ("cost_rule",),
    "semantics": ("semantics",),
    "utilities": ("utilities", "joint_utilities"),
    "priors": ("priors", "conditional_priors"),
    "network": ("network",),
}


def extended(base: Task, task: Task) -> Task:
    """``task`` (which extends ``base``) with ``base``'s blocks where it writes none of its own.

    Examples
    --------
    >>> from sensorplan.descriptions.parser import parse_text
    >>> f = parse_text('%aa go\\n%ws a b\\n%%\\n'
    ...                'task "t" { modules { m } actuator_actions { go } world_states { a b } delta = "0.1"'
    ...                ' utilities { U( go , a ) = "1" } }\\n'
    ...                'task "v" extends "t" { delta = "0.2" }', "x.desc")
    >>> v = extended(f.tasks[0], f.tasks[1])
    >>> v.name, v.delta.source, [m.text for m in v.modules]
    ('v', '0.2', ['m'])
    """
    written = {name: getattr(task, name) for block in task.blocks for name in BLOCK_FIELDS[block]}
    return replace(base, name=task.name, where=task.where, extends=task.extends, blocks=task.blocks,
                   **written)


def inherit(files: Sequence[DescriptionFile]) -> tuple[list[DescriptionFile], list[Problem]]:
    """The files with every extending task made whole (:func:`extended`), and a problem for each ``extends``
    that names no task or closes a loop; such a task is left as written (its problem stops the load)."""
    written: dict[str, Task] = {}
    for f in files:
        for t in f.tasks:
            written.setdefault(t.name, t)
    problems: list[Problem] = []
    whole: dict[str, Task] = {name: t for name, t in written.items() if t.extends is None}  # made whole as read
    failed: set[str] = set()
    for name in written:
        _make_whole(name, written, whole, failed, problems)
    out = [replace(f, tasks=tuple(whole.get(t.name, t) if t is written[t.name] else t for t in f.tasks))
           for f in files]
    return out, problems


def _make_whole(name: str, written: dict[str, Task], whole: dict[str, Task], failed: set[str],
                problems: list[Problem]) -> None:
    """Walk ``name``'s chain of bases (without recursion: a chain may be long) and make each task on it whole,
    from the first that extends nothing.  A chain that ends at an unknown base or in a loop is a problem once,
    where it breaks; its tasks join ``failed``, and a chain that reaches one of them stops there, said."""
    chain: list[Task] = []
    on_chain: set[str] = set()
    current = name
    while current not in whole:
        if current in failed:
            failed.update(on_chain)
            return
        task = written[current]
        assert task.extends is not None  # every task that extends none is whole from the start
        chain.append(task)
        on_chain.add(current)
        base = task.extends.text
        if base not in written:
            close = nearest(base, sorted(written), cutoff=0.5)
            problems.append(Problem(task.extends.where, f"task '{task.name}' extends '{base}', which is not a "
                                                        "task of these files"
                                    + (f"; did you mean '{close}'?" if close else "")))
            failed.update(on_chain)
            return
        if base in on_chain:
            loop = [t.name for t in chain[[t.name for t in chain].index(base):]]
            problems.append(Problem(task.extends.where, f"task '{task.name}' extends itself: "
                                                        + " -> ".join([*loop, base])))
            failed.update(on_chain)
            return
        current = base
    for task in reversed(chain):
        assert task.extends is not None
        whole[task.name] = extended(whole[task.extends.text], task)
