"""A set of descriptions with some module models' tables written anew, or a task's modules fewer, in memory.

A table learned from runs (sec. 9.2), or a worn sensor's true table, is a model's
``probs`` with other entries: each is an expression, read as the model's file reads
its own (its functions and declared names), and checked as it is evaluated.  The
files, the tasks, the sensors and the digest stay as they were: the runs made with
the result are still of the files given.  A task with fewer modules is the same
task with some of its purposive modules left out (a study that removes each in
turn, ch. 8).
"""

from __future__ import annotations

from collections.abc import Callable, Collection, Mapping
from dataclasses import replace
from typing import cast

from .errors import DescriptionError, Given
from .expressions import compile_expression, namespace
from .loader import Descriptions
from .model import Expression


def with_tables(descriptions: Descriptions, tables: Mapping[str, Mapping[tuple[str, ...], str]]) -> Descriptions:
    """``descriptions`` with each model named in ``tables`` given those entries, P(x | z) by (x, *z).

    Every entry of a model must be given, and no other; a wrong key or expression
    is a :class:`~.errors.DescriptionError`.

    Examples
    --------
    >>> from sensorplan.descriptions import load_library
    >>> d = load_library("lottery")
    >>> keys = list(d.models["perfect"].probs)
    >>> learned = with_tables(d, {"perfect": {k: "0.5" for k in keys}})
    >>> [learned.models["perfect"].probs[k].evaluate({}) for k in keys]
    [0.5, 0.5, 0.5, 0.5]
    >>> d.models["perfect"].probs[keys[1]].evaluate({}), learned.digest == d.digest
    (0.0, True)
    """
    models = dict(descriptions.models)
    for name, entries in tables.items():
        model = models.get(name)
        if model is None:
            raise DescriptionError.at(Given.TASK, f"no module model named {name!r} to give a table to")
        if set(entries) != set(model.probs):
            missing = sorted(set(model.probs) - set(entries))
            extra = sorted(set(entries) - set(model.probs))
            raise DescriptionError.at(model.where, f"mmodel '{name}': a new table must give every entry and no "
                                                   f"other (missing {missing[:3]}, unknown {extra[:3]})")
        first = next(iter(model.probs.values()), None)
        scope = first.compiled[1] if first is not None and first.compiled else namespace()
        symbols = frozenset(k for k, v in scope.items() if isinstance(v, str) and k == v)
        functions = {n: cast(Callable[..., object], scope[n]) for n in descriptions.functions if n in scope}
        probs = {key: compile_expression(Expression(entries[key], old.where, head=old.head), symbols, functions,
                                         scope)
                 for key, old in model.probs.items()}
        models[name] = replace(model, probs=probs)
    return replace(descriptions, models=models)


def with_modules(descriptions: Descriptions, task: str, keep: Collection[str]) -> Descriptions:
    """``descriptions`` with task ``task``'s modules cut down to those in ``keep``, in the task's order; a name
    the task lacks is a :class:`~.errors.DescriptionError`.

    Examples
    --------
    >>> from sensorplan.descriptions import load_library
    >>> d = with_modules(load_library("door"), "door_traverser", ["pinger", "finder"])
    >>> d.task("door_traverser").module_names()
    ('finder', 'pinger')
    """
    old = descriptions.task(task)
    unknown = sorted(set(keep) - old.module_set())
    if unknown:
        raise DescriptionError.at(Given.TASK, f"task {task!r} has no module {unknown[0]!r} (its modules: "
                                              f"{', '.join(old.module_names())})")
    cut = replace(old, modules=tuple(m for m in old.modules if m.text in keep))
    return replace(descriptions, tasks={**descriptions.tasks, task: cut})
