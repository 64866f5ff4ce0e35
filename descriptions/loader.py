"""Loading a set of description files: read, parse, trust, compile expressions, validate.

:func:`load` is the boundary of the description language: everything it returns
has been checked, and everything wrong with the files is raised as one
:class:`DescriptionError` listing every problem found, each at ``FILE:LINE:COL``.
"""

from __future__ import annotations

import gc
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from types import MappingProxyType
from pathlib import Path

from .code import is_library_source, refuse_untrusted, run_code
from .errors import DescriptionError, Given, Problem
from .expressions import compile_expression, namespace
from .inheritance import inherit
from .model import DescriptionFile, Expression, ModuleModel, Sensor, Task
from .networks import NetworkText
from .parser import parse_text
from .qualified import resolve_states
from .source import Source, descriptions_digest, read_source
from .validate import validate
from .variables import Grouping, group_states


@dataclass(frozen=True)
class Descriptions:
    """A validated set of description files: its sensors, tasks and module models by name."""

    files: tuple[DescriptionFile, ...]
    sensors: dict[str, Sensor]
    tasks: dict[str, Task]
    models: dict[str, ModuleModel]
    #: The names of the functions the trusted files define.
    functions: frozenset[str] = frozenset()
    #: The network files the tasks name, as read: (description file, network as written) -> its text.
    networks: Mapping[tuple[str, str], NetworkText] = field(default_factory=dict)
    #: What these files are (:func:`~sensorplan.descriptions.source.descriptions_digest`): a study's rows
    #: and a run's log carry it.
    digest: str = ""

    def task(self, name: str) -> Task:
        if name not in self.tasks:
            known = ", ".join(sorted(self.tasks)) or "none in these files"
            raise DescriptionError.at(Given.TASK, f"no task named '{name}' (tasks: {known})")
        return self.tasks[name]

    def models_for(self, task: Task) -> list[ModuleModel]:
        """The models of the task's purposive modules, in file order."""
        modules = task.module_set()
        return [m for m in self.models.values() if m.module(modules) is not None]

    def state_variables(self, task: Task) -> frozenset[str]:
        """The state variables the task's expressions read: its own, its models' and the sensors' costs.

        ``stime`` is not among them: a cost is given it by each request.
        """
        exprs = [task.delta, *task.utilities.values(), *task.joint_utilities.values(), *task.priors.values(),
                 *task.conditional_priors.values(),
                 *(e for m in self.models_for(task) for e in m.probs.values()),
                 *(s.cost for s in self.sensors.values())]
        names = frozenset().union(*(e.names for e in exprs))
        return frozenset(n for n in names if n not in self.functions and n not in ("prob", "stime"))

    def variables(self, task: Task) -> Grouping:
        """The task's world states grouped into variables by its module models."""
        return group_states(task, self.models_for(task))


def _compile_file(file: DescriptionFile, symbols: frozenset[str],
                  functions: Mapping[str, dict[str, Callable[..., object]]]) -> tuple[DescriptionFile, list[Problem]]:
    """The file with every expression compiled with the functions of the file it is written in (``functions``
    by file): its own, or, for what a task takes from the task it extends, that task's file's."""
    problems: list[Problem] = []
    scopes: dict[str, dict[str, object]] = {}

    def compiled(expr: Expression) -> Expression:
        written_in = expr.where.file
        mine = functions.get(written_in, {})
        if written_in not in scopes:
            scopes[written_in] = namespace(symbols, mine)
        try:
            return compile_expression(expr, symbols, mine, scopes[written_in])
        except DescriptionError as exc:
            problems.extend(exc.problems)
            return compile_expression(Expression("0", expr.where, head=expr.head))

    sensors = tuple(replace(s, cost=compiled(s.cost)) for s in file.sensors)
    tasks = tuple(
        replace(t, delta=compiled(t.delta),
                utilities={k: compiled(v) for k, v in t.utilities.items()},
                joint_utilities={k: compiled(v) for k, v in t.joint_utilities.items()},
                priors={k: compiled(v) for k, v in t.priors.items()},
                conditional_priors={k: compiled(v) for k, v in t.conditional_priors.items()})
        for t in file.tasks
    )
    models = tuple(replace(m, probs={k: compiled(v) for k, v in m.probs.items()},
                           effects=tuple((n, compiled(v)) for n, v in m.effects)) for m in file.models)
    return replace(file, sensors=sensors, tasks=tasks, models=models), problems


def load(paths: Iterable[str | Path], trust: bool = False) -> Descriptions:
    """Read, parse and validate description files.

    Files in the shipped library are trusted; others only with ``trust=True``.
    Code in an untrusted file is refused before any of it runs.  The work is
    linear in the size of the files.  Every problem found is raised at once, as
    one :class:`~sensorplan.descriptions.errors.DescriptionError` with a
    ``FILE:LINE:COL`` line each.

    Examples
    --------
    >>> d = load(library_files("lottery"))
    >>> sorted(d.tasks), sorted(d.models)
    (['lottery'], ['loose', 'perfect'])
    """
    # Parsing makes millions of small objects and no reference cycles worth
    # collecting; the cyclic collector would rescan them all again and again.
    collecting = gc.isenabled()
    gc.disable()
    try:
        return _load(paths, trust)
    finally:
        if collecting:
            gc.enable()


def read_sources(paths: Iterable[str | Path]) -> list[Source]:
    """Every file's text as read once (:func:`~.source.read_source`), a file named twice once; every file
    that cannot be read is a problem, all raised together."""
    sources, problems = _read(paths)
    if problems:
        raise DescriptionError(problems)
    return sources


def _read(paths: Iterable[str | Path]) -> tuple[list[Source], list[Problem]]:
    problems: list[Problem] = []
    sources: list[Source] = []
    seen: set[tuple[int, int]] = set()
    paths = list(paths)
    if not paths:
        raise DescriptionError.at("arguments", "no description files given")
    for path in paths:
        try:
            source = read_source(path)
        except DescriptionError as exc:
            problems.extend(exc.problems)
            continue
        if source.identity not in seen:  # a file named twice (overlapping shell globs) is loaded once
            seen.add(source.identity)
            sources.append(source)
    return sources, problems


def trusted_sources(sources: Sequence[Source], trust: bool) -> tuple[bool, ...]:
    """Whether each file may run code: the shipped library's, or every one with ``trust``."""
    return tuple(trust or is_library_source(s) for s in sources)


def load_sources(sources: Sequence[Source], trusted: Sequence[bool],
                 networks: Mapping[tuple[str, str], NetworkText] | None = None) -> Descriptions:
    """:func:`load` of texts already read, each trusted or not as ``trusted`` says, with the network files
    ``networks`` holds as read (:attr:`Descriptions.networks`): how a study's workers load the bytes its
    client read, without reading any file again."""
    collecting = gc.isenabled()
    gc.disable()
    try:
        return _load_sources(sources, trusted, [], dict(networks or {}))
    finally:
        if collecting:
            gc.enable()


def _load(paths: Iterable[str | Path], trust: bool) -> Descriptions:
    sources, problems = _read(paths)
    return _load_sources(sources, trusted_sources(sources, trust), problems, {})


def _load_sources(sources: Sequence[Source], trusted_files: Sequence[bool], problems: list[Problem],
                  networks: dict[tuple[str, str], NetworkText]) -> Descriptions:
    parsed: list[tuple[DescriptionFile, bool]] = []
    for source, trusted in zip(sources, trusted_files, strict=True):
        try:
            file = parse_text(source.text, source.path)
            if not trusted:
                refuse_untrusted(file)
            parsed.append((file, trusted))
        except DescriptionError as exc:
            problems.extend(exc.problems)
    whole, found = inherit([f for f, _ in parsed])
    problems += found
    resolved, found = resolve_states(whole, [t for _, t in parsed], networks)
    problems += found
    parsed = list(zip(resolved, (t for _, t in parsed)))
    declared = {n.text: n for f, _ in parsed
                for n in (*f.declarations.actions, *f.declarations.world_states, *f.declarations.reports)}
    symbols = frozenset(declared)
    files: list[DescriptionFile] = []
    functions: dict[str, dict[str, Callable[..., object]]] = {}  # by file
    for file, trusted in parsed:
        try:
            functions[file.path] = run_code(file) if trusted else {}
        except DescriptionError as exc:
            problems.extend(exc.problems)
            continue
        problems += [Problem(declared[name].where, f"'{name}' is declared here and is also a function of "
                                                   f"{file.path}; rename one of them")
                     for name in sorted(symbols & set(functions[file.path]))]
    for file, _ in parsed:
        if file.path in functions:
            compiled, found = _compile_file(file, symbols, functions)
            problems += found
            files.append(compiled)
    defined = set().union(*functions.values())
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
        functions=frozenset(defined),
        networks=MappingProxyType(networks),
        digest=descriptions_digest(sources, networks),
    )


#: The description sets shipped with the package.
LIBRARY_SETS = ("clinic", "door", "door_bag", "factory", "lottery", "night_door")
#: Sets that are another set's files with their own beside them: the door task's bag of tricks is the door
#: library's sensors and models, and more.
LIBRARY_BASES = {"door_bag": "door"}


def library_files(kind: str) -> list[Path]:
    """The files of the shipped description set ``kind``, in load order."""
    from .code import library_root

    if kind not in LIBRARY_SETS:
        raise ValueError(f"no shipped description set {kind!r}; expected one of {', '.join(LIBRARY_SETS)}")
    base = library_files(LIBRARY_BASES[kind]) if kind in LIBRARY_BASES else []
    return base + sorted((library_root() / kind).glob("*.desc"))


def load_library(kind: str) -> Descriptions:
    """The shipped description set ``kind`` (``door`` or ``lottery``): the one way to load it.

    Examples
    --------
    >>> d = load_library("door")
    >>> sorted(d.tasks), sorted(d.sensors)
    (['door_traverser'], ['linestriper', 'sonars', 'vehicle'])
    """
    return load(library_files(kind))

