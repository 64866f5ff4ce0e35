"""Granting sensors to requests: tokens, whole sensor sets and Delta (sec. 4.2-4.4).

Requests are ranked by their investment ratio, EU(A_i) = EVSI / sum of costs
(eq. 4.4).  Going down the ranking, a request is granted when its ratio beats
EU(A_0) = Delta (eq. 4.3) and every sensor of its set still has a free token; a
set is granted whole or not at all (4.4.2).  With N tokens for a sensor, the N
best requests for it are granted (4.2).

>>> decide([Candidate("pinger", 1.5, ("sonars",)), Candidate("beta", 0.6, ("sonars", "linestriper"))],
...        {"sonars": 1, "linestriper": 1}, delta=0.05)
[Decision(name='pinger', granted=True, reason='granted'), Decision(name='beta', granted=False, reason='sonars taken')]
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass


@dataclass(frozen=True)
class Candidate:
    """A request as the grant rule sees it: its name, ratio (eq. 4.4) and sensor set.

    ``group`` names the purposive module: of one module's requests for different
    sensor alternatives (sec. 4.4.3) at most the best-ranked is granted, so that no
    token is held by an alternative the module would hand back at once.
    """

    name: str
    ratio: float
    sensors: tuple[str, ...]
    group: str | None = None


@dataclass(frozen=True)
class Decision:
    """Whether a request was granted, and why (``granted``, ``below delta`` or ``S taken``)."""

    name: str
    granted: bool
    reason: str


def decide(candidates: Sequence[Candidate], tokens: Mapping[str, int], delta: float) -> list[Decision]:
    """The grant decision for every candidate, in the order given.

    Ties in ratio go to the candidate listed first.  Raises ``KeyError`` for a
    sensor with no token count.
    """
    free = dict(tokens)
    ranked = sorted(range(len(candidates)), key=lambda i: -candidates[i].ratio)
    decisions: dict[int, Decision] = {}
    served: set[str] = set()
    for i in ranked:
        c = candidates[i]
        if not c.ratio > delta:
            decisions[i] = Decision(c.name, False, "below delta")
            continue
        if c.group is not None and c.group in served:
            decisions[i] = Decision(c.name, False, "alternative granted")
            continue
        taken = [s for s in c.sensors if free[s] < 1]
        if taken:
            decisions[i] = Decision(c.name, False, f"{', '.join(taken)} taken")
            continue
        for s in c.sensors:
            free[s] -= 1
        if c.group is not None:
            served.add(c.group)
        decisions[i] = Decision(c.name, True, "granted")
    return [decisions[i] for i in range(len(candidates))]
