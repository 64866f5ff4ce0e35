"""Task control (fig. 4.3): grants, reports, preemption, progress watch and the event log."""

import asyncio
import json

import pytest

from sensorplan.descriptions.loader import load
from sensorplan.descriptions.model import Request
from sensorplan.planner.clock import RealClock, SimulatedClock
from sensorplan.planner.control import PlannerConfig, TaskControl
from sensorplan.planner.log import EventLog
from sensorplan.sim.door import UNCERTAINTY, door_episode
from support.probe import probe_files, write_set

DITHER = '''mmodel "dither" { reports { yes no maybe } world_states { on off }
    probs { P( yes | on ) = "0.6" P( no | on ) = "0.1" P( maybe | on ) = "0.3"
            P( yes | off ) = "0.1" P( no | off ) = "0.6" P( maybe | off ) = "0.3" } }
'''
PROBE = probe_files({"slow": 0.9, "fast": 1.0}, modules=["slow", "fast", "dither"], extra_models=DITHER)


@pytest.fixture
def probe(tmp_path):
    for name, text in PROBE.items():
        (tmp_path / name).write_text(text)
    return load(sorted(tmp_path.glob("*.desc")))


class Still:
    """A world that never changes by itself."""

    def variables(self):
        return {}

    def apply(self, changes):
        assert not changes


class Scripted:
    """A module that asks at given times and reports a fixed sequence of reports."""

    def __init__(self, name, seconds, ask_at=(0.0,), reports=("yes",), answer=True, again=False):
        self.name, self.seconds, self.ask_at = name, seconds, ask_at
        self.reports, self.answer, self.again = list(reports), answer, again
        self.events = []

    def start(self, link):
        for t in self.ask_at:
            link.request(Request(self.name, {"arm": self.seconds}), t)

    def granted(self, grant, link):
        self.events.append(("granted", link.now()))
        if self.answer:
            report = self.reports[0] if len(self.reports) == 1 else self.reports.pop(0)
            link.report(grant, report, grant.duration)

    def rejected(self, request, decision, link):
        self.events.append(("rejected", decision.reason))

    def preempted(self, grant, link):
        self.events.append(("preempted", link.now()))

    def updated(self, link):
        if self.again:
            link.request(Request(self.name, {"arm": self.seconds}), 0.05)

    def stop(self, link):
        self.events.append(("stop", link.now()))


def run(descriptions, modules, config=PlannerConfig(), log=None):
    clock = SimulatedClock()
    control = TaskControl(descriptions, "probe", modules, Still(), clock, log or EventLog(), config)
    return asyncio.run(control.run()), control


def test_a_running_request_is_preempted_by_a_better_one_and_gives_its_tokens_back(probe):
    slow, fast = Scripted("slow", 100.0), Scripted("fast", 1.0, ask_at=(10.0,))
    result, control = run(probe, [slow, fast])
    assert [e[0] for e in slow.events] == ["granted", "preempted", "stop"]
    assert result.actions == ["slow", "fast"] and result.actuator_action == "act"
    second = control.cycles[1]
    running = next(e for e in second.evaluations if e.running)
    # Granted at 0.25 s, re-evaluated at 10.25 s at its remaining time (sec. 5.4): 4 / (100 - 10).
    assert running.module == "slow" and running.ratio == pytest.approx(4.0 / 90.0)
    assert second.preempted == ["slow"] and second.granted == ["fast"]
    preempt = control.log.of("preempt")[0]
    assert preempt["module"] == "slow" and preempt["t"] == pytest.approx(10.25)
    assert result.sensing_time == pytest.approx(11.25 + 1.0)  # fast reports at 11.25; T passes


def test_a_request_closer_than_epsilon_to_its_end_is_not_reevaluated(probe):
    slow, fast = Scripted("slow", 100.0), Scripted("fast", 1.0, ask_at=(99.9,))
    result, control = run(probe, [slow, fast], PlannerConfig(epsilon=0.5))
    assert "preempted" not in [e[0] for e in slow.events]
    assert ("rejected", "arm taken") in fast.events
    assert result.actions == ["slow"]


def test_a_module_that_never_reports_is_stopped_by_the_time_limit(probe):
    slow = Scripted("slow", 100.0, answer=False)
    result, control = run(probe, [slow], PlannerConfig(time_limit=300.0))
    assert result.end == "time limit" and result.sensing_time == pytest.approx(300.0)
    assert control.log.of("repossess")[0]["module"] == "slow"
    assert ("preempted", 300.0) in slow.events


def test_the_grant_limit_rejects_a_second_grant_in_the_same_task(probe):
    slow = Scripted("slow", 5.0, reports=("yes", "no", "yes"), again=True)
    result, control = run(probe, [slow], PlannerConfig(grant_limit=1))
    assert result.actions == ["slow"]
    assert ("rejected", "grant limit") in slow.events


def test_cycles_are_detected_when_the_same_grant_recurs_in_the_same_beliefs(probe):
    # "maybe" is as likely whether on or off: each report leaves the beliefs as they were.
    dither = Scripted("dither", 5.0, reports=("maybe",), again=True)
    result, control = run(probe, [dither], PlannerConfig(grant_limit=None))
    assert result.end == "cycle"
    assert result.actions == ["dither"] * 3
    assert control.cycles[0].beliefs == control.cycles[2].beliefs == {"on": 0.5, "off": 0.5}


def test_acting_now_wins_when_no_request_beats_delta(probe):
    slow = Scripted("slow", 1000.0)  # 4 / 1000 < 0.01
    result, control = run(probe, [slow])
    assert result.actions == [] and result.end == "A0"
    assert slow.events[0] == ("rejected", "below delta")


def test_idle_sensor_rule_costs_a_set_by_its_dearest_sensor(tmp_path):
    def probe(rule):
        folder = tmp_path / (rule or "sum")
        folder.mkdir()
        return write_set(folder, probe_files({"slow": 0.9, "fast": 1.0}, modules=["slow", "fast", "dither"],
                                             sensors=("arm", "eye"), extra_models=DITHER, cost_rule=rule))

    class Both(Scripted):
        def start(self, link):
            link.request(Request("slow", {"arm": 300.0, "eye": 300.0}), 0.0)

    _, summed = run(probe(None), [Both("slow", 300.0)])
    _, idle = run(probe("max"), [Both("slow", 300.0)])
    assert summed.cycles[0].evaluations[0].ratio == pytest.approx(4.0 / 600)
    assert idle.cycles[0].evaluations[0].ratio == pytest.approx(4.0 / 300)
    assert not summed.cycles[0].granted and idle.cycles[0].granted == ["slow"]


def test_every_event_is_one_flushed_json_line(probe, tmp_path):
    path = tmp_path / "events.jsonl"
    log = EventLog(path)
    run(probe, [Scripted("slow", 100.0), Scripted("fast", 1.0, ask_at=(10.0,))], log=log)
    log.close()
    kinds = [json.loads(line)["event"] for line in path.read_text().splitlines()]
    assert kinds[0] == "task_start" and kinds[-1] == "task_end"
    for kind in ("request", "evaluation", "grant", "preempt", "report", "belief_update", "actuator_action"):
        assert kind in kinds


def test_a_log_that_keeps_nothing_still_writes_its_lines_and_one_without_a_sink_drops_them(probe, tmp_path):
    path = tmp_path / "events.jsonl"
    written, dropped, kept = EventLog(path, keep=False), EventLog(keep=False), EventLog(tmp_path / "k.jsonl")
    for log in (written, dropped, kept):
        run(probe, [Scripted("slow", 100.0), Scripted("fast", 1.0, ask_at=(10.0,))], log=log)
        log.close()
    assert written.records == dropped.records == [] and kept.records
    assert [json.loads(line) for line in path.read_text().splitlines()] == kept.records


def test_a_run_cut_off_mid_way_leaves_a_valid_log(tmp_path):
    path = tmp_path / "door.jsonl"

    class Crash(RuntimeError):
        pass

    class CrashingLog(EventLog):
        def write(self, t, event):
            super().write(t, event)
            if event.kind == "report" and event.module == "finder":
                raise Crash("the robot fell over")

    log = CrashingLog(path)
    with pytest.raises(Crash):
        try:
            asyncio.run(door_episode(90, UNCERTAINTY["large"], log=log))
        finally:
            log.close()
    lines = path.read_text().splitlines()
    records = [json.loads(line) for line in lines]  # every line written is whole
    assert path.read_text().endswith("\n")
    assert records[-1]["event"] == "report" and records[-1]["module"] == "finder"
    assert [r["event"] for r in records].count("grant") == 1


@pytest.mark.slow
@pytest.mark.parametrize("beta, level", [(90, "medium"), (45, "large")])
def test_the_real_clock_runs_the_same_door_episode_as_the_simulated_one(beta, level):
    simulated = asyncio.run(door_episode(beta, UNCERTAINTY[level]))

    async def real():
        # 1/20 of real time: some 20 messages each late by up to 10 ms on a loaded machine
        # add 4 s of planner time, well inside the 10 % (11 s) allowed.
        return await door_episode(beta, UNCERTAINTY[level], clock=RealClock(scale=0.05))

    concurrent = asyncio.run(real())
    assert concurrent.result.actions == simulated.result.actions
    assert concurrent.result.actuator_action == simulated.result.actuator_action
    assert concurrent.result.sensing_time == pytest.approx(simulated.result.sensing_time, rel=0.1)


def test_a_module_with_two_sensor_alternatives_gets_its_better_model(tmp_path):
    d = write_set(tmp_path, probe_files({"slow": 0.9, "fast": 1.0, "slow_eye": 0.95},
                                        modules=["slow", "fast", "dither"], sensors=("arm", "eye"),
                                        extra_models=DITHER))

    class TwoWays(Scripted):
        def start(self, link):
            link.request(Request("slow", {"arm": 10.0}), 0.0)
            link.request(Request("slow_eye", {"eye": 10.0}), 0.01)

    result, control = run(d, [TwoWays("slow", 10.0)])
    first = control.cycles[0]
    assert {e.request.model: e.granted for e in first.evaluations} == {"slow": False, "slow_eye": True}
    assert next(e for e in first.evaluations if e.request.model == "slow").reason == "alternative granted"
    assert result.actions == ["slow"]
