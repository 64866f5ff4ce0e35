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


def allocate(
    ratios: np.ndarray,
    sensors: Sequence[tuple[str, ...]],
    tokens: Mapping[str, int],
    delta: float,
    groups: Sequence[str | None] | None = None,
) -> tuple[np.ndarray, list[str]]:
    """The grant rule on arrays: ``(granted, reasons)`` in the order given.

    ``ratios[i]`` is request i's ratio, ``sensors[i]`` its sensor set and
    ``groups[i]`` its module.  Going down the ranking (ties to the first listed), a
    request is granted while its ratio beats Delta, every sensor of its set has a
    free token, and no other alternative of its module was granted this round.
    """
    ratios = np.asarray(ratios, dtype=float)
    order = np.argsort(-ratios, kind="stable")
    granted = np.zeros(len(ratios), dtype=bool)
    reasons = ["below delta"] * len(ratios)
    above = int(np.count_nonzero(ratios > delta))
    free = dict(tokens)
    served: set[str] = set()
    for i in order[:above].tolist():
        wanted = sensors[i]
        group = groups[i] if groups is not None else None
        if group is not None and group in served:
            reasons[i] = "alternative granted"
            continue
        taken = [s for s in wanted if free[s] < 1]
        if taken:
            reasons[i] = f"{', '.join(taken)} taken"
            continue
        for s in wanted:
            free[s] -= 1
        if group is not None:
            served.add(group)
        granted[i] = True
        reasons[i] = "granted"
    return granted, reasons


def decide(candidates: Sequence[Candidate], tokens: Mapping[str, int], delta: float) -> list[Decision]:
    """The grant decision for every candidate, in the order given.

    Ties in ratio go to the candidate listed first.  Raises ``KeyError`` for a
    sensor with no token count.
    """
    granted, reasons = allocate(np.fromiter((c.ratio for c in candidates), float, len(candidates)),
                                [c.sensors for c in candidates], tokens, delta, [c.group for c in candidates])
    return [Decision(c.name, bool(g), r) for c, g, r in zip(candidates, granted.tolist(), reasons)]
