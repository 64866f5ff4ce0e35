"""One clock interface for the planner and its modules (ch. 5).

The planner waits for events (requests, reports) with time-outs, and modules post
events after delays.  :class:`SimulatedClock` does this in simulated time, in a fixed
order, without waiting: runs are deterministic and fast.  :class:`RealClock` does it
with asyncio in real time (optionally scaled), each delayed post a concurrent task,
as modules on other processors would behave.  Both are awaited the same way.

>>> import asyncio
>>> clock = SimulatedClock()
>>> clock.post(2.0, "report")
>>> asyncio.run(clock.next_event(timeout=1.0)), clock.now()
(None, 1.0)
>>> asyncio.run(clock.next_event(timeout=5.0)), clock.now()
('report', 2.0)
"""

from __future__ import annotations

import asyncio
import heapq
import itertools
import math
from typing import Any, Protocol


class Clock(Protocol):
    """What the planner and modules need of time: now, delayed posts, waiting for the next event."""

    def now(self) -> float:
        """Seconds since the clock started."""

    def post(self, delay: float, event: Any) -> None:
        """Deliver ``event`` to the planner ``delay`` seconds from now."""

    async def next_event(self, timeout: float | None = None) -> Any | None:
        """The next event, or None when ``timeout`` seconds pass first (None: wait for ever)."""

    async def sleep(self, seconds: float) -> None:
        """Let ``seconds`` pass (a motion between tasks; no events are expected meanwhile)."""


class SimulatedClock:
    """Discrete-event time: events in a heap, time jumping from one to the next."""

    def __init__(self) -> None:
        self._now = 0.0
        self._queue: list[tuple[float, int, Any]] = []
        self._order = itertools.count()

    def now(self) -> float:
        return self._now

    def post(self, delay: float, event: Any) -> None:
        heapq.heappush(self._queue, (self._now + max(0.0, float(delay)), next(self._order), event))

    async def next_event(self, timeout: float | None = None) -> Any | None:
        deadline = math.inf if timeout is None else self._now + timeout
        if self._queue and self._queue[0][0] <= deadline:
            at, _, event = heapq.heappop(self._queue)
            self._now = max(self._now, at)
            return event
        if math.isinf(deadline):
            raise RuntimeError("waiting for ever: no event will ever come")
        self._now = deadline
        return None

    async def sleep(self, seconds: float) -> None:
        self._now += max(0.0, float(seconds))


class RealClock:
    """asyncio time: ``scale`` real seconds per planner second (1.0: real time).

    Must be used inside a running event loop (``asyncio.run``).
    """

    def __init__(self, scale: float = 1.0) -> None:
        self.scale = float(scale)
        self._loop = asyncio.get_running_loop()
        self._start = self._loop.time()
        self._queue: asyncio.Queue[Any] = asyncio.Queue()
        self._tasks: set[asyncio.Task[None]] = set()

    def now(self) -> float:
        return (self._loop.time() - self._start) / self.scale

    def post(self, delay: float, event: Any) -> None:
        async def later() -> None:
            await asyncio.sleep(max(0.0, delay) * self.scale)
            self._queue.put_nowait(event)

        task = self._loop.create_task(later())
        self._tasks.add(task)
        task.add_done_callback(self._tasks.discard)

    async def next_event(self, timeout: float | None = None) -> Any | None:
        try:
            return await asyncio.wait_for(self._queue.get(), None if timeout is None else timeout * self.scale)
        except TimeoutError:
            return None

    async def sleep(self, seconds: float) -> None:
        await asyncio.sleep(max(0.0, seconds) * self.scale)

    def cancel(self) -> None:
        """Drop every event still on its way (the task is over)."""
        for task in list(self._tasks):
            task.cancel()
