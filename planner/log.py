"""The event log: one JSON object per line, flushed as it is written.

Every planner event (task start, request, evaluation with every ratio, grant,
rejection, preemption, report, belief update, actuator action, task end) becomes one
record ``{"t": seconds, "event": kind, ...}``.  Each line is written and flushed
whole, so a run cut off mid-way leaves a log whose every line is valid JSON.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, TextIO

from .events import Event, EventKind


class EventLog:
    """Collects events in memory and, when given a stream or path, writes them as JSON lines.

    ``keep=False`` keeps nothing in memory: with no sink either, events are dropped
    as they come (a study's thousands of episodes need their rows, not their logs).
    """

    def __init__(self, sink: TextIO | str | Path | None = None, keep: bool = True) -> None:
        self.records: list[dict[str, Any]] = []
        self.keep = keep
        self._own = isinstance(sink, (str, Path))
        self._stream: TextIO | None = (open(sink, "w", encoding="utf-8")  # noqa: SIM115 - closed by close()
                                       if isinstance(sink, (str, Path)) else sink)

    @property
    def writes(self) -> bool:
        """Whether an event written is kept or written anywhere (a caller may skip making a costly one)."""
        return self.keep or self._stream is not None

    def write(self, t: float, event: Event) -> None:
        """Record ``event`` at ``t`` seconds: in memory (unless not kept), and as one flushed JSON line."""
        if not self.writes:
            return
        record = {"t": round(float(t), 9), "event": event.kind.value, **event.fields()}
        if self.keep:
            self.records.append(record)
        if self._stream is not None:
            self._stream.write(json.dumps(record, allow_nan=False) + "\n")
            self._stream.flush()

    def of(self, kind: EventKind | str) -> list[dict[str, Any]]:
        """The records of one kind of event, in order; an unknown kind is a ``ValueError``."""
        wanted = EventKind(kind).value
        return [r for r in self.records if r["event"] == wanted]

    def close(self) -> None:
        if self._own and self._stream is not None:
            self._stream.close()
            self._stream = None
