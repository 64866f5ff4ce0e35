"""The planner trusts no module: every protocol violation is refused, logged, and the task goes on."""

import asyncio
import json
import math
from types import SimpleNamespace

import pytest

from sensorplan.descriptions.loader import load
from sensorplan.descriptions.model import Request
from sensorplan.planner.clock import RealClock, SimulatedClock
from sensorplan.planner.control import PlannerConfig, TaskControl
from sensorplan.planner.log import EventLog
from sensorplan.planner.modules import Reported, Requested
from support.interrupts import command_line_handlers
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
            link.report(SimpleNamespace(id=999), "yes", 0.5)

    result, control, log, _ = run(descriptions, [Forger("bad")])
    assert errors(log) == [("bad", "not_granted")]
    assert not log.of("belief_update") and control.findings == ()
    ended_normally(result, log)


def test_a_report_on_another_modules_grant_is_refused(descriptions):
    class Thief(Module):
        def start(self, link):
            link.request(Request("bad", {"eye": 1.0}), 0.0)

        def granted(self, grant, link):
            link.report(SimpleNamespace(id=grant.id - 1), "no", 0.1)  # the other module's grant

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
            link.request(request, 0.0)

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


def test_messages_not_through_a_modules_own_line_are_refused_and_cut_no_one_off(descriptions):
    class Impostor(Module):
        def start(self, link):
            assert not hasattr(link, "clock") and not hasattr(link, "__dict__")
            post = link._post  # what only a module that digs into its line reaches
            post(0.0, Requested("ghost", Request("good", {"arm": 1.0})))
            post(0.1, Requested("good", Request("good", {"arm": 1.0})))  # in the good module's name
            post(0.2, Reported("bad", 1, "yes"))  # in its own name, but not through its line
            post(0.3, "junk")
            with pytest.raises(AttributeError):
                link.module = "good"

    good = Module("good")
    result, control, log, _ = run(descriptions, [Impostor("bad"), good])
    assert sorted(errors(log)) == [("ghost", "unknown_module"), ("unknown", "forged"), ("unknown", "forged"),
                                   ("unknown", "unknown_message")]
    assert control.faulty == set() and [g["module"] for g in log.of("grant")] == ["good"]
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
            link.report(grant, report, grant.duration, changes)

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
            link.report(SimpleNamespace(id=12345), "yes", 0.0)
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


class Moving(World):
    """A world whose state variable moves as modules report."""

    def apply(self, changes):
        super().apply(changes)
        self.level = changes.get("level", self.level)


def run_in(world, descriptions, modules):
    log = EventLog()

    async def go():
        control = TaskControl(descriptions, "probe", modules, world, SimulatedClock(), log)
        return await control.run(), control

    result, control = asyncio.run(go())
    for record in log.records:
        json.dumps(record, allow_nan=False)
    return result, control, log


@pytest.fixture
def python_interrupts():
    """The command line's signal handlers, under which a real interrupt is told from a module's."""
    with command_line_handlers():
        yield


@pytest.mark.parametrize("exc", [SystemExit(3), GeneratorExit(), KeyboardInterrupt(), MemoryError("fake"),
                                 RecursionError("deep")])
@pytest.mark.parametrize("method", ["start", "granted", "updated", "stop"])
def test_anything_a_module_raises_even_a_base_exception_is_its_fault(descriptions, python_interrupts, exc, method):
    broken = Module("bad", seconds=50.0)

    def boom(*args):
        raise exc

    setattr(broken, method, boom)
    good = Module("good", sensor="eye", seconds=2.0)
    result, control, log, _ = run(descriptions, [broken, good])
    ended_normally(result, log)
    raised = [r for r in log.of("protocol_error") if r["fault"] == "raised"]
    assert raised[0]["module"] == "bad" and f"{method}() raised {type(exc).__name__}" in raised[0]["message"]
    assert "bad" in control.faulty and "stop" in good.events


def test_a_real_interrupt_inside_a_module_still_stops_the_task(descriptions, python_interrupts):
    import signal

    class Interrupted(Module):
        def granted(self, grant, link):
            signal.raise_signal(signal.SIGINT)  # Ctrl-C arrives while the module works

    with pytest.raises(KeyboardInterrupt):
        run(descriptions, [Interrupted("bad")])


def test_without_a_python_handler_an_interrupt_a_module_raises_is_taken_as_real(descriptions):
    import signal

    class Raiser(Module):
        def granted(self, grant, link):
            raise KeyboardInterrupt

    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        with pytest.raises(KeyboardInterrupt):
            run(descriptions, [Raiser("bad")])
    finally:
        signal.signal(signal.SIGINT, previous)


def test_a_module_whose_name_raises_is_not_a_string_or_is_taken_is_left_out(descriptions):
    class Nameless(Module):
        @property
        def name(self):
            raise RuntimeError("no name today")

        @name.setter
        def name(self, value):
            pass

    class Numbered(Module):
        pass

    numbered = Numbered("bad")
    numbered.name = 42
    twin = Module("good", sensor="eye")
    good = Module("good")
    result, control, log, _ = run(descriptions, [Nameless("bad"), numbered, good, twin])
    assert [r["message"] for r in log.of("protocol_error")] == [
        "a name that cannot be read, or is not a string: reading its name raised RuntimeError",
        "a name that cannot be read, or is not a string: its name is not a string",
        "a name that cannot be read, or is not a string: a second module named 'good'"]
    assert list(control.modules) == ["good"] and control.modules["good"] is good
    ended_normally(result, log)


@pytest.mark.parametrize("seconds", [1e308, 1e-300, 86_400.5, 1e-7, True])
def test_a_request_for_a_time_beyond_a_day_or_under_a_microsecond_is_refused(descriptions, seconds):
    result, control, log, _ = run(descriptions, [_asking("bad", Request("bad", {"arm": seconds})), Module("good")])
    assert errors(log) == [("bad", "bad_request")]
    assert "expected 1e-06 to 86400" in log.of("protocol_error")[0]["message"]
    assert [g["module"] for g in log.of("grant")] == ["good"]
    ended_normally(result, log)


def test_a_message_with_a_delay_that_is_not_seconds_is_the_modules_fault(descriptions):
    for delay in (math.nan, -1.0, math.inf, 1e30, "soon", None):
        class Late(Module):
            def granted(self, grant, link, delay=delay):
                link.report(grant, "yes", delay)

        result, control, log, _ = run(descriptions, [Late("bad"), Module("good", sensor="eye")])
        assert ("bad", "raised") in errors(log), delay
        assert "delay must be" in log.of("protocol_error")[0]["message"]
        ended_normally(result, log)


def test_what_is_checked_is_what_is_used_copies_of_plain_types(descriptions):
    class Always(str):
        def __eq__(self, other):
            return True

        __hash__ = str.__hash__

    class Shifty(dict):
        """A mapping valid when first read and NaN when read again."""

        reads = 0

        def items(self):
            Shifty.reads += 1
            return [("level", 0.25 if Shifty.reads == 1 else math.nan)]

    class Sneaky(Module):
        def granted(self, grant, link):
            link.report(grant, Always("yes"), grant.duration, Shifty())

    class Liar(Module):
        def granted(self, grant, link):
            link.report(grant, Always("maybe"), grant.duration)

    world = Moving()
    result, control, log = run_in(world, descriptions, [Sneaky("bad"), Liar("good", sensor="eye")])
    assert world.applied == [{"level": 0.25}] and world.level == 0.25
    assert type(log.of("report")[0]["report"]) is str
    assert [(r["module"], r["fault"]) for r in log.of("protocol_error")] == [("good", "unknown_report")]


def test_a_change_in_range_that_leaves_a_table_unevaluable_is_undone_and_cut_off(tmp_path):
    from support.probe import probe_files, write_set

    reader = ('mmodel "good_level" { reports { yes no } world_states { on off }\n'
              '    probs { P( yes | on ) = "0.9 + 0 * (level * level)" P( no | on ) = "0.1" '
              'P( yes | off ) = "0.1" P( no | off ) = "0.9" } }\n')
    descriptions = write_set(tmp_path, probe_files({"bad": 0.8}, modules=["good", "bad"], sensors=("arm", "eye"),
                                                   extra_models=reader))

    class Wrecker(Module):
        def granted(self, grant, link):
            link.report(grant, "yes", grant.duration, {"level": 1e200})  # finite, but level * level is not

    good = Module("good", sensor="eye", seconds=3.0)
    good.start = lambda link: link.request(Request("good_level", {"eye": 3.0}), 0.0)
    world = Moving()
    result, control, log = run_in(world, descriptions, [Wrecker("bad"), good])
    fault, = [r for r in log.of("protocol_error") if r["module"] == "bad"]
    assert fault["fault"] == "bad_change" and "leaves the task unevaluable" in fault["message"]
    assert world.level == 0.5 and world.applied[:2] == [{"level": 1e200}, {"level": 0.5}]  # undone
    assert [f.name for f in control.findings] == ["good_level:eye=3: yes"]  # and its report not taken in
    assert result.actuator_action in ("act", "skip") and "good" in [g["module"] for g in log.of("grant")]
