"""A world's task state machine (fig. 4.1) around the planning task: a plug-in world's motions run before
and after the planner, are printed and logged, and a machine that is broken, loops, never plans or whose
motion fails ends the run with a one-line error naming the world (exit 2)."""

import json

import pytest

from support.cli import run_cli as run
from support.cli import script
from sensorplan.descriptions.loader import library_files

TASK = [*(str(p) for p in library_files("factory")), "--task", "inspect_machine"]

#: A factory world whose robot walks to the machine, plans, then walks back; each motion takes 5 s.
WALKING = '''
from sensorplan.planner.tec import TaskStateMachine
from sensorplan.sim.task_world import TaskWorld

class Walking(TaskWorld):
    def task_machine(self, plan, clock, log):
        async def walk_there():
            await clock.sleep(5.0)
            return "at-machine"
        async def walk_back():
            await clock.sleep(5.0)
            return "home"
        return TaskStateMachine(
            name="inspect-and-return",
            states={"walk-there": walk_there, "inspect": plan, "walk-back": walk_back},
            transitions={("walk-there", "at-machine"): "inspect", ("walk-back", "home"): "done",
                         **{("inspect", a): "walk-back" for a in ("run", "service", "replace")}},
            start="walk-there", exits=frozenset({"done"}))

WORLDS = {"walking": Walking.open}
'''


def test_a_world_runs_the_planning_task_inside_its_own_task_state_machine(capsys, tmp_path):
    path = script(tmp_path, WALKING)
    log = tmp_path / "events.jsonl"
    code, out, err = run(capsys, "run", *TASK, "--plugin", path, "--world", "walking", "--seed", "3",
                         "--log", str(log), "--json")
    assert code == 0, err
    doc = json.loads(out)
    action = doc["actuator_action"]
    assert doc["tec"] == [{"state": "walk-there", "event": "at-machine"}, {"state": "inspect", "event": action},
                          {"state": "walk-back", "event": "home"}, {"state": "done"}]
    events = [json.loads(line) for line in log.read_text().splitlines()]
    states = [e["state"] for e in events if e["event"] == "tec_state"]
    assert states == ["walk-there", "inspect", "walk-back"]
    assert events[-2]["event"] == "tec_done" and events[-2]["exit"] == "done"
    assert events[-1]["event"] == "outcome" and events[-1]["actuator_action"] == action
    # The same run in the model world plans alike: the motions change nothing the planner sees.
    code, plain, _ = run(capsys, "run", *TASK, "--seed", "3", "--json")
    plain = json.loads(plain)
    assert plain["actions"] == doc["actions"] and plain["actuator_action"] == action
    # ... and starts once the robot is there, 5 s later.
    assert [c["t"] for c in doc["cycles"]] == pytest.approx([c["t"] + 5.0 for c in plain["cycles"]])
    code, text, _ = run(capsys, "run", *TASK, "--plugin", path, "--world", "walking", "--seed", "3")
    assert text.rstrip().endswith(f"task state machine: walk-there -> at-machine, inspect -> {action}, "
                                  "walk-back -> home; ended in done")
    assert "task state machine" not in run(capsys, "run", *TASK, "--seed", "3")[1]


@pytest.mark.parametrize("change, message", [
    (("return TaskStateMachine(", "return 42 or TaskStateMachine("),
     "world plug-in 'walking': task_machine() must return a TaskStateMachine with the planning task as one of "
     "its states"),
    (('"inspect": plan,', '"inspect": walk_back,'),
     "task_machine() must return a TaskStateMachine with the planning task as one of its states"),
    (('await clock.sleep(5.0)\n            return "at-machine"', 'raise OSError("the aisle is blocked")'),
     "world plug-in 'walking': its task 'walk-there' raised OSError: the aisle is blocked"),
    (('return "at-machine"', 'return 7'),
     "world plug-in 'walking': its task 'walk-there' ended with int, not an event's name"),
    (('return "at-machine"', 'return "lost"'),
     "the world's task state machine inspect-and-return: no transition from 'walk-there' on 'lost'"),
    (('("walk-back", "home"): "done"', '("walk-back", "home"): "walk-back"'),
     "inspect-and-return: 10000 transitions without reaching an exit"),
    (('start="walk-there"', 'start="nowhere"'),
     "inspect-and-return: no task for the state 'nowhere'"),
    (('exits=frozenset({"done"})', 'exits=frozenset({"done", "walk-there"})'),
     "inspect-and-return ended in 'walk-there' without planning the task"),
])
def test_a_broken_task_state_machine_ends_the_run_with_a_message_naming_it(capsys, tmp_path, change, message):
    old, new = change
    assert old in WALKING
    path = script(tmp_path, WALKING.replace(old, new))
    code, out, err = run(capsys, "run", *TASK, "--plugin", path, "--world", "walking")
    assert code == 2 and message in err and out == ""
