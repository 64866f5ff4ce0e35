"""Progress watch and task completion (sec. 5.3).

Three safety devices: a limit on the grants a module may get per task (the door
task uses 1, as every row of Table 7.2 shows), detection of a cycle (the same grant
in the same beliefs and state again and again), and a limit on the task's time.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Mapping
from dataclasses import dataclass, field


@dataclass
class ProgressWatch:
    """The three safety devices of sec. 5.3 for one task: grants per module, cycles, and time."""

    grant_limit: int | None = 1
    time_limit: float = 3600.0
    repeats: int = 3
    grants: Counter = field(default_factory=Counter)
    _seen: Counter = field(default_factory=Counter)

    def may_grant(self, module: str) -> bool:
        return self.grant_limit is None or self.grants[module] < self.grant_limit

    def granted(self, module: str) -> None:
        self.grants[module] += 1

    def out_of_time(self, elapsed: float) -> bool:
        return elapsed >= self.time_limit

    def cycling(self, granted: tuple[str, ...], beliefs: Mapping[str, float], state: Mapping[str, float]) -> bool:
        """True once the same grants in the same situation have come ``repeats`` times."""
        if not granted:
            return False
        signature = (granted, tuple(sorted((k, round(v, 9)) for k, v in beliefs.items())),
                     tuple(sorted((k, round(v, 9)) for k, v in state.items())))
        self._seen[signature] += 1
        return self._seen[signature] >= self.repeats
