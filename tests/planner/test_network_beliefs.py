"""The planner's beliefs follow the task's network: a report on one variable moves the others."""

import asyncio

import numpy as np
import pytest

from sensorplan.descriptions.loader import load, load_library
from sensorplan.descriptions.model import Request
from sensorplan.planner.clock import SimulatedClock
from sensorplan.planner.control import PlannerConfig, TaskControl
from sensorplan.planner.log import EventLog
from support.scripted import Scripted, Still


def ask(name, model, times, report):
    """A module that asks once for ``model`` with ``times`` and reports ``report``."""
    return Scripted(name, [Request(model, times)], report)


def run(descriptions, task, modules, engine="auto", world=None, semantics="joint"):
    log = EventLog()
    control = TaskControl(descriptions, task, modules, world or Still(), SimulatedClock(), log,
                          PlannerConfig(semantics=semantics, engine=engine))
    return asyncio.run(control.run()), log


def posterior_door_open(night_seen: bool) -> float:
    """P(door_open | clock report), by hand from the night_door library's numbers."""
    p_night, seen_if_night, seen_if_day = 0.35, 0.95, 0.05
    if not night_seen:
        seen_if_night, seen_if_day = 1 - seen_if_night, 1 - seen_if_day
    night, day = p_night * seen_if_night, (1 - p_night) * seen_if_day
    return (night * 0.2 + day * 0.75) / (night + day)


@pytest.mark.parametrize("engine", ["fast", "pgmpy"])
def test_a_report_on_the_time_moves_the_belief_in_the_door(engine):
    modules = [ask("clock", "clock_watch", {"lights": 0.2}, "night_seen")]
    result, log = run(load_library("night_door"), "night_door", modules, engine)
    assert result.actions == ["clock"]
    report = result.cycles[0].reports[0]
    assert report.variable == "time"
    assert report.beliefs["door_open"] == pytest.approx(posterior_door_open(True), abs=1e-12)
    assert set(report.beliefs) == {"is_night", "is_day", "door_open", "door_closed", "pos_cor", "pos_wrong"}
    update = log.of("belief_update")[0]
    assert update["how"] == "network posterior" and update["beliefs"] == report.beliefs
    assert result.cycles[0].engine is engine


def test_the_two_engines_run_the_same_task_alike():
    def modules():
        return [ask("clock", "clock_watch", {"lights": 0.2}, "night_seen"),
                ask("beta_est", "beta_est_linestriper", {"vehicle": 2.0, "linestriper": 2.0}, "up"),
                ask("pinger", "pinger_sonars", {"sonars": 0.5}, "shut")]

    fast, _ = run(load_library("night_door"), "night_door", modules(), "fast")
    slow, _ = run(load_library("night_door"), "night_door", modules(), "pgmpy")
    assert fast.actions == slow.actions and fast.actuator_action == slow.actuator_action
    for a, b in zip(fast.cycles, slow.cycles):
        assert [e.evsi for e in a.evaluations] == pytest.approx([e.evsi for e in b.evaluations], abs=1e-9)
        assert [r.beliefs for r in a.reports] == [pytest.approx(r.beliefs, abs=1e-9) for r in b.reports]


def test_a_shut_door_after_an_open_looking_stripe_makes_the_position_suspect():
    # beta_est's "up" with a door the pinger finds shut is explained by a wrong position:
    # the two reports together make pos and door depend on each other.
    modules = [ask("beta_est", "beta_est_linestriper", {"vehicle": 2.0, "linestriper": 2.0}, "up"),
               ask("pinger", "pinger_sonars", {"sonars": 0.5}, "shut")]
    result, _ = run(load_library("night_door"), "night_door", modules)
    reports = [r for c in result.cycles for r in c.reports]
    assert [r.module for r in reports] == ["pinger", "beta_est"]
    after_pinger, after_both = reports[0].beliefs, reports[1].beliefs
    assert after_pinger["door_closed"] == pytest.approx(1.0)
    assert after_pinger["pos_cor"] == pytest.approx(0.8)  # the pinger speaks of the door alone
    # By hand: P(pos_cor | up, door closed) = 0.8 * 0.1 / (0.8 * 0.1 + 0.2 * 0.5).
    assert after_both["pos_cor"] == pytest.approx(0.08 / 0.18, abs=1e-12)


DEPENDENT = """
%aa go abort
%ws pos_cor pos_wrong door_open door_closed
%r pos_ok pos_bad
%%
sensor "sonars" { 1 "stime" }
task "t" {
    modules { finder }
    actuator_actions { go abort }
    world_states { pos_cor pos_wrong door_open door_closed }
    variables { pos { pos_cor pos_wrong } door { door_open door_closed } }
    delta = "0.01"
    utilities {
        U( go , door_open ) = "10"
        U( go , door_closed ) = "-20"
        U( abort , door_open ) = "0"
        U( abort , door_closed ) = "0"
    }
    priors {
        P( pos_cor ) = "0.5"
        P( pos_wrong ) = "0.5"
        # Seen from a wrong position, the doorway is more often another, shut door.
        P( door_open | pos_cor ) = "0.8"
        P( door_closed | pos_cor ) = "0.2"
        P( door_open | pos_wrong ) = "0.3"
        P( door_closed | pos_wrong ) = "0.7"
    }
}
mmodel "finder" {
    reports { pos_ok pos_bad }
    world_states { pos_cor pos_wrong }
    probs {
        P( pos_ok | pos_cor ) = "0.9"
        P( pos_bad | pos_cor ) = "0.1"
        P( pos_ok | pos_wrong ) = "0.2"
        P( pos_bad | pos_wrong ) = "0.8"
    }
}
"""


def test_a_report_about_the_position_changes_the_belief_in_the_door_when_the_door_depends_on_it(tmp_path):
    (tmp_path / "t.desc").write_text(DEPENDENT)
    d = load([tmp_path / "t.desc"])
    result, log = run(d, "t", [ask("finder", "finder", {"sonars": 1.0}, "pos_ok")])
    before = result.cycles[0].beliefs
    after = result.cycles[0].reports[0].beliefs
    assert before["door_open"] == pytest.approx(0.55)
    pos = np.array([0.5 * 0.9, 0.5 * 0.2]) / (0.5 * 0.9 + 0.5 * 0.2)
    assert after["door_open"] == pytest.approx(pos @ [0.8, 0.3], abs=1e-12)
    assert result.actuator_action == "go"


def test_the_readme_numbers_of_the_night_door_are_pyagrums():
    from support.pyagrum_bridge import pyagrum_network_meu

    from sensorplan.descriptions.compile import State, compile_task, take_report
    from sensorplan.influence.engines import valuation
    from sensorplan.planner.voi import value_of_information

    d = load_library("night_door")
    requests = [Request("clock_watch", {"lights": 0.2}), Request("pinger_sonars", {"sonars": 0.5})]
    before = value_of_information(d, "night_door", State(), requests, "joint")
    after = value_of_information(d, "night_door", take_report(d, "night_door", State(), "clock_watch", "night_seen"),
                                 requests, "joint")
    assert round(before.priors["door_open"], 6) == 0.5575
    assert round(after.priors["door_open"], 6) == 0.248973
    clock = next(m for m in before.models if m.model == "clock_watch")
    assert clock.evsi == pytest.approx(5.959375, abs=1e-12)
    paper = value_of_information(d, "night_door", State(), requests, "paper")
    assert next(m for m in paper.models if m.model == "clock_watch").evsi == 0.0
    # pyAgrum: the clock's joint EVSI, and the belief in the door after its report.
    problem = compile_task(d, "night_door", State(), requests).problem
    valued = valuation(problem, "joint")
    agrum = pyagrum_network_meu(problem, ["clock_watch:lights=0.2"]) - pyagrum_network_meu(problem, [])
    assert valued.evsi[0] == pytest.approx(agrum, abs=1e-9) and agrum == pytest.approx(clock.evsi, abs=1e-9)
    import pyagrum as gum

    from support.pyagrum_bridge import to_pyagrum
    from sensorplan.influence.sensing import to_influence_diagram as network_diagram

    bn = gum.BayesNet()
    gid = to_pyagrum(network_diagram(problem))
    for node in ("time", "door", "clock_watch:lights=0.2"):
        bn.add(gid.variableFromName(node))
    bn.addArc("time", "door")
    bn.addArc("time", "clock_watch:lights=0.2")
    for node in ("time", "door", "clock_watch:lights=0.2"):
        bn.cpt(node).fillWith(gid.cpt(node))
    inference = gum.LazyPropagation(bn)
    inference.setEvidence({"clock_watch:lights=0.2": "night_seen"})
    inference.makeInference()
    assert inference.posterior("door")[0] == pytest.approx(after.priors["door_open"], abs=1e-12)


def test_the_joint_grant_rule_runs_a_network_task_alike_with_either_engine():
    from sensorplan.planner.grants import GrantRule

    def modules():
        return [ask("clock", "clock_watch", {"lights": 0.2}, "day_seen"),
                ask("beta_est", "beta_est_linestriper", {"vehicle": 2.0, "linestriper": 2.0}, "up"),
                ask("pinger", "pinger_sonars", {"sonars": 0.5}, "up")]

    results = []
    for engine in ("fast", "pgmpy"):
        log = EventLog()
        control = TaskControl(load_library("night_door"), "night_door", modules(), Still(), SimulatedClock(), log,
                              PlannerConfig(semantics="joint", engine=engine, grant_rule=GrantRule.JOINT))
        results.append(asyncio.run(control.run()))
    fast, slow = results
    assert fast.actions == slow.actions and fast.actuator_action == slow.actuator_action == "go"
    marginal = [[e.marginal_ratio for e in c.evaluations] for c in fast.cycles]
    assert marginal == [[pytest.approx(m, abs=1e-9) if m is not None else None for m in row]
                        for row in ([e.marginal_ratio for e in c.evaluations] for c in slow.cycles)]
