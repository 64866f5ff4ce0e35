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

import numpy as np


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
    ratios = np.fromiter((c.ratio for c in candidates), float, len(candidates))
    ranked = np.argsort(-ratios, kind="stable").tolist()
    decisions: list[Decision | None] = [None] * len(candidates)
    served: set[str] = set()
    for position, i in enumerate(ranked):
        c = candidates[i]
        if not c.ratio > delta:
            for j in ranked[position:]:  # the rest rank lower still
                decisions[j] = Decision(candidates[j].name, False, "below delta")
            break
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
    return decisions  # type: ignore[return-value]
