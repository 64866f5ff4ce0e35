"""The planners ch. 8's experiment compares: module sets of the door task with the bag, and the hand rules.

* ``paper``: the paper's three modules (finder, beta estimator, pinger);
* ``bag``: the full bag, those three and the camera, the laser scanner and the touch probe;
* ``without-NAME``: the full bag with one module removed, for each of the six;
* ``rules``: the paper's three modules under the hand rules (:mod:`.rules`), no decision analysis.

>>> NAMES[:3], len(NAMES)
(('paper', 'bag', 'without-finder'), 9)
>>> configuration("without-lidar").modules
('finder', 'beta_est', 'pinger', 'camera', 'touch')
"""

from __future__ import annotations

from dataclasses import dataclass

from ..facts import MODULES
from .facts import BAG

#: The paper's three modules and the full bag, in the task's order.
PAPER = tuple(m.name for m in MODULES)
FULL = PAPER + tuple(m.name for m in BAG)
#: The name that stands for every configuration, in order (``--planners bag-of-tricks``).
ALL = "bag-of-tricks"


@dataclass(frozen=True)
class Configuration:
    """A planner of the comparison: the door task's modules it may use, and whether the hand rules plan."""

    name: str
    modules: tuple[str, ...]
    rules: bool = False


CONFIGURATIONS = (Configuration("paper", PAPER), Configuration("bag", FULL),
                  *(Configuration(f"without-{m}", tuple(n for n in FULL if n != m)) for m in FULL),
                  Configuration("rules", PAPER, rules=True))
NAMES = tuple(c.name for c in CONFIGURATIONS)


def configuration(name: str) -> Configuration:
    """The configuration called ``name``; ``KeyError`` for another."""
    for c in CONFIGURATIONS:
        if c.name == name:
            return c
    raise KeyError(name)
