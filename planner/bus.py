"""The bus driver's strategy for collecting sensor requests (sec. 5.2, fig. 5.1).

Wait for the first request at most ``first_timeout`` (T); after each request keep
waiting while requests keep arriving, until ``gap`` (Delta t) passes with none; then
plan.  Events that are not requests (reports) are handed to ``on_other`` as they
come and do not end the wait.
"""

from __future__ import annotations

from collections.abc import Awaitable, Callable
from dataclasses import dataclass
from typing import Any

from .clock import Clock


@dataclass(frozen=True)
class BusDriver:
    """When to stop collecting requests and plan (fig. 5.1): T for the first, Delta t between the rest."""

    first_timeout: float = 1.0  # T
    gap: float = 0.25           # Delta t

    async def collect(
        self,
        clock: Clock,
        is_request: Callable[[Any], bool],
        on_other: Callable[[Any], Awaitable[None] | None],
        wait_forever: bool = False,
        limit: float | None = None,
    ) -> list[Any]:
        """The requests that arrive before the bus leaves, in arrival order.

        ``wait_forever`` waits without T for the first event (used while a granted
        module is still working and nothing else can happen before it reports);
        ``limit`` is an absolute time the wait never passes (the task's time limit).
        """
        requests: list[Any] = []
        deadline = None if wait_forever else clock.now() + self.first_timeout
        while True:
            end = deadline if limit is None else (limit if deadline is None else min(deadline, limit))
            timeout = None if end is None else max(0.0, end - clock.now())
            event = await clock.next_event(timeout)
            if event is None:
                return requests
            if is_request(event):
                requests.append(event)
                deadline = clock.now() + self.gap
            else:
                result = on_other(event)
                if result is not None:
                    await result
                if deadline is None:
                    deadline = clock.now() + self.first_timeout
