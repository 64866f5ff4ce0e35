"""The door scenes: the physical world a door scenario happens in, and how to open one by name.

Two scenes implement :class:`DoorScene`: the rule-based model world
(:mod:`sensorplan.sim.model_world`) and the pybullet world
(:mod:`sensorplan.sim.world`, imported only when it is opened).  A scene knows the
door's angle and the robot's true pose; it is a world of the door task, with a truth,
a clock and a task state machine, as :class:`~sensorplan.sim.door_worlds.DoorWorld`
(``door-model``, ``door-sim``).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Protocol

from sensorplan.planner.modules import PurposiveModule

#: The worlds by name, as ``--world`` takes them.
WORLDS = ("model", "sim")


class DoorScene(Protocol):
    """A scene with a door at angle beta and a robot before it: its state variables, its modules, the drive's
    arrival and the experimenter's view of the position."""

    def variables(self) -> Mapping[str, float]:
        """The state variables the planner sees (``uncertainty``, metres)."""

    def apply(self, changes: Mapping[str, float]) -> None:
        """State changes delivered with a module's report."""

    def arrive(self, uncertainty: float) -> None:
        """The drive from room A is over and the robot is at the door."""

    def modules(self) -> Sequence[PurposiveModule]:
        """The purposive modules, each with a view of the robot (never the world's truth)."""

    def close(self) -> None:
        """Release what the world holds (a pybullet connection)."""

    def position_error(self) -> float:
        """The experimenter's view, never a module's: how far the robot truly is from where it believes, metres."""


def open_world(world: str, beta: float, uncertainty: float, seed: int = 0, shared: bool = False) -> DoorScene:
    """The world named ``world`` with a door at ``beta`` degrees, for a robot arriving with ``uncertainty`` m.

    ``shared``: the pybullet world keeps one DIRECT connection for the whole process
    and rebuilds its scene on it, as a study's worker does episode after episode.

    Examples
    --------
    >>> world = open_world("model", 45.0, 0.18)
    >>> world.arrive(0.18)
    >>> world.variables(), [m.name for m in world.modules()]
    ({'uncertainty': 0.18, 'heading_uncertainty': 2.0}, ['finder', 'beta_est', 'pinger'])
    >>> world.close()
    """
    if world == "model":
        from .model_world import ModelWorld

        return ModelWorld.at_door(beta, uncertainty, seed)
    if world == "sim":
        from .world import World

        return World.at_door(beta, uncertainty, seed, shared)
    raise ValueError(f"world {world!r}: expected one of {', '.join(WORLDS)}")
