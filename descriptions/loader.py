"""Loading a set of description files: read, parse, trust, compile expressions, validate.

:func:`load` is the boundary of the description language: everything it returns
has been checked, and everything wrong with the files is raised as one
:class:`DescriptionError` listing every problem found, each at ``FILE:LINE:COL``.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass, field, replace
from pathlib import Path

from .code import is_library_file, refuse_untrusted, run_code
from .errors import DescriptionError, Problem
from .expressions import compile_expression
from .model import DescriptionFile, Expression, Location, ModuleModel, Sensor, Task
from .parser import parse_text
from .validate import validate
from .variables import Grouping, group_states


@dataclass(frozen=True)
class Descriptions:
    """A validated set of description files: its sensors, tasks and module models by name."""

    files: tuple[DescriptionFile, ...]
    sensors: dict[str, Sensor]
    tasks: dict[str, Task]
    models: dict[str, ModuleModel]
    #: One compiler per task, made on first use (sensorplan.descriptions.compile).
    compilers: dict = field(default_factory=dict, compare=False, repr=False)

    def task(self, name: str) -> Task:
        if name not in self.tasks:
            known = ", ".join(sorted(self.tasks)) or "none in these files"
            raise DescriptionError.at("--task", f"no task named '{name}' (tasks: {known})")
        return self.tasks[name]

    def models_for(self, task: Task) -> list[ModuleModel]:
        """The models of the task's purposive modules, in file order."""
        modules = task.module_set()
        return [m for m in self.models.values() if m.module(modules) is not None]

    def variables(self, task: Task) -> Grouping:
        """The task's world states grouped into variables by its module models."""
        return group_states(task, self.models_for(task))


def read_text(path: Path) -> str:
    """A file's text as UTF-8, or a DescriptionError saying why it cannot be had."""
    try:
        data = path.read_bytes()
    except IsADirectoryError:
        raise DescriptionError.at(str(path), "is a directory; expected a description file") from None
    except OSError as exc:
        raise DescriptionError.at(str(path), f"cannot be read: {exc.strerror or exc}") from None
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        before = data[: exc.start]
        line = before.count(b"\n") + 1
        column = exc.start - (before.rfind(b"\n") + 1) + 1
        raise DescriptionError.at(Location(str(path), line, column),
                                  f"the file is not UTF-8 text (byte 0x{data[exc.start]:02x}); "
                                  "save it as UTF-8") from None


def _compile_file(file: DescriptionFile, symbols: frozenset[str],
                  functions: dict[str, Callable[..., object]]) -> tuple[DescriptionFile, list[Problem]]:
    problems: list[Problem] = []

    def compiled(expr: Expression) -> Expression:
        try:
            return compile_expression(expr, symbols, functions)
        except DescriptionError as exc:
            problems.extend(exc.problems)
            return compile_expression(Expression("0", expr.where, head=expr.head))

    sensors = tuple(replace(s, cost=compiled(s.cost)) for s in file.sensors)
    tasks = tuple(
        replace(t, delta=compiled(t.delta),
                utilities={k: compiled(v) for k, v in t.utilities.items()},
                priors={k: compiled(v) for k, v in t.priors.items()})
        for t in file.tasks
    )
    models = tuple(replace(m, probs={k: compiled(v) for k, v in m.probs.items()}) for m in file.models)
    return replace(file, sensors=sensors, tasks=tasks, models=models), problems


def load(paths: Iterable[str | Path], trust: bool = False) -> Descriptions:
    """Read, parse and validate description files.

    Files in the shipped library are trusted; others only with ``trust=True``.
    Code in an untrusted file is refused before any of it runs.
    """
    problems: list[Problem] = []
    parsed: list[tuple[DescriptionFile, bool]] = []
    # A file named twice (overlapping shell globs) is read once.
    paths = list({Path(p).resolve(): Path(p) for p in paths}.values())
    if not paths:
        raise DescriptionError.at("arguments", "no description files given")
    for path in paths:
        try:
            file = parse_text(read_text(path), str(path))
            trusted = trust or is_library_file(path)
            if not trusted:
                refuse_untrusted(file)
            parsed.append((file, trusted))
        except DescriptionError as exc:
            problems.extend(exc.problems)
    symbols = frozenset(
        n.text for f, _ in parsed
        for n in (*f.declarations.actions, *f.declarations.world_states, *f.declarations.reports)
    )
    files: list[DescriptionFile] = []
    for file, trusted in parsed:
        try:
            functions = run_code(file) if trusted else {}
        except DescriptionError as exc:
            problems.extend(exc.problems)
            continue
        compiled, found = _compile_file(file, symbols, functions)
        problems += found
        files.append(compiled)
    if problems:
        raise DescriptionError(problems)
    try:
        problems += validate(files)
    except DescriptionError as exc:  # a constant expression that fails to evaluate
        problems += exc.problems
    if problems:
        raise DescriptionError(problems)
    return Descriptions(
        files=tuple(files),
        sensors={s.name: s for f in files for s in f.sensors},
        tasks={t.name: t for f in files for t in f.tasks},
        models={m.name: m for f in files for m in f.models},
    )


def load_library(kind: str) -> Descriptions:
    """The shipped description set ``kind`` (``door`` or ``lottery``)."""
    from .code import library_root

    folder = library_root() / kind
    return load(sorted(folder.glob("*.desc")))

