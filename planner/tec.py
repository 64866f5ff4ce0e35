"""Task execution control as a discrete event system (sec. 4.1, figs. 4.1-4.2).

A task state machine runs one state at a time; a state is a task (a motion, or a
planning-level task run by the sensor planner) that ends with an event, and the
transitions say where each event leads.  ``drive-from-room-A-to-room-B`` is
``go-to-door`` (a motion task) then ``traverse-door`` (the sensor planner's task),
ending in room B when the planner's actuator action is ``go`` and aborted otherwise.
A task with no route of its own runs in :func:`planning_only`: one state, the
planning task, whose actuator action ends it.
"""

from __future__ import annotations

from collections.abc import Awaitable, Callable, Mapping, Sequence
from dataclasses import dataclass, field

from .clock import Clock
from .events import TecDoneEvent, TecStateEvent, TecTaskEvent
from .log import EventLog

Task = Callable[[], Awaitable[str]]

#: The most transitions one run of a machine takes: a machine that cycles for ever is refused, not run.
MAX_STEPS = 10_000


class MachineFault(RuntimeError):
    """A task state machine that cannot go on: an event with no transition, or too many steps."""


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
            if len(self.path) >= MAX_STEPS:
                raise MachineFault(f"{self.name}: {MAX_STEPS} transitions without reaching an exit")
            if state not in self.states:
                raise MachineFault(f"{self.name}: no task for the state {state!r}")
            log.write(clock.now(), TecStateEvent(self.name, state))
            event = await self.states[state]()
            self.path.append((state, event))
            if (state, event) not in self.transitions:
                raise MachineFault(f"{self.name}: no transition from {state!r} on {event!r}")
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


def planning_only(task: str, plan: Task, actions: Sequence[str]) -> TaskStateMachine:
    """The machine of a task run on its own: the planning task ``task`` as its one state, ended by any of its
    actuator actions.

    Examples
    --------
    >>> m = planning_only("lottery", lambda: None, ["L1", "L2"])
    >>> m.start, sorted(m.transitions.items()), sorted(m.exits)
    ('lottery', [(('lottery', 'L1'), 'done'), (('lottery', 'L2'), 'done')], ['done'])
    """
    return TaskStateMachine(name=task, states={task: plan}, transitions={(task, a): "done" for a in actions},
                            start=task, exits=frozenset({"done"}))
