"""Public names of a package resolved on first use: what keeps ``import sensorplan.X`` (and ``--help``) light.

Each package lists where its public names live (``{name: submodule}``) and takes
its module ``__getattr__`` and ``__dir__`` from :func:`resolver`; a name's
submodule is imported the first time the name is asked for, and the name is then
kept in the package.

>>> getattr_, dir_ = resolver("sensorplan.influence", {"meu": "solver"})
>>> getattr_("meu").__name__, "meu" in dir_()
('meu', True)
"""

from __future__ import annotations

import importlib
import sys
from collections.abc import Callable, Mapping
from typing import Any


def resolver(package: str, where: Mapping[str, str]) -> tuple[Callable[[str], Any], Callable[[], list[str]]]:
    """The ``__getattr__`` and ``__dir__`` of ``package``, whose public names live in ``where``'s submodules."""

    def __getattr__(name: str) -> Any:
        module = where.get(name)
        if module is None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        value = getattr(importlib.import_module(f".{module}", package), name)
        setattr(sys.modules[package], name, value)
        return value

    def __dir__() -> list[str]:
        return sorted(set(vars(sys.modules[package])) | set(where))

    return __getattr__, __dir__
