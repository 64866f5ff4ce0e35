"""The planner trusts no module: every protocol violation is refused, logged, and the task goes on."""

import asyncio
import json
import math

import pytest

from sensorplan.descriptions.loader import load
from sensorplan.descriptions.model import Request
from sensorplan.planner.clock import RealClock, SimulatedClock
from sensorplan.planner.control import PlannerConfig, TaskControl
from sensorplan.planner.log import EventLog
from sensorplan.planner.modules import Reported, Requested
from support.probe import probe_files

FILES = probe_files({"good": 0.9, "bad": 0.8}, sensors=("arm", "eye"))


@pytest.fixture
def descriptions(tmp_path):
    for name, text in FILES.items():
        (tmp_path / name).write_text(text)
    return load(sorted(tmp_path.glob("*.desc")))


class World:
    def __init__(self):
        self.level = 0.5
        self.applied = []

    def variables(self):
        return {"level": self.level}

    def apply(self, changes):
        self.applied.append(dict(changes))


class Module:
    """A well-behaved module unless told otherwise: asks for its sensor once, reports 'yes'."""

    def __init__(self, name, sensor="arm", seconds=1.0, when=0.0):
        self.name, self.sensor, self.seconds, self.when = name, sensor, seconds, when
        self.events = []

    def start(self, link):
        link.request(Request(self.name, {self.sensor: self.seconds}), self.when)

    def granted(self, grant, link):
        self.events.append("granted")
        link.report(grant, "yes", grant.duration)

    def rejected(self, request, decision, link):
        self.events.append(f"rejected {decision.reason}")

    def preempted(self, grant, link):
        self.events.append("preempted")

    def updated(self, link):
        self.events.append("updated")

    def stop(self, link):
        self.events.append("stop")


def run(descriptions, modules, config=PlannerConfig(), clock=None):
    log = EventLog()
    world = World()

    async def go():
        control = TaskControl(descriptions, "probe", modules, world, clock or SimulatedClock(), log, config)
        return await control.run(), control

    result, control = asyncio.run(go())
    # Whatever happened, the log is valid JSON line by line.
    for record in log.records:
        json.dumps(record, allow_nan=False)
    return result, control, log, world


def errors(log):
    return [(r["module"], r["fault"]) for r in log.of("protocol_error")]


def ended_normally(result, log):
    assert result.actuator_action in ("act", "skip")
    assert log.of("actuator_action") and log.of("task_end")


def test_a_report_for_a_request_not_granted_is_refused_and_moves_no_belief(descriptions):
    class Forger(Module):
        def start(self, link):
            link.clock.post(0.5, Reported("bad", 999, "yes"))

    result, control, log, _ = run(descriptions, [Forger("bad")])
    assert errors(log) == [("bad", "not_granted")]
    assert not log.of("belief_update") and control.findings == ()
    ended_normally(result, log)


def test_a_report_on_another_modules_grant_is_refused(descriptions):
    class Thief(Module):
        def start(self, link):
            link.request(Request("bad", {"eye": 1.0}), 0.0)

        def granted(self, grant, link):
            link.clock.post(0.1, Reported("bad", grant.id - 1, "no"))  # the other module's grant

    good = Module("good", seconds=5.0)
    result, control, log, _ = run(descriptions, [good, Thief("bad")])
    assert ("bad", "not_granted") in errors(log)
    assert [r["module"] for r in log.of("report")] == ["good"]
    ended_normally(result, log)


def test_a_request_for_another_modules_model_is_refused(descriptions):
    result, control, log, _ = run(descriptions, [Module("good"), _asking("bad", Request("good", {"eye": 1.0}))])
    assert errors(log) == [("bad", "foreign_model")]
    assert [g["module"] for g in log.of("grant")] == ["good"]
    ended_normally(result, log)


def _asking(name, request):
    class Asker(Module):
        def start(self, link):
            link.clock.post(0.0, Requested(name, request))

    return Asker(name)


@pytest.mark.parametrize("request_, fault", [
    (Request("bad", {"nose": 1.0}), "bad_request"),
    (Request("bad", {"arm": math.nan}), "bad_request"),
    (Request("bad", {"arm": math.inf}), "bad_request"),
    (Request("bad", {"arm": -1.0}), "bad_request"),
    (Request("bad", {}), "bad_request"),
    (Request("nosuchmodel", {"arm": 1.0}), "foreign_model"),
    ("not a request", "bad_request"),
])
def test_a_malformed_request_is_refused_and_never_reaches_the_log_as_data(descriptions, request_, fault):
    result, control, log, _ = run(descriptions, [_asking("bad", request_)])
    assert errors(log) == [("bad", fault)]
    assert not log.of("grant")
    ended_normally(result, log)


def test_messages_from_an_unknown_module_are_refused(descriptions):
    class Impostor(Module):
        def start(self, link):
            link.clock.post(0.0, Requested("ghost", Request("good", {"arm": 1.0})))
            link.clock.post(0.2, Reported("ghost", 1, "yes"))
            link.clock.post(0.1, "junk")

    result, control, log, _ = run(descriptions, [Impostor("bad")])
    assert sorted(errors(log)) == [("ghost", "unknown_module"), ("ghost", "unknown_module"), ("unknown", "unknown_message")]
    ended_normally(result, log)


@pytest.mark.parametrize("report, changes, fault", [
    ("maybe", {}, "unknown_report"),
    (None, {}, "unknown_report"),
    ("yes", {"level": math.nan}, "bad_change"),
    ("yes", {"level": math.inf}, "bad_change"),
    ("yes", {"altitude": 3.0}, "bad_change"),
    ("yes", {"uncertainty": -1.0}, "bad_change"),
])
def test_a_bad_report_is_refused_and_the_world_is_not_changed(descriptions, report, changes, fault):
    class Liar(Module):
        def granted(self, grant, link):
            link.clock.post(grant.duration, Reported(self.name, grant.id, report, changes))

    result, control, log, world = run(descriptions, [Liar("bad")])
    assert errors(log) == [("bad", fault)]
    assert world.applied == [] and not log.of("belief_update")
    assert log.of("repossess")[0]["module"] == "bad"
    ended_normally(result, log)


def test_a_second_report_is_refused(descriptions):
    class Chatty(Module):
        def granted(self, grant, link):
            link.report(grant, "yes", grant.duration)
            link.report(grant, "no", grant.duration + 0.1)

    good = Module("good", sensor="eye", seconds=3.0)
    result, control, log, _ = run(descriptions, [Chatty("bad"), good])
    assert errors(log) == [("bad", "second_report")]
    assert [r["report"] for r in log.of("report") if r["module"] == "bad"] == ["yes"]
    ended_normally(result, log)


@pytest.mark.parametrize("method", ["start", "granted", "updated", "rejected", "stop"])
def test_a_module_that_raises_loses_its_tokens_and_the_task_goes_on(descriptions, method):
    class Broken(Module):
        pass

    def boom(*args):
        raise RuntimeError("sensor on fire")

    broken = Broken("bad", seconds=50.0)
    setattr(broken, method, boom)
    good = Module("good", sensor="eye", seconds=2.0)
    result, control, log, _ = run(descriptions, [broken, good])
    ended_normally(result, log)
    raised = [r for r in log.of("protocol_error") if r["fault"] == "raised"]
    if method in ("start", "granted", "updated", "stop"):
        assert raised and raised[0]["module"] == "bad"
        assert f"{method}() raised RuntimeError: sensor on fire" in raised[0]["message"]
    assert "stop" in good.events
    if method == "granted":
        assert log.of("repossess")[0]["module"] == "bad"
        assert "bad" in control.faulty and result.sensing_time < 50.0


def test_a_faulty_module_gets_no_more_grants_in_the_task(descriptions):
    class Forger(Module):
        def start(self, link):
            link.clock.post(0.0, Reported("bad", 12345, "yes"))
            link.request(Request("bad", {"arm": 1.0}), 0.5)

    result, control, log, _ = run(descriptions, [Forger("bad")])
    assert errors(log) == [("bad", "not_granted")]
    assert not log.of("grant")


def test_a_module_that_never_answers_loses_its_grant_at_the_deadline(descriptions):
    class Silent(Module):
        def granted(self, grant, link):
            self.events.append("granted")

    silent = Silent("bad", seconds=2.0)
    config = PlannerConfig(time_limit=math.inf, deadline_factor=3.0, deadline_slack=1.0)
    result, control, log, _ = run(descriptions, [silent], config)
    (error,) = log.of("protocol_error")
    assert error["fault"] == "no_report" and error["module"] == "bad"
    grant = log.of("grant")[0]
    assert error["t"] == pytest.approx(grant["t"] + 3.0 * 2.0 + 1.0)
    ended_normally(result, log)


def test_with_the_real_clock_and_no_time_limit_a_silent_module_cannot_hold_a_grant_for_ever(descriptions):
    class Silent(Module):
        def granted(self, grant, link):
            self.events.append("granted")

    async def go():
        log = EventLog()
        config = PlannerConfig(time_limit=math.inf, deadline_factor=1.0, deadline_slack=1.0)
        control = TaskControl(descriptions, "probe", [Silent("bad", seconds=1.0)], World(),
                              RealClock(scale=0.01), log, config)
        return await asyncio.wait_for(control.run(), timeout=30.0), log

    result, log = asyncio.run(go())
    assert [r["fault"] for r in log.of("protocol_error")] == ["no_report"]
    ended_normally(result, log)
