"""Compiling tasks, models, requests and state into the influence engine."""

import numpy as np
import pytest

from sensorplan.descriptions.compile import State, TaskCompiler, compile_task, split_state
from sensorplan.descriptions.errors import DescriptionError
from sensorplan.descriptions.loader import load, load_library
from sensorplan.descriptions.model import Request
from sensorplan.influence import assess_all, meu, to_influence_diagram, uninformed
from sensorplan.influence import engines, examples, sensing

DOOR_REQUESTS = [
    Request("finder_sonars", {"vehicle": 100, "sonars": 100}),
    Request("beta_est_linestriper", {"vehicle": 8, "sonars": 8, "linestriper": 8}),
    Request("pinger_sonars", {"sonars": 1}),
]


@pytest.fixture(scope="module")
def lottery():
    return load_library("lottery")


@pytest.fixture(scope="module")
def door():
    return load_library("door")


def test_lottery_compiles_to_chapter_2s_problem(lottery):
    c = compile_task(lottery, "lottery", requests=[Request("perfect", {"phone": 1}), Request("loose", {"phone": 1})])
    reference = examples.godfather_problem()
    (mood,) = c.problem.variables
    assert mood.name == "mood" and mood.states == ("mood_good", "mood_bad")
    assert np.allclose(mood.prior, [0.7, 0.3])
    assert np.allclose(c.problem.utilities["mood"], reference.utilities["mood"])
    assert uninformed(c.problem) == ("L1", pytest.approx(50.0))
    values = {a.name: a.evsi for a in assess_all(c.problem)}
    assert values == pytest.approx({"perfect:phone=1": 39.2, "loose:phone=1": 27.16}, abs=1e-12)
    assert engines.evpi(c.problem) == pytest.approx(39.2)
    assert c.problem.delta == 1.0


def test_door_states_group_into_pos_and_door(door):
    c = compile_task(door, "door_traverser", State({"uncertainty": 0.1, "heading_uncertainty": 2.0}), DOOR_REQUESTS)
    assert [(v.name, v.states) for v in c.problem.variables] == [
        ("pos", ("pos_cor", "pos_wrong")), ("door", ("door_open", "door_closed"))]
    finder, beta, pinger = c.problem.sensing
    assert (finder.variables, beta.variables, pinger.variables) == (("pos",), ("door",), ("door",))
    assert beta.costs == (8.0, 8.0, 8.0)
    assert c.problem.action_cost(beta) == 8.0  # the door task's cost rule is the dearest sensor (sec. 4.4.5)
    # Table D.1, rows shut/up, columns in the variable's order door_open, door_closed.
    assert np.allclose(pinger.likelihood, [[0.0, 0.4], [1.0, 0.6]])


def test_state_dependent_models_follow_the_uncertainty(door):
    near = compile_task(door, "door_traverser", State({"uncertainty": 0.1, "heading_uncertainty": 2.0}), DOOR_REQUESTS)
    far = compile_task(door, "door_traverser", State({"uncertainty": 0.3, "heading_uncertainty": 2.0}), DOOR_REQUESTS)
    # Table C.1: P(shut | door_open) is 0.02 within 20 cm and 0.95 beyond.
    assert near.problem.sensing[1].likelihood[0, 0] == pytest.approx(0.02)
    assert far.problem.sensing[1].likelihood[0, 0] == pytest.approx(0.95)
    # The prior of a correct position falls with the uncertainty.
    assert near.priors["pos_cor"] > far.priors["pos_cor"]
    assert near.priors["pos_cor"] == pytest.approx(0.95 - 0.6 * 0.05 / 0.1)  # piecewise: 0.95 at 5 cm, 0.35 at 15
    assert far.priors["pos_cor"] == pytest.approx(0.35 - 0.15 * 0.15 / 0.25)  # 0.35 at 15 cm, 0.2 at 40


def test_beliefs_in_the_state_override_the_priors_block_and_feed_prob(door):
    c = compile_task(door, "door_traverser", State({"uncertainty": 0.1, "heading_uncertainty": 2.0}, {"door_open": 0.9}))
    assert c.priors["door_open"] == 0.9 and c.priors["door_closed"] == pytest.approx(0.1)
    # U(go, pos_cor) = 80 * prob(door_open), A.2's 80 * Prob_Door_Open
    assert c.problem.utilities["pos"][0, 0] == pytest.approx(72.0)


def test_split_state_separates_beliefs_from_variables(door):
    s = split_state({"uncertainty": 0.2, "door_open": 0.3}, door, door.task("door_traverser"))
    assert dict(s.variables) == {"uncertainty": 0.2} and dict(s.beliefs) == {"door_open": 0.3}
    with pytest.raises(DescriptionError, match="function or constant"):
        split_state({"exp": 1.0}, door, door.task("door_traverser"))


def test_joint_semantics_of_a_compiled_task_is_the_exact_diagram(door):
    c = compile_task(door, "door_traverser", State({"uncertainty": 0.15, "heading_uncertainty": 2.0}), DOOR_REQUESTS)
    base = meu(to_influence_diagram(c.problem))
    for a in assess_all(c.problem, "joint"):
        assert a.evsi == pytest.approx(meu(to_influence_diagram(c.problem, [a.name])) - base, abs=1e-9)


@pytest.mark.parametrize("request_, message", [
    (Request("nobody", {"sonars": 1}), "no mmodel named 'nobody'"),
    (Request("pinger_sonars", {"radar": 1}), "no sensor named 'radar'"),
    (Request("pinger_sonars", {"sonars": 0}), "must be > 0 seconds"),
    (Request("pinger_sonars", {}), "name at least one sensor"),
])
def test_bad_requests_are_refused(door, request_, message):
    with pytest.raises(DescriptionError, match=message):
        compile_task(door, "door_traverser", State({"uncertainty": 0.1, "heading_uncertainty": 2.0}), [request_])


def test_missing_state_variable_and_unknown_task_are_refused(door):
    with pytest.raises(DescriptionError, match="needs the state variable uncertainty"):
        compile_task(door, "door_traverser")
    with pytest.raises(DescriptionError, match="no task named 'fly'"):
        compile_task(door, "fly")


def test_bad_beliefs_are_refused(door):
    with pytest.raises(DescriptionError, match="not a probability"):
        compile_task(door, "door_traverser", State({"uncertainty": 0.1, "heading_uncertainty": 2.0}, {"door_open": 1.5}))
    with pytest.raises(DescriptionError, match="sum to 1.3"):
        compile_task(door, "door_traverser", State({"uncertainty": 0.1, "heading_uncertainty": 2.0}, {"door_open": 0.5, "door_closed": 0.8}))


TRUSTED_TASK = '''%aa go abort
%ws a b
%%
task "t" {
    modules { m }
    actuator_actions { go abort }
    world_states { a b }
    delta = "0.1"
    utilities { U( go , a ) = "1" U( go , b ) = "0" U( abort , a ) = "0" U( abort , b ) = "1" }
}
'''
TRUSTED_MODEL = '''%r x y
%%
mmodel "m" {
    reports { x y }
    world_states { a b }
    probs {
        P( x | a ) = "p(level)"   P( y | a ) = "0.2"
        P( x | b ) = "0.5"        P( y | b ) = "0.5"
    }
}
%%
def p(level):
    return level
'''


def test_probabilities_from_functions_are_checked_at_evaluation(tmp_path):
    (tmp_path / "t.desc").write_text(TRUSTED_TASK)
    (tmp_path / "m.desc").write_text(TRUSTED_MODEL)
    (tmp_path / "s.desc").write_text('%% sensor "s" { 1 "stime" }')
    d = load(sorted(tmp_path.glob("*.desc")), trust=True)
    state = State({"level": 0.8}, {"a": 0.5})
    c = compile_task(d, "t", state, [Request("m", {"s": 1})])
    assert np.allclose(c.problem.sensing[0].likelihood, [[0.8, 0.5], [0.2, 0.5]])
    with pytest.raises(DescriptionError) as info:
        compile_task(d, "t", State({"level": 0.7}, {"a": 0.5}), [Request("m", {"s": 1})])
    assert str(info.value) == (f"{tmp_path / 'm.desc'}:7:23: mmodel 'm': P( . | a ) sums to 0.9 at level=0.7; "
                               "expected 1")
    with pytest.raises(DescriptionError, match=r"m.desc:7:23: P\( x \| a \) = 1.4 at level=1.4 is not a probability"):
        compile_task(d, "t", State({"level": 1.4}, {"a": 0.5}), [Request("m", {"s": 1})])
    with pytest.raises(DescriptionError, match="no prior for variable 'a_or_b'"):
        compile_task(d, "t", State({"level": 0.8}), [Request("m", {"s": 1})])


def test_tables_are_reevaluated_only_when_a_variable_they_read_changes(door):
    state = State({"uncertainty": 0.1, "heading_uncertainty": 2.0})
    compiler = TaskCompiler(door, "door_traverser")
    a = compiler.compile(state, DOOR_REQUESTS).problem
    b = compiler.compile(State({"uncertainty": 0.1, "heading_uncertainty": 2.0}), DOOR_REQUESTS).problem
    c = compiler.compile(State({"uncertainty": 0.3, "heading_uncertainty": 2.0}), DOOR_REQUESTS).problem
    # The pinger's table reads nothing; the beta estimator's reads the uncertainty.
    assert np.array_equal(a.sensing[2].likelihood, c.sensing[2].likelihood)
    assert np.array_equal(a.sensing[1].likelihood, b.sensing[1].likelihood)
    assert not np.array_equal(a.sensing[1].likelihood, c.sensing[1].likelihood)
    assert not a.sensing[1].likelihood.flags.writeable
    groups = {i: g.key for g in compiler.layout(DOOR_REQUESTS).groups for i in g.models}
    evaluated = [key[0] for key in compiler._tables.keys()]
    assert evaluated.count(groups[2]) == 1  # the pinger's table: evaluated once
    assert evaluated.count(groups[1]) == 2  # the beta estimator's: once per uncertainty


def test_stacked_tables_value_as_the_unstacked_problem_does(door):
    from sensorplan.influence import SensingProblem, SensoryAction
    from sensorplan.influence.engines import valuation

    c = compile_task(door, "door_traverser", State({"uncertainty": 0.15, "heading_uncertainty": 2.0}, {"door_open": 0.7}), DOOR_REQUESTS)
    p = c.problem
    fresh = SensingProblem(p.variables, p.actions, p.utilities,
                           tuple(SensoryAction(s.name, s.variables, s.reports, np.array(s.likelihood), s.costs)
                                 for s in p.sensing), p.delta, p.cost_rule)
    for semantics in ("paper", "joint"):
        a, b = valuation(p, semantics), valuation(fresh, semantics)
        assert np.allclose(a.evsi, b.evsi, atol=1e-15) and np.allclose(a.cost, b.cost)


def test_the_beta_estimators_model_tests_the_position_and_the_heading_as_a3s_good_pos(door):
    def p_shut_open(heading):
        c = compile_task(door, "door_traverser", State({"uncertainty": 0.1, "heading_uncertainty": heading}),
                         DOOR_REQUESTS)
        beta = next(s for s in c.problem.sensing if s.name.startswith("beta_est"))
        return beta.likelihood[beta.reports.index("shut"), c.grouping.variable_of("door_open").states.index("door_open")]

    assert p_shut_open(2.0) == pytest.approx(0.02) and p_shut_open(10.0) == pytest.approx(0.02)
    assert p_shut_open(10.5) == pytest.approx(0.95)   # MAX_LS_ANG_UNC = 10 degrees
    with pytest.raises(DescriptionError, match="needs the state variable heading_uncertainty"):
        compile_task(door, "door_traverser", State({"uncertainty": 0.1}), DOOR_REQUESTS)


def test_the_same_inputs_compile_once_in_a_compiler_that_keeps_and_the_result_is_read_only(lottery):
    compiler = TaskCompiler(lottery, "lottery", keep=16)
    loose = [Request("loose", {"phone": 1.0})]
    first = compiler.compile(State(), loose)
    assert compiler.compile(State(), loose) is first
    plain = TaskCompiler(lottery, "lottery")
    assert plain.compile(State(), loose) is not plain.compile(State(), loose)
    with pytest.raises(ValueError):
        first.problem.utilities["mood"][0, 0] = 1.0
    # A finding equal in content, made anew, is the same input; another report or state is not.
    happy = first.problem.sensing[0].finding("happy")
    taken = compiler.compile(State(findings=(happy,)), ())
    again = sensing.Finding(happy.name, ("mood",), happy.likelihood.copy())
    assert compiler.compile(State(findings=(again,)), ()) is taken
    angry = compiler.compile(State(findings=(first.problem.sensing[0].finding("angry"),)), ())
    assert angry is not taken and angry.priors["mood_good"] < taken.priors["mood_good"]
    assert compiler.compile(State({"unused": 1.0}), loose) is not first
    assert compile_task(lottery, "lottery", State(findings=(happy,))).priors == taken.priors
