"""How long a study waits for its cluster: every wait has a deadline, and running out of one says what for.

Connecting to a scheduler and its handshake share ``connect``; an existing
scheduler with no workers gets ``join`` for one to arrive; and once the work is out,
``batch`` is the longest a study waits with no batch of episodes (a chunk of rows)
coming back.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import StrEnum


class Waited(StrEnum):
    """What a study was waiting for when its deadline passed."""

    CONNECT = "no connection"
    HANDSHAKE = "no handshake"
    WORKER = "no worker joined"
    BATCH = "no batch of episodes came back"


@dataclass(frozen=True)
class Deadlines:
    """Seconds to wait for a connection and handshake, a worker to join, and the next batch's rows."""

    connect: float = 10.0
    join: float = 60.0
    batch: float = 600.0

    def __post_init__(self) -> None:
        for name in ("connect", "join", "batch"):
            seconds = getattr(self, name)
            if not (isinstance(seconds, (int, float)) and math.isfinite(seconds) and 0 < seconds <= 86400):
                raise ValueError(f"the {name} deadline must be a number of seconds in (0, 86400], not {seconds!r}")


class ClusterTimeout(TimeoutError):
    """A deadline passed at ``address``: the message says what was waited for, how long, and the flag."""

    def __init__(self, address: str, waited: Waited, seconds: float, hint: str = "") -> None:
        super().__init__(f"{waited} within {seconds:g} s{'; ' + hint if hint else ''}")
        self.address, self.waited, self.seconds = address, waited, seconds
