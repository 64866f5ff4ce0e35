"""Plug-in modules behind a deadline: one that blocks in any call is cut off as `blocked` and the task goes on,
check-module says so, nothing of a module's objects runs on the planner's thread, and a guarded module that
keeps the protocol plans as it would unguarded."""

import asyncio
import json
import threading
import time

import pytest

from sensorplan.cli.main import main
from sensorplan.descriptions.loader import library_files, load_library
from sensorplan.descriptions.model import Request
from sensorplan.planner.clock import SimulatedClock
from sensorplan.planner.control import TaskControl
from sensorplan.planner.log import EventLog
from sensorplan.planner.module_guard import GuardedModule
from sensorplan.sim.task_world import TaskWorld

FACTORY = [str(p) for p in library_files("factory")]
D = load_library("factory")
REQUESTS = tuple(m.default_request() for m in D.models.values())


class Thermo:
    """The factory's thermometer as a module: asks once, reports what the robot reads."""

    def __init__(self, robot, request, hang_in=None, release=None):
        self.name, self.robot, self.request = "thermo", robot, request
        self.hang_in, self.release = hang_in, release or threading.Event()

    def _maybe_hang(self, method):
        if method == self.hang_in:
            self.release.wait(60)  # blocks: the planner must not wait for it

    def start(self, link):
        self._maybe_hang("start")
        link.request(self.request, 0.05)

    def granted(self, grant, link):
        self._maybe_hang("granted")
        link.report(grant, self.robot.reading(grant.request), grant.duration, {})

    def rejected(self, request, decision, link):
        self._maybe_hang("rejected")

    def preempted(self, grant, link):
        self._maybe_hang("preempted")

    def updated(self, link):
        self._maybe_hang("updated")

    def stop(self, link):
        self._maybe_hang("stop")


def run_with(module_for, truth=None, requests=REQUESTS):
    world = TaskWorld.of(D, "inspect_machine", requests, truth=truth or {"machine": "machine_worn"}, seed=3)
    others = [m for m in world.modules() if m.name != "thermo"]
    thermo = module_for(world)
    log = EventLog()
    result = asyncio.run(TaskControl(D, "inspect_machine", [thermo, *others], world, world.clock(), log).run())
    return result, log


def thermo_request():
    return next(r for r in REQUESTS if r.model == "thermo")


@pytest.mark.parametrize("method", ["start", "granted", "updated", "stop"])
def test_a_plug_in_module_that_blocks_is_cut_off_and_the_task_goes_on(method):
    release = threading.Event()
    started = time.monotonic()
    result, log = run_with(lambda world: GuardedModule(
        Thermo(next(m for m in world.modules() if m.name == "thermo").robot, thermo_request(), method, release),
        deadline=0.2), requests=(thermo_request(),))  # the thermometer alone: it is granted
    release.set()
    faults = log.of("protocol_error")
    assert [(f["module"], f["fault"]) for f in faults] == [("thermo", "blocked")]
    assert f"{method}() did not return within 0.2 s" in faults[0]["message"]
    assert result.actuator_action in ("run", "service", "replace") and log.of("task_end")
    assert time.monotonic() - started < 10


def test_a_guarded_module_that_keeps_the_protocol_plans_as_it_would_unguarded():
    def plain(world):
        return Thermo(next(m for m in world.modules() if m.name == "thermo").robot, thermo_request())

    unguarded, log_a = run_with(plain)
    guarded, log_b = run_with(lambda world: GuardedModule(plain(world)))
    assert (guarded.actions, guarded.actuator_action) == (unguarded.actions, unguarded.actuator_action)
    assert [r["event"] for r in log_b.records] == [r["event"] for r in log_a.records]
    assert not log_b.of("protocol_error")


def test_nothing_of_a_modules_objects_runs_on_the_planners_thread():
    planner = threading.current_thread()
    ran_on = []

    class Changes(dict):
        """Empty, and telling which thread reads it."""

        def items(self):
            ran_on.append(threading.current_thread())
            return super().items()

    class Telling(Thermo):
        def granted(self, grant, link):
            link.report(grant, self.robot.reading(grant.request), grant.duration, Changes())

    def telling(world):
        return GuardedModule(Telling(next(m for m in world.modules() if m.name == "thermo").robot, thermo_request()))

    result, log = run_with(telling, requests=(thermo_request(),))
    assert ran_on and planner not in ran_on
    assert [r["module"] for r in log.of("report")] == ["thermo"] and not log.of("protocol_error")


def test_a_name_that_blocks_is_a_fault_not_a_hang():
    class Slow(Thermo):
        @property
        def name(self):
            time.sleep(30)
            return "thermo"

        @name.setter
        def name(self, value):
            pass

    started = time.monotonic()
    guarded = GuardedModule(Slow(None, thermo_request()), deadline=0.2)
    with pytest.raises(TimeoutError, match="name\\(\\) did not return within 0.2 s"):
        guarded.name
    assert time.monotonic() - started < 5


BLOCKING = '''
import threading, time
class Stuck:
    def __init__(self, context):
        self.name, self.robot, self.request = context.name, context.robot, context.requests[0]
    def start(self, link):
        link.request(self.request, 0.05)
    def granted(self, grant, link):
        time.sleep(60)
    def rejected(self, request, decision, link): pass
    def preempted(self, grant, link): pass
    def updated(self, link): pass
    def stop(self, link): pass
MODULES = {"stuck": Stuck}
'''


def test_run_and_check_module_cut_off_a_plug_in_that_blocks(capsys, tmp_path, monkeypatch):
    from sensorplan.planner import module_guard

    monkeypatch.setattr(module_guard, "CALL_DEADLINE", 0.3)
    path = tmp_path / "stuck.py"
    path.write_text(BLOCKING)
    started = time.monotonic()
    code = main(["run", *FACTORY, "--task", "inspect_machine", "--plugin", str(path), "--module", "thermo=stuck",
                 "--request", "thermo:arm=1+thermometer=2", "--json", "--log", str(tmp_path / "log.jsonl")])
    out, err = capsys.readouterr()
    assert code == 0, err
    faults = [json.loads(line) for line in (tmp_path / "log.jsonl").read_text().splitlines()
              if '"protocol_error"' in line]
    assert [(f["module"], f["fault"]) for f in faults] == [("thermo", "blocked")]
    code = main(["check-module", "stuck:thermo", *FACTORY, "--task", "inspect_machine", "--plugin", str(path)])
    out, err = capsys.readouterr()
    assert code == 2 and "a call that did not return within its deadline: granted() did not return" in out + err
    assert time.monotonic() - started < 30


def test_a_guarded_modules_thread_ends_when_the_task_tells_it_to_stop():
    made = []

    def plain(world):
        made.append(GuardedModule(Thermo(next(m for m in world.modules() if m.name == "thermo").robot,
                                         thermo_request())))
        return made[-1]

    threads_before = set(threading.enumerate())
    run_with(plain)
    (guarded,) = made
    assert guarded._thread is None
    for thread in set(threading.enumerate()) - threads_before:
        if thread.name == "plug-in module":
            thread.join(2)
            assert not thread.is_alive()
