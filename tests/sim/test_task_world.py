"""The model world of any task: truths drawn from the task's network, reports from the models, runs scored."""

import itertools
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sensorplan.descriptions import Request, State, compile_task, load, load_library
from sensorplan.descriptions.compile import TaskCompiler
from sensorplan.descriptions.loader import library_files
from sensorplan.influence import engines
from sensorplan.sim.task_episode import run_task
from sensorplan.sim.task_world import ImpossibleTruth, TaskWorld, draw_truth

LOTTERY = load_library("lottery")
NIGHT = load_library("night_door")
BETA = Request("beta_est_linestriper", {"vehicle": 8.0, "linestriper": 8.0})


def _within_four_sigma(count, n, p):
    return abs(count - n * p) <= 4 * math.sqrt(n * p * (1 - p)) + 1


def test_truths_are_drawn_from_the_tasks_network_jointly():
    problem = compile_task(NIGHT, "night_door").problem
    names = [v.name for v in problem.variables]
    joint = engines.posterior(problem, names, "fast")
    rng = np.random.default_rng(7)
    n = 4000
    counts: dict[tuple[str, ...], int] = {}
    compiler = TaskCompiler(NIGHT, "night_door")
    for _ in range(n):
        truth = draw_truth(compiler, State(), {}, rng)
        assert list(truth.states) == names
        key = tuple(truth.states[v] for v in names)
        counts[key] = counts.get(key, 0) + 1
    for index in itertools.product(*(range(len(v.states)) for v in problem.variables)):
        key = tuple(v.states[i] for v, i in zip(problem.variables, index))
        assert _within_four_sigma(counts.get(key, 0), n, float(joint[index])), key


def test_a_given_truth_stays_and_the_rest_follows_the_network_given_it():
    compiler = TaskCompiler(NIGHT, "night_door")
    rng = np.random.default_rng(3)
    n = 3000
    night = [draw_truth(compiler, State(), {"time": "is_night"}, rng).states for _ in range(n)]
    assert all(t["time"] == "is_night" for t in night)
    assert _within_four_sigma(sum(t["door"] == "door_open" for t in night), n, 0.2)  # P(door_open | is_night)
    # Told the door is open, the night is rarer: 0.35 * 0.2 / (0.35 * 0.2 + 0.65 * 0.75).
    opened = [draw_truth(compiler, State(), {"door": "door_open"}, rng).states for _ in range(n)]
    assert _within_four_sigma(sum(t["time"] == "is_night" for t in opened), n, 0.07 / (0.07 + 0.4875))


def test_a_truth_the_priors_rule_out_is_refused(tmp_path):
    files = []
    for path in library_files("lottery"):
        text = path.read_text().replace('P( mood_good ) = "0.7"', 'P( mood_good ) = "1.0"')
        files.append(tmp_path / path.name)
        files[-1].write_text(text.replace('P( mood_bad )  = "0.3"', 'P( mood_bad )  = "0.0"'))
    compiler = TaskCompiler(load(files), "lottery")
    with pytest.raises(ImpossibleTruth, match="the task's priors give the truth mood=mood_bad probability 0"):
        draw_truth(compiler, State(), {"mood": "mood_bad"}, np.random.default_rng(0))
    assert draw_truth(compiler, State(), {}, np.random.default_rng(0)).states == {"mood": "mood_good"}


def test_a_modules_reports_are_drawn_from_its_model_at_the_truth():
    """Mr Loose at a good mood says happy with P = 0.8 (table 2.1), at a bad one with 0.1."""
    n = 3000
    for mood, p_happy in (("mood_good", 0.8), ("mood_bad", 0.1)):
        world = TaskWorld.of(LOTTERY, "lottery", [Request("loose", {"phone": 1.0})], truth={"mood": mood}, seed=5)
        happy = sum(world.reading(Request("loose", {"phone": 1.0})) == "happy" for _ in range(n))
        assert _within_four_sigma(happy, n, p_happy), mood


@pytest.mark.parametrize("door, pos, p_shut", [("door_open", "pos_cor", 0.05), ("door_closed", "pos_cor", 0.9),
                                               ("door_closed", "pos_wrong", 0.5)])
def test_a_model_about_two_variables_reports_by_its_column_at_both_truths(door, pos, p_shut):
    world = TaskWorld.of(NIGHT, "night_door", [BETA], truth={"door": door, "pos": pos}, seed=2)
    n = 3000
    assert _within_four_sigma(sum(world.reading(BETA) == "shut" for _ in range(n)), n, p_shut)


def test_a_module_sees_a_robot_never_the_world():
    world = TaskWorld.of(LOTTERY, "lottery", [Request("perfect", {"phone": 1.0})], truth={"mood": "mood_good"})
    (module,) = world.modules()
    assert module.name == "perfect" and not hasattr(module.robot, "truth")
    with pytest.raises(AttributeError):
        module.robot.truth  # noqa: B018 - the robot's slots hold no truth
    assert module.robot.reading(Request("perfect", {"phone": 1.0})) == "says_good"


@pytest.mark.parametrize("mood, report, action, utility", [("mood_good", "says_good", "L2", 106.0),
                                                           ("mood_bad", "says_bad", "L1", 50.0)])
def test_the_lottery_runs_mr_perfects_call_then_the_right_lottery(mood, report, action, utility):
    requests = [LOTTERY.models["perfect"].default_request(), LOTTERY.models["loose"].default_request()]
    run = run_task(LOTTERY, "lottery", requests, truth={"mood": mood})
    first = run.result.cycles[0]
    assert [(e.request.model, e.reason) for e in first.evaluations] == [("perfect", "granted"),
                                                                      ("loose", "phone taken")]
    assert [(r.module, r.report) for r in first.reports] == [("perfect", report)]
    assert run.result.actions == ["perfect"] and run.result.actuator_action == action
    assert (run.utility, run.clairvoyant_action, run.clairvoyant_utility, run.right) == (utility, action, utility,
                                                                                          True)
    assert run.sensing_cost == 1.0 and run.delta == 1.0
    assert run.to_json()["truth"] == {"mood": mood}


def test_without_requests_the_task_acts_at_once_on_its_priors():
    run = run_task(LOTTERY, "lottery", [], truth={"mood": "mood_good"})
    # EU(L2) = 0.7 * 106 - 0.3 * 90 = 47.2 < EU(L1) = 50: the state lottery, though the mood is good.
    assert run.result.actions == [] and run.result.actuator_action == "L1"
    assert run.utility == 50.0 and run.clairvoyant_action == "L2" and run.clairvoyant_utility == 106.0
    assert not run.right and run.sensing_cost == 0.0


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 10_000), st.sampled_from(["myopic", "joint"]))
def test_no_run_beats_the_clairvoyant_and_right_means_as_good(seed, rule):
    from sensorplan.planner.control import PlannerConfig
    from sensorplan.planner.grants import GrantRule

    requests = [LOTTERY.models["loose"].default_request(), LOTTERY.models["perfect"].default_request()]
    run = run_task(LOTTERY, "lottery", requests, seed=seed, config=PlannerConfig(grant_rule=GrantRule(rule)))
    assert run.utility <= run.clairvoyant_utility
    assert run.right == (run.utility == run.clairvoyant_utility)
    assert run.truth.states["mood"] in ("mood_good", "mood_bad")


def test_a_belief_in_a_utility_reads_the_truth_when_the_run_is_scored():
    """The door task's U(go, pos_cor) = 80 prob(door_open): at a shut door, going pays 0 - 30, aborting -20 + 15."""
    requests = [Request("beta_est_linestriper", {"vehicle": 8.0, "sonars": 8.0, "linestriper": 8.0})]
    run = run_task(load_library("door"), "door_traverser", requests,
                   state={"uncertainty": 0.05, "heading_uncertainty": 2.0},
                   truth={"pos": "pos_cor", "door": "door_closed"})
    assert run.clairvoyant_action == "abort" and run.clairvoyant_utility == -5.0
    assert run.result.actions == ["beta_est"]


def test_runs_sharing_one_compiler_give_what_runs_of_their_own_give_and_another_tasks_is_refused():
    import asyncio

    from sensorplan.planner.control import PlannerConfig
    from sensorplan.sim.task_episode import task_episode

    factory = load_library("factory")
    requests = [m.default_request() for m in factory.models.values()]
    shared = TaskCompiler(factory, "inspect_machine")

    async def runs(compiler):
        return [await task_episode(factory, "inspect_machine", requests, seed=s, compiler=compiler)
                for s in range(12)]

    alone, together = asyncio.run(runs(None)), asyncio.run(runs(shared))
    assert [r.to_json() for r in alone] == [r.to_json() for r in together]
    for wrong in (TaskCompiler(LOTTERY, "lottery"), TaskCompiler(factory, "inspect_machine", "pgmpy")):
        with pytest.raises(ValueError, match="another task, engine or semantics"):
            asyncio.run(task_episode(factory, "inspect_machine", requests, compiler=wrong,
                                     config=PlannerConfig(engine="auto")))


def _heated_factory(tmp_path):
    """The factory task where the accelerometer's work warms the spindle, and a warm spindle makes the
    thermometer read hot more often at a fine machine."""
    files = []
    for path in library_files("factory"):
        text = path.read_text()
        if path.name == "probes.desc":
            text = text.replace('    asks { arm = 2 + accelerometer = 4 }',
                                '    asks { arm = 2 + accelerometer = 4 }\n'
                                '    effects { spindle_temp = "spindle_temp + 5" }')
            text = text.replace('P( runs_hot | machine_ok )      = "0.1"',
                                'P( runs_hot | machine_ok )      = "0.1 + 0.01 * (spindle_temp - 60)"')
            text = text.replace('P( runs_cool | machine_ok )     = "0.9"',
                                'P( runs_cool | machine_ok )     = "0.9 - 0.01 * (spindle_temp - 60)"')
        files.append(tmp_path / path.name)
        files[-1].write_text(text)
    return load(files)


def test_a_declared_effect_changes_the_state_when_its_module_reports_and_the_tables_follow(tmp_path):
    d = _heated_factory(tmp_path)
    requests = [m.default_request() for m in d.models.values()]
    run = run_task(d, "inspect_machine", requests, state={"spindle_temp": 60.0}, truth={"machine": "machine_ok"},
                   seed=1)
    reports = [r for c in run.result.cycles for r in c.reports]
    by_module = {r.module: r for r in reports}
    assert by_module["vibration"].changes == {"spindle_temp": 65.0}
    assert all(r.changes == {} for r in reports if r.module != "vibration")
    later = [c for c in run.result.cycles if c.index > 1]
    assert later and all(c.state["spindle_temp"] == 65.0 for c in later)
    world = TaskWorld.of(d, "inspect_machine", requests, {"spindle_temp": 70.0}, {"machine": "machine_ok"})
    assert world.effects(requests[1]) == {"spindle_temp": 75.0} and world.effects(requests[0]) == {}


def test_an_effect_on_a_state_variable_the_world_lacks_is_refused_where_it_is_declared(tmp_path):
    from sensorplan.descriptions.errors import DescriptionError

    d = _heated_factory(tmp_path)
    with pytest.raises(DescriptionError, match=r"probes.desc:\d+:\d+: mmodel 'vibration': an effect on "
                                               r"'spindle_temp', which the world's state does not have"):
        TaskWorld.of(d, "inspect_machine", [m.default_request() for m in d.models.values()], {})
