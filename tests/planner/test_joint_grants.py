"""The joint grant rule: concurrent requests granted greedily by the value they add together (sec. 4.4.1)."""

import json

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from sensorplan.cli.main import main
from sensorplan.descriptions import Request, State, compile_task, library_files, load
from sensorplan.influence.engines import together_evsi
from sensorplan.planner.grants import GrantReason, GrantRule, allocate_jointly, grant_round
from support.strategies import sensing_problems

LOTTERY = [str(p) for p in library_files("lottery")]


@pytest.fixture
def lottery_with_courier(tmp_path):
    courier = tmp_path / "courier.desc"
    courier.write_text('%%\nsensor "courier" { 1 "1" }\n')
    return [*LOTTERY, str(courier)]


def test_a_redundant_request_is_granted_by_the_myopic_rule_and_not_by_the_joint_one(lottery_with_courier):
    d = load(lottery_with_courier)
    c = compile_task(d, "lottery", State(), [Request("perfect", {"phone": 1.0}), Request("loose", {"courier": 1.0})])
    tokens = {name: s.tokens for name, s in d.sensors.items()}
    modules = {label: r.model for label, r in c.requests.items()}
    myopic = grant_round(c, tokens, modules)
    joint = grant_round(c, tokens, modules, rule=GrantRule.JOINT)
    assert [e.granted for e in myopic] == [True, True]
    assert [e.granted for e in joint] == [True, False]
    assert joint[1].decision.cause is GrantReason.REDUNDANT and joint[1].marginal_ratio == 0.0
    assert joint[0].marginal_ratio == pytest.approx(39.2)


def test_voi_and_the_planner_take_the_grant_rule_from_the_command_line(lottery_with_courier, capsys):
    argv = ["voi", *lottery_with_courier, "--task", "lottery", "--request", "perfect:phone=1",
            "--request", "loose:courier=1", "--json"]
    assert main(argv) == 0
    assert [r["granted"] for r in json.loads(capsys.readouterr().out)["requests"]] == [True, True]
    assert main([*argv, "--grant-rule", "joint"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["grant_rule"] == "joint"
    assert [(r["granted"], r["reason"]) for r in doc["requests"]] == [(True, "granted"),
                                                                    (False, "redundant with the granted")]
    # The joint rule values requests exactly (joint semantics); the door library is the paper's, for its rule.
    assert main(["door", "--beta", "90", "--uncertainty", "small", "--grant-rule", "joint", "--json"]) == 0
    episode = json.loads(capsys.readouterr().out)
    assert all(r["marginal_ratio"] is not None for c in episode["cycles"] for r in c["requests"])
    assert main(["door", "--beta", "90", "--uncertainty", "small", "--grant-rule", "sometimes"]) == 2


@settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(sensing_problems(max_variables=2, max_sensing=4), st.integers(1, 2))
def test_the_joint_rule_grants_only_while_the_added_value_per_cost_beats_delta(problem, tokens):
    sensors = [("s0",) if i % 2 == 0 else ("s1",) for i in range(len(problem.sensing))]
    costs = [problem.action_cost(s) for s in problem.sensing]
    ratios = [together_evsi(problem, [s]) / c for s, c in zip(problem.sensing, costs)]
    granted, reasons, marginal = allocate_jointly(problem, costs, ratios, sensors, {"s0": tokens, "s1": tokens},
                                                  [None] * len(costs))
    chosen = [s for s, g in zip(problem.sensing, granted) if g]
    for s in ("s0", "s1"):  # never more grants than tokens
        assert sum(1 for g, ss in zip(granted, sensors) if g and s in ss) <= tokens
    # Each grant added more than Delta per cost when it was made, and the set is worth the sum of those additions.
    assert all(marginal[i] is not None and marginal[i] > problem.delta for i, g in enumerate(granted) if g)
    added = sum(marginal[i] * costs[i] for i, g in enumerate(granted) if g)
    assert added == pytest.approx(together_evsi(problem, chosen), abs=1e-7)
    assert all(r[0] is GrantReason.GRANTED for r, g in zip(reasons, granted) if g)
    # Whatever is left beats Delta neither alone (below delta) nor beside the granted (redundant), or has no token.
    for i, (cause, _) in enumerate(reasons):
        if cause is GrantReason.BELOW_DELTA:
            assert not ratios[i] > problem.delta
        if cause is GrantReason.REDUNDANT:
            assert ratios[i] > problem.delta and not marginal[i] > problem.delta


def test_the_joint_rule_grants_a_module_one_of_its_sensor_alternatives_only():
    """Of one module's alternatives (sec. 4.4.3) the joint rule, like the paper's, grants at most one."""
    import numpy as np

    from sensorplan.influence.sensing import ChanceVariable, SensingProblem, SensoryAction

    z = ChanceVariable.root("z", ("a", "b"), np.array([0.5, 0.5]))
    noisy = np.array([[0.8, 0.3], [0.2, 0.7]])
    sensing = tuple(SensoryAction(n, "z", ("x", "y"), noisy, (1.0,)) for n in ("m:left", "m:right", "other"))
    problem = SensingProblem((z,), ("a", "b"), {"z": np.array([[10.0, 0.0], [0.0, 10.0]])}, sensing, delta=0.01)
    ratios = [together_evsi(problem, [s]) for s in sensing]
    granted, reasons, _ = allocate_jointly(problem, [1.0] * 3, ratios, [("l",), ("r",), ("o",)],
                                           {"l": 1, "r": 1, "o": 1}, ["m", "m", None])
    assert sum(granted[:2]) == 1 and granted[2]
    assert GrantReason.ALTERNATIVE_GRANTED in [cause for cause, _ in reasons[:2]]


def test_the_joint_rule_spends_each_token_once_and_breaks_ties_to_the_first_listed():
    import numpy as np

    from sensorplan.influence.sensing import ChanceVariable, SensingProblem, SensoryAction

    z = ChanceVariable.root("z", ("a", "b"), np.array([0.5, 0.5]))
    w = ChanceVariable.root("w", ("a", "b"), np.array([0.5, 0.5]))
    perfect = np.eye(2)
    sensing = (SensoryAction("first", "z", ("x", "y"), perfect, (1.0,)),
               SensoryAction("second", "w", ("x", "y"), np.array([[0.9, 0.2], [0.1, 0.8]]), (1.0,)),
               SensoryAction("twin", "z", ("x", "y"), perfect, (1.0,)))
    actions = ("aa", "ab", "ba", "bb")  # one letter for z, one for w: the two reports complement each other
    u_z = np.array([[10.0 * (a[0] == s) for s in "ab"] for a in actions])
    u_w = np.array([[5.0 * (a[1] == s) for s in "ab"] for a in actions])
    problem = SensingProblem((z, w), actions, {"z": u_z, "w": u_w}, sensing, delta=0.01)
    ratios = [together_evsi(problem, [s]) for s in sensing]
    assert ratios[0] == ratios[2] > ratios[1] > 0
    granted, reasons, marginal = allocate_jointly(problem, [1.0] * 3, ratios, [("s",)] * 3, {"s": 1},
                                                  [None] * 3)
    assert granted == [True, False, False]  # the tie goes to the first listed; one token, one grant
    assert reasons[1] == reasons[2] == (GrantReason.SENSORS_TAKEN, ("s",))
    granted, reasons, _ = allocate_jointly(problem, [1.0] * 3, ratios, [("s",)] * 3, {"s": 2}, [None] * 3)
    assert granted == [True, True, False] and reasons[2] == (GrantReason.SENSORS_TAKEN, ("s",))


def test_the_joint_rule_counts_every_earlier_grant_in_the_value_it_adds_to():
    """Three independent perfect reports: each adds its own EVPI, however many were granted before it."""
    import numpy as np

    from sensorplan.influence.sensing import ChanceVariable, SensingProblem, SensoryAction

    names = ("u", "v", "w")
    variables = tuple(ChanceVariable.root(n, ("a", "b"), np.array([0.5, 0.5])) for n in names)
    sensing = tuple(SensoryAction(f"see {n}", n, ("a", "b"), np.eye(2), (1.0,)) for n in names)
    actions = tuple(f"{x}{y}{z}" for x in "ab" for y in "ab" for z in "ab")  # one letter per variable
    worth = {"u": 30.0, "v": 20.0, "w": 10.0}
    utilities = {n: np.array([[worth[n] * (a[k] == s) for s in "ab"] for a in actions])
                 for k, n in enumerate(names)}
    problem = SensingProblem(variables, actions, utilities, sensing, delta=0.01)
    ratios = [together_evsi(problem, [s]) for s in sensing]
    assert ratios == pytest.approx([15.0, 10.0, 5.0])  # EVPI of each: half the time the guess is wrong
    granted, reasons, marginal = allocate_jointly(problem, [1.0] * 3, ratios, [("s",)] * 3, {"s": 3}, [None] * 3)
    assert granted == [True, True, True]
    assert marginal == pytest.approx([15.0, 10.0, 5.0])
    assert sum(marginal) == pytest.approx(together_evsi(problem, sensing))


@pytest.mark.parametrize("rule", list(GrantRule))
def test_a_grant_rounds_row_in_json_carries_every_field_under_its_name(rule):
    """The rows of ``door --json`` and ``voi --json``: Mr Perfect (39.2) beside Mr Loose (27.16, sec. 2.7)."""
    d = load(LOTTERY)
    c = compile_task(d, "lottery", State(), [Request("perfect", {"phone": 1.0}), Request("loose", {"phone": 2.0})])
    rows = [e.to_json() for e in grant_round(c, {"phone": 1}, {lbl: r.model for lbl, r in c.requests.items()},
                                             rule=rule)]
    joint = rule is GrantRule.JOINT
    expected = [
        {"module": "perfect", "model": "perfect", "sensors": {"phone": 1.0}, "cost": 1.0, "evsi": 39.2,
         "ratio": 39.2, "granted": True, "reason": "granted", "running": False,
         "marginal_ratio": 39.2 if joint else None},
        {"module": "loose", "model": "loose", "sensors": {"phone": 2.0}, "cost": 2.0, "evsi": 27.16,
         "ratio": 13.58, "granted": False, "reason": "phone taken", "running": False,
         "marginal_ratio": 13.58 if joint else None},
    ]
    assert [list(r) for r in rows] == [list(e) for e in expected]  # the fields, in order
    for row, want in zip(rows, expected):
        for key, value in want.items():
            assert row[key] == (pytest.approx(value, abs=1e-12) if isinstance(value, float) else value), key
