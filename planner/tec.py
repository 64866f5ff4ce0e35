"""Task execution control as a discrete event system (sec. 4.1, figs. 4.1-4.2).

A task state machine runs one state at a time; a state is a task (a motion, or a
planning-level task run by the sensor planner) that ends with an event, and the
transitions say where each event leads.  ``drive-from-room-A-to-room-B`` is
``go-to-door`` (a motion task) then ``traverse-door`` (the sensor planner's task),
ending in room B when the planner's actuator action is ``go`` and aborted otherwise.
"""

from __future__ import annotations

from collections.abc import Awaitable, Callable, Mapping
from dataclasses import dataclass, field

from .clock import Clock
from .events import TecDoneEvent, TecStateEvent, TecTaskEvent
from .log import EventLog

Task = Callable[[], Awaitable[str]]


@dataclass
class TaskStateMachine:
    """A task state machine (fig. 4.1): tasks as states, their ending events as transitions."""

    name: str
    states: Mapping[str, Task]
    transitions: Mapping[tuple[str, str], str]
    start: str
    exits: frozenset[str]
    path: list[tuple[str, str]] = field(default_factory=list)

    async def run(self, clock: Clock, log: EventLog) -> str:
        """Run from ``start`` to an exit; return the exit reached."""
        state = self.start
        log.write(clock.now(), TecTaskEvent(self.name))
        while state not in self.exits:
            log.write(clock.now(), TecStateEvent(self.name, state))
            event = await self.states[state]()
            self.path.append((state, event))
            if (state, event) not in self.transitions:
                raise RuntimeError(f"{self.name}: no transition from {state!r} on {event!r}")
            state = self.transitions[(state, event)]
        log.write(clock.now(), TecDoneEvent(self.name, state))
        return state


def drive_from_room_a_to_room_b(go_to_door: Task, traverse_door: Task) -> TaskStateMachine:
    """Fig. 4.2: go to the door, then traverse it (or abort)."""
    return TaskStateMachine(
        name="drive-from-room-A-to-room-B",
        states={"go-to-door": go_to_door, "traverse-door": traverse_door},
        transitions={("go-to-door", "at-door"): "traverse-door",
                     ("traverse-door", "go"): "room-B",
                     ("traverse-door", "abort"): "aborted"},
        start="go-to-door",
        exits=frozenset({"room-B", "aborted"}),
    )
