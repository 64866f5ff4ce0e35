"""Finding worlds and purposive modules by name: installed packages' entry points, and ``--plugin`` files.

Plug-ins are code, so they are loaded only when installed (a package that
declares them under ``[project.entry-points."sensorplan.worlds"]`` or
``"sensorplan.modules"``) or named on the command line with ``--plugin FILE.py``,
never from a description file, and only when a command asks for one by name.  A
file declares its plug-ins in two module-level dicts::

    MODULES = {"my_thermo": make_my_thermo}   # ModuleContext -> PurposiveModule
    WORLDS = {"drifting": open_drifting_world}          # WorldSetup -> World

The shipped ones register themselves the same way (``pyproject.toml``): the world
``model``, the model world of any task.  A plug-in that fails to load is a
:class:`PluginError` naming the plug-in, where it comes from and the error's
first line.

Examples
--------
>>> plugins = Plugins.find()
>>> plugins.world("model").source
'entry point sensorplan.worlds: model = sensorplan.sim.task_world:TaskWorld.open (sensorplan)'
"""

from __future__ import annotations

import functools
import importlib.util
import sys
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from enum import StrEnum
from pathlib import Path
from types import MappingProxyType, ModuleType
from typing import cast

from sensorplan.descriptions.suggestions import nearest

from .plugin_api import (ModuleFactory, PluginFailed, World, WorldFactory, WorldSetup, WorldSpec, first_line,
                         make_module, open_world, world_spec)

#: Plug-in files one command may name, and the size of one (a script, not a data file).
MAX_FILES = 64
MAX_FILE_BYTES = 1_000_000


class Kind(StrEnum):
    """What a plug-in makes, and the entry point group and file dict it is declared in."""

    MODULE = "module"
    WORLD = "world"

    @property
    def group(self) -> str:
        return f"sensorplan.{self.value}s"

    @property
    def declared_in(self) -> str:
        return f"{self.value.upper()}S"


class PluginError(Exception):
    """A plug-in that cannot be found or loaded: the message names it, where it is from and what is wrong."""


@dataclass(frozen=True)
class Plugin:
    """A world or module plug-in found by name, not yet loaded: where it comes from, and how to load it."""

    kind: Kind
    name: str
    #: Where it is declared: an entry point's group, name and value, or a file.
    declared: str
    loader: Callable[[], object]
    #: The distribution that declares it, read only for messages (reading a package's metadata is slow).
    distribution: Callable[[], str] = str

    @property
    def source(self) -> str:
        """Where it is declared, with the distribution of an entry point."""
        origin = self.distribution()
        return f"{self.declared} ({origin})" if origin else self.declared

    def load(self) -> object:
        """The plug-in's factory; a failure to import it is a :class:`PluginError` naming the plug-in."""
        try:
            factory = self.loader()
        except Exception as exc:  # noqa: BLE001 - any failure of a plug-in's import is the plug-in's
            raise PluginError(f"{self.kind} plug-in {self.name!r} ({self.source}) fails to load: "
                              f"{type(exc).__name__}: {first_line(exc)}") from None
        if not callable(factory):
            raise PluginError(f"{self.kind} plug-in {self.name!r} ({self.source}) is a {type(factory).__name__}, "
                              "not a callable that makes a " + self.kind)
        return factory


@dataclass(frozen=True)
class Plugins:
    """Every plug-in a command may name: the installed ones and those of its ``--plugin`` files."""

    found: Mapping[tuple[Kind, str], Plugin]

    @classmethod
    def find(cls, files: Sequence[str] = ()) -> "Plugins":
        """The installed plug-ins, and those the ``files`` declare (each file is run to read them).

        A name declared twice (two packages, or a file and a package) is refused:
        which one a command meant would be a guess.
        """
        if len(files) > MAX_FILES:
            raise PluginError(f"{len(files)} plug-in files; at most {MAX_FILES}")
        found: dict[tuple[Kind, str], Plugin] = {}
        for plugin in [*_entry_points(), *(p for f in files for p in _file_plugins(f))]:
            key = (plugin.kind, plugin.name)
            if key in found and found[key].declared != plugin.declared:
                raise PluginError(f"{plugin.kind} plug-in {plugin.name!r} is declared twice: by "
                                  f"{found[key].source} and by {plugin.source}")
            found[key] = plugin
        return cls(MappingProxyType(found))

    def names(self, kind: Kind) -> list[str]:
        return sorted(name for k, name in self.found if k is kind)

    def get(self, kind: Kind, name: str) -> Plugin:
        """The plug-in ``name`` of ``kind``; an unknown name is refused with the nearest one."""
        found = self.found.get((kind, name))
        if found is not None:
            return found
        names = self.names(kind)
        close = nearest(name, names)
        hint = (f"did you mean {close}?" if close else
                f"the {kind} plug-ins are {', '.join(names)}" if names else f"no {kind} plug-ins are installed")
        raise PluginError(f"no {kind} plug-in named {name[:80]!r}; {hint} (a package declares one under the entry "
                          f"point group {kind.group}; a script, in its {kind.declared_in} dict, with --plugin "
                          "FILE.py)")

    def world(self, name: str) -> Plugin:
        return self.get(Kind.WORLD, name)

    def module(self, name: str) -> Plugin:
        return self.get(Kind.MODULE, name)

    def world_factory(self, name: str) -> WorldFactory:
        """The world plug-in ``name``'s factory, loaded, its worlds guarded (:func:`~.plugin_api.open_world`)."""
        loaded = cast(WorldFactory, self.world(name).load())
        takes = world_spec(loaded).options

        def guarded(setup: WorldSetup) -> World:
            unknown = sorted(set(setup.options) - takes)
            if unknown:
                raise PluginFailed(f"--{unknown[0]}: the world {name!r} takes no {unknown[0]}"
                                   + (f" (its options: {', '.join(sorted(takes))})" if takes else ""))
            return open_world(name, loaded, setup)

        return guarded

    def world_spec(self, name: str) -> WorldSpec:
        """What the world plug-in ``name`` declares of itself (:class:`~.plugin_api.WorldSpec`), loaded."""
        return world_spec(self.world(name).load())

    def module_factories(self, chosen: Mapping[str, str]) -> dict[str, ModuleFactory]:
        """The factories of the module plug-ins ``chosen`` for the task's modules (module name -> plug-in),
        loaded, their failures named (:func:`~.plugin_api.make_module`)."""
        return {module: functools.partial(make_module, plugin, cast(ModuleFactory, self.module(plugin).load()))
                for module, plugin in chosen.items()}


def _entry_points() -> Iterable[Plugin]:
    from importlib.metadata import entry_points

    declared = entry_points()  # one pass over the installed distributions, for both groups
    for kind in Kind:
        for ep in declared.select(group=kind.group):
            yield Plugin(kind, ep.name, f"entry point {kind.group}: {ep.name} = {ep.value}", ep.load,
                         functools.partial(_distribution, ep))


def _distribution(ep: object) -> str:
    dist = getattr(ep, "dist", None)
    return str(dist.name) if dist is not None else ""


def _file_plugins(path: str) -> list[Plugin]:
    """The plug-ins a ``--plugin`` file declares in its MODULES and WORLDS dicts (the file is run)."""
    module = _run_file(path)
    out = []
    declared = False
    for kind in Kind:
        table = getattr(module, kind.declared_in, None)
        if table is None:
            continue
        declared = True
        if not isinstance(table, Mapping) or not all(isinstance(k, str) and k for k in table):
            raise PluginError(f"--plugin {path}: {kind.declared_in} must be a dict of names to factories")
        for name, factory in table.items():
            out.append(Plugin(kind, name, f"--plugin {path}", _returning(factory)))
    if not declared:
        raise PluginError(f"--plugin {path}: declares no plug-ins; give it a MODULES or a WORLDS dict of names to "
                          "factories")
    return out


def _returning(value: object) -> Callable[[], object]:
    """A loader of what a file declared: the file has run already."""
    return lambda: value


def _run_file(path: str) -> ModuleType:
    """Import the file ``path`` as a module of its own (what ``--plugin`` asks for: its code runs)."""
    file = Path(path)
    if file.suffix != ".py":
        raise PluginError(f"--plugin {path[:200]}: a plug-in file is a Python script, FILE.py")
    try:
        size = file.stat().st_size
    except OSError as exc:
        raise PluginError(f"--plugin {path[:200]}: cannot be read ({exc.strerror or exc})") from None
    if not file.is_file():
        raise PluginError(f"--plugin {path[:200]}: is not a file")
    if size > MAX_FILE_BYTES:
        raise PluginError(f"--plugin {path[:200]}: {size} bytes; a plug-in script is at most {MAX_FILE_BYTES}")
    name = f"sensorplan_plugin_{abs(hash(str(file.resolve())))}"
    found = sys.modules.get(name)
    if found is not None:
        return found
    spec = importlib.util.spec_from_file_location(name, file)
    if spec is None or spec.loader is None:
        raise PluginError(f"--plugin {path[:200]}: cannot be imported")
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    try:
        spec.loader.exec_module(module)
    except (Exception, SystemExit) as exc:  # noqa: BLE001 - the script's failure, however it fails
        del sys.modules[name]
        raise PluginError(f"--plugin {path[:200]}: fails to load: {type(exc).__name__}: {first_line(exc)}") from None
    return module
