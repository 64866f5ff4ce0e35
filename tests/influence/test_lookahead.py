"""The optimal sensing plan by dynamic programming, against an enumeration of every plan."""

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from sensorplan.influence import ChanceVariable, SensingProblem, SensoryAction
from sensorplan.influence.lookahead import MAX_BELIEFS, myopic_plan, optimal_plan, policy_tree
from sensorplan.influence.limits import TooLarge
from support.strategies import sensing_problems


def act_value(problem, belief):
    return max(sum(float(b @ problem.utilities[v.name][a]) for v, b in zip(problem.variables, belief))
               for a in range(len(problem.actions)))


def brute_force(problem, belief, unused, horizon):
    """The best objective over every plan: act now, or any unused request then the best plan after each report."""
    best = act_value(problem, belief)
    if horizon == 0:
        return best
    for r in unused:
        s = problem.sensing[r]
        v = [x.name for x in problem.variables].index(s.variables[0])
        total = -problem.delta * problem.action_cost(s)
        for x in range(len(s.reports)):
            joint = s.likelihood[x] * belief[v]
            if joint.sum() > 0:
                after = list(belief)
                after[v] = joint / joint.sum()
                total += joint.sum() * brute_force(problem, after, unused - {r}, horizon - 1)
        best = max(best, total)
    return best


@settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(sensing_problems(max_variables=2, max_sensing=4), st.integers(0, 4))
def test_the_optimal_plan_is_the_best_of_every_plan_and_the_myopic_one_no_better(problem, horizon):
    problem = dataclasses.replace(problem, delta=problem.delta / 50)
    expected = brute_force(problem, [v.prior for v in problem.variables], frozenset(range(len(problem.sensing))),
                           horizon)
    best = optimal_plan(problem, horizon)
    assert best.value == pytest.approx(expected, abs=1e-9)
    assert myopic_plan(problem, horizon).value <= best.value + 1e-9
    assert best.value >= act_value(problem, [v.prior for v in problem.variables]) - 1e-12


def two_weak_sensors():
    """Each sensor alone cannot move the belief past the action's threshold; two that agree can."""
    z = ChanceVariable.root("z", ("on", "off"), np.array([0.5, 0.5]))
    weak = np.array([[0.7, 0.3], [0.3, 0.7]])
    return SensingProblem((z,), ("go", "stay"), {"z": np.array([[1.0, -4.0], [0.0, 0.0]])},
                          (SensoryAction("a", "z", ("yes", "no"), weak, (0.01,)),
                           SensoryAction("b", "z", ("yes", "no"), weak, (0.01,))), delta=1.0)


def test_two_weak_sensors_each_worthless_alone_are_worth_sensing_together():
    p = two_weak_sensors()
    myopic, best = myopic_plan(p), optimal_plan(p)
    assert myopic.first is None and myopic.value == 0.0
    assert best.first == "a"                                           # ties: the request listed first
    yes = best.tree.reports[0][2]
    assert yes.sense == "b" and best.tree.reports[1][2].action == "stay"
    # a says yes (1/2): b agrees with probability 0.58, then P(on) = 0.49 / 0.58 and go pays 5 P(on) - 4.
    after_yes = 0.58 * (5 * 0.49 / 0.58 - 4) - 0.01
    assert best.value == pytest.approx(0.5 * after_yes - 0.01)
    assert policy_tree(best).number_of_nodes() == 5  # a; b after yes; go and stay after b; stay after no


def test_a_plan_reads_as_json_and_as_a_tree_with_every_step_named():
    best = optimal_plan(two_weak_sensors())
    after_b = 0.58 * (5 * 0.49 / 0.58 - 4)
    doc = best.tree.to_json()
    assert set(doc) == {"sense", "label", "value", "cost", "reports"} and (doc["sense"], doc["cost"]) == ("a", 0.01)
    assert doc["label"] == "sense a"
    assert [r["report"] for r in doc["reports"]] == ["yes", "no"]
    assert [r["probability"] for r in doc["reports"]] == pytest.approx([0.5, 0.5])
    yes, no = (r["then"] for r in doc["reports"])
    assert no == {"act": "stay", "label": "act stay", "value": 0.0}
    assert yes["sense"] == "b" and yes["value"] == pytest.approx(after_b - 0.01)
    assert [r["then"]["act"] for r in yes["reports"]] == ["go", "stay"]
    tree = policy_tree(best)
    assert tree.graph["name"] == "optimal sensing plan"
    assert policy_tree(best, "mine").graph["name"] == "mine"
    root = tree.graph["root"]
    assert tree.nodes[root]["label"] == "sense a" and tree.nodes[root]["value"] == pytest.approx(best.value)
    labels = {tree.edges[e]["label"]: tree.nodes[e[1]]["label"] for e in tree.out_edges(root)}
    assert labels == {"yes": "sense b", "no": "act stay"}
    assert all(tree.edges[e]["probability"] == pytest.approx(0.5) for e in tree.out_edges(root))
    after = next(e[1] for e in tree.out_edges(root) if tree.edges[e]["label"] == "yes")
    assert tree.nodes[after]["value"] == pytest.approx(after_b - 0.01)
    assert sorted(tree.edges[e]["label"] for e in tree.out_edges(after)) == ["no", "yes"]


def test_acting_wins_a_tie_with_sensing_and_the_horizon_limits_the_plan():
    p = dataclasses.replace(two_weak_sensors(), sensing=tuple(
        SensoryAction(s.name, s.variables, s.reports, s.likelihood, (0.0000001,)) for s in two_weak_sensors().sensing))
    assert optimal_plan(p, horizon=1).first is None   # one sensor alone: acting ties at best, and wins
    assert optimal_plan(p, horizon=2).first == "a"


def test_a_plan_too_large_is_refused_naming_its_size():
    z = ChanceVariable.root("z", tuple(f"s{i}" for i in range(4)), np.full(4, 0.25))
    many = tuple(SensoryAction(f"m{i}", "z", tuple(f"x{j}" for j in range(8)), np.full((8, 4), 1 / 8), (1.0,))
                 for i in range(12))
    p = SensingProblem((z,), ("a", "b"), {"z": np.zeros((2, 4))}, many, delta=0.1)
    with pytest.raises(TooLarge) as refused:
        optimal_plan(p)
    # The sets of reports seen: sum over k of C(12, k) 8^k = 9^12.
    assert str(refused.value) == (f"a sensing plan to horizon 12 over m0, m1, m2, m3, m4, m5, m6, m7, ... (12 "
                                  f"requests) needs {9 ** 12} beliefs; the limit is {MAX_BELIEFS}")
    with pytest.raises(TooLarge, match=f" needs {1 + 12 * 8 + 66 * 8**2 + 220 * 8**3 + 495 * 8**4 + 792 * 8**5} "):
        optimal_plan(p, horizon=5)
    assert optimal_plan(p, horizon=2).first is None and math.isfinite(optimal_plan(p, horizon=2).value)


TWO_WEAK = '''# Two cheap, weak sensors: either alone cannot move the belief past go's threshold (P(on) > 0.8).
%aa go stay
%ws on off
%r yes no
%%
sensor "left" { 1 "0.01" }
sensor "right" { 1 "0.01" }
task "probe" {
    modules { a b }
    actuator_actions { go stay }
    world_states { on off }
    delta = "1"
    utilities { U( go , on ) = "1" U( go , off ) = "-4" U( stay , on ) = "0" U( stay , off ) = "0" }
    priors { P( on ) = "0.5" P( off ) = "0.5" }
}
mmodel "a" { reports { yes no } world_states { on off }
    probs { P( yes | on ) = "0.7" P( no | on ) = "0.3" P( yes | off ) = "0.3" P( no | off ) = "0.7" } }
mmodel "b" { reports { yes no } world_states { on off }
    probs { P( yes | on ) = "0.7" P( no | on ) = "0.3" P( yes | off ) = "0.3" P( no | off ) = "0.7" } }
'''


def test_the_lookahead_command_gives_both_plans_and_the_gap(tmp_path, capsys):
    import json

    from sensorplan.cli.main import main

    desc = tmp_path / "twoweak.desc"
    desc.write_text(TWO_WEAK)
    argv = ["lookahead", str(desc), "--task", "probe", "--request", "a:left=1", "--request", "b:right=1"]
    assert main([*argv, "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["horizon"] == 2 and doc["optimal"]["first"] == "a:left=1" and doc["myopic"]["first"] is None
    assert doc["gap"] == pytest.approx(doc["optimal"]["value"]) and doc["myopic"]["value"] == 0.0
    assert doc["optimal"]["tree"]["reports"][0]["then"]["sense"] == "b:right=1"
    assert main([*argv, "--horizon", "1", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["optimal"]["first"] is None
    png = tmp_path / "plan.png"
    assert main([*argv, "--format", "png", "-o", str(png)]) == 0 and png.read_bytes()[:4] == b"\x89PNG"
    assert main([*argv]) == 0 and "gap (optimal - myopic): 0.05" in capsys.readouterr().out
    for bad, message in ((["--horizon", "-1"], "a horizon from 0 to 1000"), (["--format", "png"], "-o FILE.png")):
        assert main([*argv, *bad]) == 2 and message in capsys.readouterr().err
    assert main(["lookahead", str(desc), "--task", "probe"]) == 2
    assert "--request" in capsys.readouterr().err


def _first_grant(compiled, descriptions, task, rule):
    from sensorplan.planner.grants import GrantRule, grant_round

    tokens = {n: s.tokens for n, s in descriptions.sensors.items()}
    modules = {label: descriptions.models[r.model].module(descriptions.task(task).module_set())
               for label, r in compiled.requests.items()}
    granted = [e for e in grant_round(compiled, tokens, modules, rule=GrantRule(rule)) if e.granted]
    # The first grant of a round is its best ratio (under the joint rule, the joint EVSI per cost alone).
    best = max(granted, key=lambda e: e.ratio, default=None)
    return None if best is None else best.decision.name


@pytest.mark.parametrize("uncertainty, first", [(0.05, "pinger_sonars"), (0.18, "beta_est_linestriper"),
                                                (0.40, "finder_sonars")])
def test_the_myopic_plans_first_request_is_the_planners_first_grant_at_table_72s_states(uncertainty, first):
    from sensorplan.descriptions import compile_task, load_library
    from sensorplan.descriptions.compile import State
    from sensorplan.sim.door import model_world_state, module_requests

    d = load_library("door")
    compiled = compile_task(d, "door_traverser", State(model_world_state(uncertainty)), module_requests(uncertainty))
    assert compiled.problem.semantics == "paper"
    planned = myopic_plan(compiled.problem, 1).first
    assert _first_grant(compiled, d, "door_traverser", "myopic") == planned
    assert compiled.requests[planned].model == first


@pytest.mark.parametrize("rule", ["myopic", "joint"])
def test_the_myopic_plans_first_request_is_the_planners_first_grant_on_100_random_tasks(rule, tmp_path):
    from sensorplan.descriptions import compile_task, load
    from support.random_networks import network_task

    for seed in range(100):
        files, requests = network_task(5000 + seed)
        folder = tmp_path / f"t{seed}"
        folder.mkdir()
        for name, text in files.items():
            (folder / name).write_text(text)
        d = load(sorted(folder.glob("*.desc")))
        compiled = compile_task(d, "net", requests=requests, semantics="paper" if seed % 2 else None)
        semantics = "joint" if rule == "joint" else compiled.problem.semantics
        planned = myopic_plan(compiled.problem, 1, semantics=semantics).first
        assert _first_grant(compiled, d, "net", rule) == planned, seed


def test_a_request_whose_ratio_only_equals_delta_is_neither_planned_nor_granted():
    """The rule is EVSI / C > Delta (eq. 4.3): a ratio equal to Delta is not enough, in the plan or the grant."""
    from sensorplan.planner.grants import GrantReason, allocate

    coin = ChanceVariable.root("coin", ("heads", "tails"), np.array([0.5, 0.5]))
    peek = SensoryAction("peek", "coin", ("heads", "tails"), np.eye(2), (1.0,))
    problem = SensingProblem((coin,), ("call_heads", "call_tails"), {"coin": np.eye(2)}, (peek,), delta=0.5)
    from sensorplan.influence.engines import valuation

    valued = valuation(problem)
    assert valued.evsi[0] == 0.5 and valued.ratio[0] == problem.delta  # exactly, in binary
    assert myopic_plan(problem).first is None
    granted, reasons = allocate(valued.ratio, [("eyes",)], {"eyes": 1}, problem.delta)
    assert not granted[0] and reasons[0][0] is GrantReason.BELOW_DELTA
    cheaper = dataclasses.replace(problem, sensing=(dataclasses.replace(peek, costs=(0.999,)),))
    assert myopic_plan(cheaper).first == "peek"


def test_the_myopic_plan_ranks_requests_in_the_semantics_asked_or_the_problems_own():
    """A report on z alone is worth 2.5 over z (paper), and nothing over both variables (joint): w's
    utility makes b the action whatever z is."""
    z = ChanceVariable.root("z", ("z1", "z2"), np.array([0.5, 0.5]))
    w = ChanceVariable.root("w", ("w1", "w2"), np.array([0.5, 0.5]))
    utilities = {"z": np.array([[10.0, 0.0], [5.0, 5.0]]), "w": np.array([[0.0, 0.0], [20.0, 20.0]])}
    see_z = SensoryAction("see z", "z", ("z1", "z2"), np.eye(2), (1.0,))
    paper = SensingProblem((z, w), ("a", "b"), utilities, (see_z,), delta=0.1, semantics="paper")
    joint = dataclasses.replace(paper, semantics="joint")
    assert myopic_plan(paper).first == "see z" and myopic_plan(joint).first is None
    assert myopic_plan(paper, semantics="joint").first is None
    assert myopic_plan(joint, semantics="paper").first == "see z"
    # Valued under the same objective, the exact one: sensing in vain costs Delta x its second.
    assert myopic_plan(joint).value == pytest.approx(25.0)
    assert myopic_plan(paper).value == pytest.approx(25.0 - 0.1 * 1.0)
    assert optimal_plan(paper).value == pytest.approx(25.0) and optimal_plan(paper).first is None


def test_the_lookahead_command_draws_both_plans_in_every_picture_format_and_its_json_labels_both(tmp_path, capsys):
    import json

    from sensorplan.cli.main import main

    desc = tmp_path / "twoweak.desc"
    desc.write_text(TWO_WEAK)
    argv = ["lookahead", str(desc), "--task", "probe", "--request", "a:left=1", "--request", "b:right=1"]
    svg = tmp_path / "plans.svg"
    assert main([*argv, "--format", "svg", "-o", str(svg)]) == 0
    text = svg.read_text()
    assert "act stay" in text and "sense a:left=1" in text and "myopic" in text and "gap 0.05" in text
    page = tmp_path / "plans.html"
    assert main([*argv, "--format", "html", "-o", str(page)]) == 0 and "gap 0.05" in page.read_text()
    assert main([*argv, "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["myopic"]["tree"] == {"act": "stay", "label": "act stay", "value": 0.0}
    assert doc["optimal"]["tree"]["label"] == "sense a:left=1"
    for fmt in ("svg", "html"):
        assert main([*argv, "--format", fmt, "-o", str(tmp_path / "plans.png")]) == 2
        assert f"give -o FILE.{fmt}" in capsys.readouterr().err
