"""The door experiment's facts, defined once (chapter 7, Table 7.1, appendices B-D).

Both worlds, their modules, the door scenarios and the calibration read them from
here: the three purposive modules with their models and the times they ask for
(Table 7.1), the doorway's width, the angle below which a door is closed for the
robot and the angle up to which the pinger hears a closed door.

>>> [(m.name, m.model, m.duration) for m in MODULES]
[('finder', 'finder_sonars', 100.0), ('beta_est', 'beta_est_linestriper', 8.0), ('pinger', 'pinger_sonars', 0.5)]
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType


@dataclass(frozen=True)
class ModuleFacts:
    """A purposive module of chapter 7: its name, its model and the seconds it asks for per sensor."""

    name: str
    model: str
    times: Mapping[str, float] = field(default_factory=dict)

    def __post_init__(self) -> None:
        object.__setattr__(self, "times", MappingProxyType(dict(self.times)))

    @property
    def duration(self) -> float:
        """How long the module works when granted: its longest time asked for."""
        return max(self.times.values())


#: Table 7.1: the door finder drives and scans for about 100 s (appendix B).
FINDER = ModuleFacts("finder", "finder_sonars", {"vehicle": 100.0, "sonars": 100.0})
#: Table 7.1: the beta estimator drives to its set-point and reads the stripe, about 8 s (appendix C).
BETA_EST = ModuleFacts("beta_est", "beta_est_linestriper", {"vehicle": 8.0, "sonars": 8.0, "linestriper": 8.0})
#: Table 7.1: the door pinger pings once, in "<= 1 sec" (appendix D); half a second.
PINGER = ModuleFacts("pinger", "pinger_sonars", {"sonars": 0.5})
MODULES = (FINDER, BETA_EST, PINGER)

#: The task the modules serve (appendix A.2).
TASK = "door_traverser"

#: Metres between the door posts (B.2: the doorway's model is known "exactly").
DOOR_WIDTH = 0.90
#: A door is closed for the robot below this angle, in degrees (Table 7.2).
CLOSED_BELOW_DEG = 60.0
#: The pinger hears a closed door up to this angle from the doorway's plane, in degrees (D.3).
PINGER_HEARS_UP_TO_DEG = 15.0

#: Table 7.2's levels of positional uncertainty on arrival at the door, in metres (sim/door.py says why).
UNCERTAINTY = {"small": 0.05, "medium": 0.18, "large": 0.40}

#: The drive from room A to the door: metres, metres per second, and the growth of
#: the position's standard deviation per metre driven (odometry).
APPROACH_DISTANCE = 3.0
APPROACH_SPEED = 0.3
ODOMETRY_GROWTH = 0.01


#: The door angles a door can have, in degrees.
BETA_RANGE = (0.0, 180.0)


def check_beta(beta: float) -> float:
    """``beta`` if it is a door angle (a finite number of degrees in :data:`BETA_RANGE`), else ``ValueError``.

    The one check of a door angle, for every command and both worlds.

    >>> check_beta(90.0)
    90.0
    >>> try:
    ...     check_beta(200)
    ... except ValueError as exc:
    ...     print(exc)
    a door angle is between 0 and 180 degrees
    """
    low, high = BETA_RANGE
    if isinstance(beta, bool) or not isinstance(beta, (int, float)) or not low <= beta <= high:
        raise ValueError(f"a door angle is between {low:g} and {high:g} degrees")
    return float(beta)


def door_closed(beta: float) -> bool:
    """Whether a door at ``beta`` degrees is closed for the robot (Table 7.2)."""
    return beta < CLOSED_BELOW_DEG
