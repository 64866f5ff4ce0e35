"""Task execution control as a discrete event system (figs. 4.1-4.2)."""

import asyncio

import pytest

from sensorplan.planner.clock import SimulatedClock
from sensorplan.planner.log import EventLog
from sensorplan.planner.tec import TaskStateMachine, drive_from_room_a_to_room_b


def _machine(action):
    async def go_to_door():
        return "at-door"

    async def traverse_door():
        return action

    return drive_from_room_a_to_room_b(go_to_door, traverse_door)


@pytest.mark.parametrize("action, exit_state", [("go", "room-B"), ("abort", "aborted")])
def test_drive_from_room_a_to_room_b_goes_to_the_door_then_traverses_it(action, exit_state):
    m, log = _machine(action), EventLog()
    assert asyncio.run(m.run(SimulatedClock(), log)) == exit_state
    assert m.path == [("go-to-door", "at-door"), ("traverse-door", action)]
    assert [r["state"] for r in log.of("tec_state")] == ["go-to-door", "traverse-door"]


def test_an_event_with_no_transition_is_an_error():
    async def stuck():
        return "lost"

    m = TaskStateMachine("t", {"a": stuck}, {}, "a", frozenset({"z"}))
    with pytest.raises(RuntimeError, match="no transition from 'a' on 'lost'"):
        asyncio.run(m.run(SimulatedClock(), EventLog()))
