"""How a bag module is made from a plug-in's context: in the pybullet world only, with its robot view."""

from __future__ import annotations

from typing import TypeVar

from ..plugin_api import ModuleContext
from ..robot import Robot

Module = TypeVar("Module")


def pybullet_module(context: ModuleContext, cls: type[Module], needs: str) -> Module:
    """``cls`` made for the context's robot, which must be the pybullet world's; elsewhere a ``TypeError``
    that says what the module ``needs``."""
    if not isinstance(context.robot, Robot):
        raise TypeError(f"module {context.name} reads {needs}, which only the pybullet worlds have (door-sim, "
                        f"corridor); this world gives it a {type(context.robot).__name__}")
    return cls(context.robot)  # type: ignore[call-arg]
