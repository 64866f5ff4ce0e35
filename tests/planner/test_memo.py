"""The decision memo: a round or an action on a compiled problem is decided once, and is what deciding it
afresh gives; another problem, token count or rule is another decision."""

from sensorplan.descriptions.compile import State, TaskCompiler
from sensorplan.descriptions.loader import load_library
from sensorplan.influence import engines
from sensorplan.planner.grant_rules import GrantRule
from sensorplan.planner.grants import grant_round
from sensorplan.planner.memo import DecisionMemo

FACTORY = load_library("factory")
REQUESTS = [m.default_request() for m in FACTORY.models.values()]
MODULES = {r.label(): r.model for r in REQUESTS}


def test_a_remembered_round_is_the_round_decided_afresh_and_other_inputs_are_other_rounds():
    compiler, memo = TaskCompiler(FACTORY, "inspect_machine"), DecisionMemo()
    c = compiler.compile(State(), REQUESTS)
    tokens = {name: s.tokens for name, s in FACTORY.sensors.items()}
    first = memo.grant_round(c, tokens, MODULES, None, (), GrantRule.MYOPIC, "auto")
    assert list(first) == grant_round(c, tokens, MODULES)
    assert memo.grant_round(c, tokens, MODULES, None, (), GrantRule.MYOPIC, "auto") is first
    none_free = memo.grant_round(c, {**tokens, "arm": 0}, MODULES, None, (), GrantRule.MYOPIC, "auto")
    assert [e.granted for e in first].count(True) == 1 and not any(e.granted for e in none_free)
    joint = memo.grant_round(c, tokens, MODULES, None, (), GrantRule.JOINT, "auto")
    assert list(joint) == grant_round(c, tokens, MODULES, rule=GrantRule.JOINT)
    after = compiler.compile(State(findings=(c.problem.sensing[1].finding("shaking"),)), REQUESTS)
    assert memo.grant_round(after, tokens, MODULES, None, (), GrantRule.MYOPIC, "auto") != first


def test_a_remembered_action_is_the_best_action_now_and_its_values_are_a_copy():
    compiler, memo = TaskCompiler(FACTORY, "inspect_machine"), DecisionMemo()
    c = compiler.compile(State(), ())
    action, eu = memo.actuator_action(c, "auto")
    assert (action, max(eu.values())) == engines.uninformed(c.problem)
    eu["run"] = -1.0
    assert memo.actuator_action(c, "auto")[1]["run"] == 0.6 * 100 + 0.3 * 40 + 0.1 * -200


def test_an_evicted_entry_is_decided_again():
    compiler, memo = TaskCompiler(FACTORY, "inspect_machine", keep=8), DecisionMemo(limit=1)
    tokens = {name: s.tokens for name, s in FACTORY.sensors.items()}
    a = compiler.compile(State(), REQUESTS)
    b = compiler.compile(State(), REQUESTS[:2])
    first = memo.grant_round(a, tokens, MODULES, None, (), GrantRule.MYOPIC, "auto")
    memo.grant_round(b, tokens, MODULES, None, (), GrantRule.MYOPIC, "auto")
    again = memo.grant_round(a, tokens, MODULES, None, (), GrantRule.MYOPIC, "auto")
    assert again == first and again is not first
