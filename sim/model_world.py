"""The model world: appendices B-D's measured behaviours as rules.

A door at angle beta (degrees) in a doorway; a robot whose position estimate has an
uncertainty (metres, the state variable the planner sees) and a true error it does
not see.  The three purposive modules behave as their appendices report:

* door finder (B.5): with an uncertainty under 50 cm it fixes the position to
  under 10 cm (reports ``pos_ok``); beyond, it fails (``pos_bad``).  100 s.
* beta estimator (C.4): reads beta within +-2 degrees while the true position error
  is under 30 cm; beyond, it sees the wall beside the door (beta about 0).  It
  reports ``shut`` when the reading is under 60 degrees.  8 s.
* door pinger (D.2-D.3): a daemon that asks for the sonars only when its beam,
  widened by the heading uncertainty, clears the door posts dilated by the
  positional uncertainty; it detects a closed door iff beta <= 15 degrees and pings
  once per door.  Under 1 s.

A door is closed for the robot when beta < 60 degrees (Table 7.2).  The robot
starts with its true error equal to its uncertainty (the world is as bad as the
robot believes), and a position fix leaves the true error within the new
uncertainty.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from .asking import AskingModule

#: A door is closed for the robot below this angle (Table 7.2).
CLOSED_BELOW_DEG = 60.0


@dataclass(frozen=True)
class DoorGeometry:
    """The doorway and the pinger's view of it (D.2, fig. D.1)."""

    width: float = 0.90                 # metres between the door posts
    ping_distance: float = 1.20         # metres from the sonar to the doorway
    beam_opening_deg: float = 30.0      # the sonars' opening angle (D.4: +-15 degrees)
    heading_uncertainty_deg: float = 1.0

    def beam_clears(self, uncertainty: float) -> bool:
        """The expanded beam fits between the posts dilated by the positional uncertainty."""
        half = math.radians(self.beam_opening_deg / 2 + self.heading_uncertainty_deg)
        return 2 * self.ping_distance * math.tan(half) + 2 * uncertainty <= self.width


@dataclass
class ModelWorld:
    """The truth of the model world, and the robot's belief about its position."""

    beta: float
    uncertainty: float
    seed: int = 0
    geometry: DoorGeometry = DoorGeometry()
    true_error: float = field(init=False)
    pinged: bool = False

    def __post_init__(self) -> None:
        self.true_error = self.uncertainty
        self.rng = np.random.default_rng(self.seed)

    # -- what the planner sees -----------------------------------------------------------
    def variables(self) -> Mapping[str, float]:
        return {"uncertainty": self.uncertainty}

    def apply(self, changes: Mapping[str, float]) -> None:
        """A module's report changes the robot's state (a position fix sets the uncertainty)."""
        if "uncertainty" in changes:
            self.uncertainty = float(changes["uncertainty"])
            self.true_error = min(self.true_error, self.uncertainty)

    # -- what the modules sense ----------------------------------------------------------
    def door_closed(self) -> bool:
        return self.beta < CLOSED_BELOW_DEG


class ModelFinder(AskingModule):
    """The door finder (appendix B): a pose fix within its range."""

    name, model = "finder", "finder_sonars"
    times = {"vehicle": 100.0, "sonars": 100.0}
    RANGE = 0.50   # metres (B.5)
    FIXED = 0.05   # metres: the uncertainty after a fix, under B.5's 10 cm

    def work(self) -> tuple[str, dict[str, float]]:
        if self.world.uncertainty < self.RANGE:
            return "pos_ok", {"uncertainty": self.FIXED}
        return "pos_bad", {}


class ModelBetaEstimator(AskingModule):
    """The beta estimator (appendix C): the longest stripe's angle, or the wall's."""

    name, model = "beta_est", "beta_est_linestriper"
    times = {"vehicle": 8.0, "sonars": 8.0, "linestriper": 8.0}
    SEES_DOOR_BELOW = 0.30  # metres of true position error (C.4, fig. C.8)

    def work(self) -> tuple[str, dict[str, float]]:
        noise = float(self.world.rng.uniform(-2.0, 2.0))
        seen = self.world.beta if self.world.true_error < self.SEES_DOOR_BELOW else 0.0
        reading = max(0.0, seen + noise)
        return ("shut" if reading < CLOSED_BELOW_DEG else "up"), {}


class ModelPinger(AskingModule):
    """The door pinger (appendix D): a daemon with one ping per door."""

    name, model = "pinger", "pinger_sonars"
    times = {"sonars": 1.0}
    DETECTS_UP_TO = 15.0  # degrees (D.3)

    def wants_sensors(self) -> bool:
        return not self.world.pinged and self.world.geometry.beam_clears(self.world.uncertainty)

    def work(self) -> tuple[str, dict[str, float]]:
        self.world.pinged = True
        self.done = True
        return ("shut" if self.world.beta <= self.DETECTS_UP_TO else "up"), {}


def modules(world: ModelWorld) -> list[AskingModule]:
    """The three purposive modules of chapter 7 in the model world."""
    return [ModelFinder(world), ModelBetaEstimator(world), ModelPinger(world)]
