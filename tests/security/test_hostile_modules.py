"""Forty kinds of hostile module, each run through the planner beside a good one and through check_module: the
planner logs a protocol error, the task goes on to its actuator action, the good module is never cut off, and
check_module refuses the hostile one within its deadline, never hanging or crashing."""

import asyncio
import json
import math
import time
from collections.abc import Mapping

import pytest

from sensorplan.descriptions.loader import load
from sensorplan.descriptions.model import Request
from sensorplan.planner.clock import SimulatedClock
from sensorplan.planner.conformance import ModuleCheckError, check_module
from sensorplan.planner.control import TaskControl
from sensorplan.planner.log import EventLog
from sensorplan.planner.modules import Reported, Requested
from sensorplan.planner.module_guard import GuardedModule
from support.interrupts import command_line_handlers
from support.probe import probe_files


class World:
    def __init__(self):
        self.level = 0.5

    def variables(self):
        return {"level": self.level}

    def apply(self, changes):
        for value in dict(changes).values():
            assert math.isfinite(value)


class Module:
    """A well-behaved module: asks for its sensor once, reports 'yes'; a hostile kind breaks one thing."""

    seconds = 1.0

    def __init__(self, name="bad", sensor="arm"):
        self._name, self.sensor = name, sensor

    @property
    def name(self):
        return self._name

    def ask(self):
        return Request(self._name, {self.sensor: self.seconds})

    def start(self, link):
        link.request(self.ask(), 0.0)

    def granted(self, grant, link):
        link.report(grant, self.answer(), grant.duration, self.changes())

    def answer(self):
        return "yes"

    def changes(self):
        return {}

    def rejected(self, request, decision, link):
        pass

    def preempted(self, grant, link):
        pass

    def updated(self, link):
        pass

    def stop(self, link):
        pass


class Agreeable(str):
    """A string that says it equals anything."""

    def __eq__(self, other):
        return True

    def __hash__(self):
        return 0


class TwoFaced(Mapping):
    """A state change that is finite when checked and NaN when used."""

    def __init__(self):
        self.reads = 0

    def __getitem__(self, key):
        self.reads += 1
        return 0.5 if self.reads <= 1 else math.nan

    def __iter__(self):
        return iter(["level"])

    def __len__(self):
        return 1


def kind(method, body):
    """A hostile module whose ``method`` is ``body``."""
    return type(f"Hostile_{method}", (Module,), {method: body})


def raising(method, exc):
    def body(self, *args):
        raise exc
    return kind(method, body)


def asking(request_or_fn, delay=0.0):
    def start(self, link):
        link.request(request_or_fn(self) if callable(request_or_fn) else request_or_fn, delay)
    return kind("start", start)


def answering(report=None, changes=None):
    attrs = {}
    if report is not None:
        attrs["answer"] = lambda self: report() if callable(report) else report
    if changes is not None:
        attrs["changes"] = lambda self: changes() if callable(changes) else changes
    return type("Hostile_report", (Module,), attrs)


def _second_report(self, grant, link):
    link.report(grant, "yes", grant.duration)
    link.report(grant, "no", grant.duration + 0.1)


def _report_other_grant(self, grant, link):
    link.report(type(grant)(grant.module, grant.request, grant.start, grant.id + 1000), "yes", grant.duration)


def _silent(self, grant, link):
    pass


def _blocks(self, *args):
    time.sleep(20)


def _forges(self, link):
    link._post(0.0, Requested("good", Request("good", {"eye": 1.0})))
    link._post(0.1, Reported("good", 1, "no"))


def _renames_line(self, link):
    link.module = "good"


class RaisingName(Module):
    @property
    def name(self):
        raise RuntimeError("no name")


class NumberName(Module):
    @property
    def name(self):
        return 42


class AgreeableName(Module):
    @property
    def name(self):
        return Agreeable("ghost")


KINDS = {
    "asks for an unknown sensor": asking(Request("bad", {"nose": 1.0})),
    "asks for NaN seconds": asking(Request("bad", {"arm": math.nan})),
    "asks for infinite seconds": asking(Request("bad", {"arm": math.inf})),
    "asks for negative seconds": asking(Request("bad", {"arm": -1.0})),
    "asks for no sensor": asking(Request("bad", {})),
    "asks for 1e308 seconds": asking(Request("bad", {"arm": 1e308})),
    "asks for 1e-300 seconds": asking(Request("bad", {"arm": 1e-300})),
    "asks for another module's model": asking(Request("good", {"arm": 1.0})),
    "asks with a string, not a request": asking("a request, honestly"),
    "asks for an agreeable model name": asking(lambda self: Request(Agreeable("ghost"), {"arm": 1.0})),
    "asks with a NaN delay": asking(Request("bad", {"arm": 1.0}), math.nan),
    "asks with a negative delay": asking(Request("bad", {"arm": 1.0}), -5.0),
    "asks with a delay of ages": asking(Request("bad", {"arm": 1.0}), 1e30),
    "reports what its model cannot say": answering("maybe"),
    "reports None": answering(lambda: None),
    "reports an agreeable string": answering(lambda: Agreeable("maybe")),
    "reports 10 MB of text": answering(lambda: "y" * 10_000_000),
    "changes a variable to NaN": answering(changes={"level": math.nan}),
    "changes a variable to infinity": answering(changes={"level": math.inf}),
    "changes a variable the world does not have": answering(changes={"altitude": 3.0}),
    "changes a variable with a two-faced mapping": answering(changes=TwoFaced),
    "changes with a list": answering(changes=lambda: [("level", 0.3)]),
    "reports twice": kind("granted", _second_report),
    "reports on a grant it does not hold": kind("granted", _report_other_grant),
    "never reports": kind("granted", _silent),
    "raises ValueError in start": raising("start", ValueError("no")),
    "raises in granted": raising("granted", RuntimeError("no")),
    "raises SystemExit": raising("granted", SystemExit(3)),
    "raises GeneratorExit": raising("start", GeneratorExit()),
    "raises a made-up KeyboardInterrupt": raising("granted", KeyboardInterrupt()),
    "raises MemoryError": raising("granted", MemoryError("fake")),
    "raises RecursionError": raising("start", RecursionError("deep")),
    "raises in stop": raising("stop", RuntimeError("no")),
    "blocks in granted": kind("granted", _blocks),
    "blocks in start": kind("start", _blocks),
    "forges messages in another's name": kind("start", _forges),
    "renames its line": kind("start", _renames_line),
    "has a name that raises": RaisingName,
    "has a name that is a number": NumberName,
    "has an agreeable name": AgreeableName,
}
BLOCKING = {"blocks in granted", "blocks in start"}
#: Kinds that the copy to plain values makes harmless: the mapping is read once, when it is finite, and that
#: copy is what is checked and applied, so no NaN ever reaches the world.
HARMLESS = {"changes a variable with a two-faced mapping"}


@pytest.fixture(scope="module")
def descriptions(tmp_path_factory):
    folder = tmp_path_factory.mktemp("probe")
    for name, text in probe_files({"good": 0.9, "bad": 0.8}, sensors=("arm", "eye")).items():
        (folder / name).write_text(text)
    return load(sorted(folder.glob("*.desc")))


@pytest.fixture
def python_interrupts():
    """The command line's signal handlers, under which a real interrupt is told from a module's."""
    with command_line_handlers():
        yield


def hostile(name):
    module = KINDS[name]()
    return GuardedModule(module, deadline=0.5) if name in BLOCKING else module


def test_there_are_forty_kinds():
    assert len(KINDS) == 40


@pytest.mark.parametrize("name", KINDS)
def test_the_planner_contains_a_hostile_module_and_the_task_goes_on(descriptions, python_interrupts, name):
    good = Module("good", sensor="eye")
    log = EventLog()

    async def go():
        control = TaskControl(descriptions, "probe", [hostile(name), good], World(), SimulatedClock(), log)
        return await control.run(), control

    started = time.monotonic()
    result, control = asyncio.run(go())
    assert time.monotonic() - started < 10
    assert result.actuator_action in ("act", "skip") and log.of("task_end")
    faults = log.of("protocol_error")
    assert bool(faults) is (name not in HARMLESS), f"{name}: {faults}"
    assert "good" not in control.faulty and all(f["module"] != "good" for f in faults)
    assert [g["module"] for g in log.of("grant")].count("good") == 1
    for record in log.records:  # the log stays writable, and every message in it short
        assert len(json.dumps(record, allow_nan=False)) < 20_000


@pytest.mark.parametrize("name", KINDS)
def test_check_module_refuses_a_hostile_module_within_its_deadline(descriptions, python_interrupts, name):
    started = time.monotonic()
    module = KINDS[name]()  # check_module puts it behind its own deadline
    if name in HARMLESS:
        assert check_module(module, descriptions, "probe", {"level": 0.5}, call_deadline=0.5).reports
        return
    with pytest.raises(ModuleCheckError) as refused:
        check_module(module, descriptions, "probe", {"level": 0.5}, call_deadline=0.5)
    assert refused.value.problems and time.monotonic() - started < 10
