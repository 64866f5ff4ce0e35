"""The grant rule's closed sets: how a round's requests are granted, and why each was or was not (no numpy).

Kept apart from :mod:`sensorplan.planner.grants` so that the command line can offer
``--grant-rule`` without loading the maths.
"""

from __future__ import annotations

from enum import StrEnum


class GrantReason(StrEnum):
    """Why a request was or was not granted in a round (the values are what users read)."""

    GRANTED = "granted"
    #: Its ratio does not beat EU(A_0) = Delta (eq. 4.3).
    BELOW_DELTA = "below delta"
    #: A better-ranked sensor alternative of the same module was granted (4.4.3).
    ALTERNATIVE_GRANTED = "alternative granted"
    #: A sensor of its set has no free token (4.4.2).
    SENSORS_TAKEN = "sensors taken"
    #: The progress watch allows the module no more grants in this task (sec. 5.3).
    GRANT_LIMIT = "grant limit"
    #: Joint grant rule: worth its cost alone, but not beside the requests granted (sec. 4.4.1).
    REDUNDANT = "redundant with the granted"


class GrantRule(StrEnum):
    """How a round's requests are granted together."""

    #: The paper's: each request by its own ratio EVSI / cost against Delta (eq. 4.3-4.4).
    MYOPIC = "myopic"
    #: Greedy on the value of the requests together: the next grant is the request whose
    #: marginal joint EVSI per cost is best, while that beats Delta (sec. 4.4.1).
    JOINT = "joint"
