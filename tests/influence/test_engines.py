"""The fast, the pgmpy and the oracle engines give the same values, and pyAgrum agrees with them."""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

from sensorplan.descriptions.compile import State, compile_task
from sensorplan.descriptions.errors import DescriptionError
from sensorplan.descriptions.loader import load, load_library
from sensorplan.descriptions.model import Request
from sensorplan.influence import ChanceVariable, SensingProblem, SensoryAction, engines, examples
from sensorplan.influence.engines import beliefs, choose, evpi, together_evsi, valuation
from sensorplan.influence.lookahead import myopic_plan, optimal_plan
from sensorplan.influence.trees import myopic_tree
from support.oracle_engine import register_oracle
from support.random_networks import network_task

TOLERANCE = 1e-9
ENGINES = ("fast", "pgmpy", "oracle")


@pytest.fixture(autouse=True)
def oracle():
    register_oracle()


def compiled_network(seed, tmp_path, finding=False):
    files, requests = network_task(seed)
    folder = tmp_path / f"net{seed}"
    folder.mkdir(exist_ok=True)
    for name, text in files.items():
        (folder / name).write_text(text)
    descriptions = load(sorted(folder.glob("*.desc")))
    compiled = compile_task(descriptions, "net", State(), requests)
    if not finding:
        return compiled
    first = compiled.problem.sensing[0]
    for report in first.reports:
        try:
            return compile_task(descriptions, "net", State(findings=(first.finding(report),)), requests)
        except DescriptionError:
            continue  # a report of probability zero cannot be a finding
    raise AssertionError("no report of the first model is possible")


def close(a, b):
    return np.abs(np.asarray(a, dtype=float) - np.asarray(b, dtype=float)).max(initial=0.0) <= TOLERANCE


def assert_engines_agree(problem, plans=False):
    """Every question of the engine protocol answered alike by every engine; with ``plans``, the trees and
    the lookahead's plans too."""
    names = [s.name for s in problem.sensing]
    variables = [v.name for v in problem.variables]
    answers = {}
    for engine in ENGINES:
        got = answers[engine] = {}
        got["beliefs"] = beliefs(problem, engine)
        got["actions"] = engines.action_values(problem, engine)
        for semantics in ("paper", "joint"):
            v = valuation(problem, semantics, engine)
            got[semantics] = (v.evsi, v.eu_baseline, v.eu_informed)
            got[f"evpi {semantics}"] = [evpi(problem, None, semantics, engine)] + \
                [evpi(problem, [n], semantics, engine) for n in variables]
            got[f"scores {semantics}"] = [engines.report_scores(problem, n, semantics, engine) for n in names]
        got["reports"] = [engines.report_probabilities(problem, n, engine) for n in names]
        got["together"] = together_evsi(problem, names[:3], engine)
        if plans:
            for semantics in ("paper", "joint"):
                tree = myopic_tree(problem, semantics, engine=engine)
                got[f"tree {semantics}"] = sorted(round(d["value"], 9) for _, d in tree.nodes(data=True)
                                                  if "value" in d)
            horizon = min(2, len(names))
            got["optimal"] = optimal_plan(problem, horizon, engine).value
            got["myopic"] = myopic_plan(problem, horizon, engine).value
        assert np.all(got["joint"][0] >= 0) and np.all(got["paper"][0] >= 0)
    for engine in ENGINES[1:]:
        for key, value in answers["fast"].items():
            other = answers[engine][key]
            if key == "beliefs":
                assert all(close(value[n], other[n]) for n in value), (engine, key)
            elif isinstance(value, tuple) or key.startswith(("scores", "reports")):
                assert all(close(a, b) for a, b in zip(value, other)), (engine, key)
            else:
                assert close(value, other), (engine, key)


@pytest.mark.parametrize("block", range(6))
def test_the_three_engines_agree_to_1e9_on_300_random_networked_tasks_with_and_without_a_finding(block, tmp_path):
    for seed in range(50 * block, 50 * block + 50):
        compiled = compiled_network(seed, tmp_path, finding=seed % 2 == 1)
        assert not compiled.problem.independent
        assert_engines_agree(compiled.problem, plans=True)


def test_the_three_engines_agree_on_a_few_networked_tasks_of_every_shape(tmp_path):
    """The quick sibling of the 300-task sweep, for mutation testing: tasks whose actions outnumber or
    undercount the states, with and without a finding."""
    shapes = set()
    for seed in range(1000, 1012):
        problem = compiled_network(seed, tmp_path, finding=seed % 2 == 1).problem
        shapes |= {len(problem.actions) - len(v.states) > 0 for v in problem.variables}
        assert_engines_agree(problem)
    assert shapes == {True, False}


@pytest.mark.parametrize("seed", range(50))
def test_pyagrum_gives_the_joint_evsi_of_every_report_on_50_random_networked_tasks(seed, tmp_path):
    from support.pyagrum_bridge import pyagrum_network_meu

    problem = compiled_network(1000 + seed, tmp_path, finding=seed % 2 == 0).problem
    valued = valuation(problem, "joint")
    baseline = pyagrum_network_meu(problem, [])
    assert valued.eu_baseline[0] == pytest.approx(baseline, abs=TOLERANCE)
    for i, s in enumerate(problem.sensing):
        assert valued.evsi[i] == pytest.approx(pyagrum_network_meu(problem, [s.name]) - baseline, abs=TOLERANCE)


@pytest.mark.parametrize("uncertainty", [0.0, 0.05, 0.12, 0.3, 0.8])
def test_the_engines_agree_on_the_door_library(uncertainty):
    d = load_library("door")
    requests = [Request("finder_sonars", {"vehicle": 4.0, "sonars": 4.0}),
                Request("beta_est_linestriper", {"vehicle": 8.0, "sonars": 8.0, "linestriper": 8.0}),
                Request("pinger_sonars", {"sonars": 0.5})]
    compiled = compile_task(d, "door_traverser", State({"uncertainty": uncertainty, "heading_uncertainty": 2.0}),
                            requests)
    assert compiled.problem.independent
    assert choose("auto", compiled.problem).name == "fast"
    assert_engines_agree(compiled.problem, plans=True)


def test_the_engines_agree_on_the_lottery_and_give_the_papers_values():
    problem = examples.godfather_problem()
    assert_engines_agree(problem, plans=True)
    valued = valuation(problem, "paper", "pgmpy")
    assert valued.evsi.round(9).tolist() == [39.2, 27.16]  # sec. 2.6


def test_the_engines_agree_on_the_night_door_library_before_and_after_reports():
    d = load_library("night_door")
    requests = [Request("clock_watch", {"lights": 0.2}),
                Request("beta_est_linestriper", {"vehicle": 2.0, "linestriper": 2.0}),
                Request("pinger_sonars", {"sonars": 0.5})]
    compiled = compile_task(d, "night_door", State(), requests)
    assert_engines_agree(compiled.problem)
    seen = tuple(s.finding(r) for s, r in zip(compiled.problem.sensing, ("night_seen", "up")))
    assert_engines_agree(compile_task(d, "night_door", State(findings=seen), requests).problem)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(seed=st.integers(2000, 100_000), finding=st.booleans())
def test_on_networked_tasks_information_is_worth_between_nothing_and_knowing_everything(tmp_path, seed, finding):
    problem = compiled_network(seed, tmp_path, finding).problem
    joint = valuation(problem, "joint", "fast")
    everything = evpi(problem, None, "joint", "fast")
    assert np.all(joint.evsi >= 0) and np.all(joint.evsi <= everything + 1e-9)
    together_value = together_evsi(problem, [s.name for s in problem.sensing], "fast")
    assert max(joint.evsi) - 1e-9 <= together_value <= everything + 1e-9
    paper = valuation(problem, "paper", "fast")
    assert np.all(paper.evsi >= 0)
    # Every report is worth at most knowing the variables it testifies about, in either semantics.
    for semantics, valued in (("joint", joint), ("paper", paper)):
        for s, value in zip(problem.sensing, valued.evsi):
            assert value <= evpi(problem, s.variables, semantics, "fast") + 1e-9, (semantics, s.name)


@pytest.mark.parametrize("semantics", ["paper", "joint"])
def test_the_myopic_tree_of_a_network_folds_back_to_the_engines_values(semantics, tmp_path):
    for seed in range(3000, 3030):
        problem = compiled_network(seed, tmp_path, finding=seed % 2 == 0).problem
        tree = myopic_tree(problem, semantics, engine="oracle")
        root = tree.graph["root"]
        valued = valuation(problem, semantics, "pgmpy")
        for _, child, data in tree.out_edges(root, data=True):
            if data.get("uninformed"):
                continue
            i = [s.name for s in problem.sensing].index(data["label"])
            informed = tree.nodes[child]["value"]
            assert informed - data["baseline"] == pytest.approx(valued.evsi[i], abs=1e-9)


def network_brute_force(problem, joint, unused, horizon):
    """The best plan's value by enumerating every plan, on the dense joint belief (independent of the DP)."""
    from sensorplan.influence.dense import spread, utility_table

    u = utility_table(problem).reshape(len(problem.actions), -1)
    best = float(np.max(u @ joint.reshape(-1)))
    if horizon == 0:
        return best
    for r in unused:
        s = problem.sensing[r]
        weighted = spread(problem, s.likelihood, s.variables) * joint[None, ...]
        value = -problem.delta * problem.action_cost(s)
        for x in range(len(s.reports)):
            px = float(weighted[x].sum())
            if px > 0:
                value += px * network_brute_force(problem, weighted[x] / px, unused - {r}, horizon - 1)
        best = max(best, value)
    return best


@pytest.mark.parametrize("seed", range(4000, 4012))
def test_the_optimal_plan_on_a_network_is_the_best_of_every_plan(seed, tmp_path):
    from sensorplan.influence.dense import posterior

    problem = compiled_network(seed, tmp_path, finding=seed % 2 == 1).problem
    horizon = min(3, len(problem.sensing))
    best = optimal_plan(problem, horizon)
    expected = network_brute_force(problem, posterior(problem), frozenset(range(len(problem.sensing))), horizon)
    assert best.value == pytest.approx(expected, abs=1e-9)
    assert myopic_plan(problem, horizon).value <= best.value + 1e-9


def test_hundreds_of_reports_neither_underflow_nor_overflow_an_engine():
    d = load_library("night_door")
    requests = [Request("clock_watch", {"lights": 0.2}), Request("pinger_sonars", {"sonars": 0.5})]
    compiled = compile_task(d, "night_door", State(), requests)
    clock = compiled.problem.sensing[0]
    # 300 pairs of contradicting reports leave the belief where it was; 301 nights make it all but sure.
    pairs = tuple(clock.finding(r) for _ in range(300) for r in ("night_seen", "day_seen"))
    for findings, night in ((pairs, 0.35), (pairs + (clock.finding("night_seen"),), 0.35 * 0.95 / (0.35 * 0.95 + 0.65 * 0.05))):
        problem = compile_task(d, "night_door", State(findings=findings), requests).problem
        for engine in ("fast", "pgmpy"):  # the oracle would enumerate 601 findings in pure Python
            assert beliefs(problem, engine)["time"][0] == pytest.approx(night, abs=1e-9)
        fast, slow = valuation(problem, "joint", "fast"), valuation(problem, "joint", "pgmpy")
        assert close(fast.evsi, slow.evsi)


@pytest.mark.parametrize("seed", range(5000, 5012))
def test_sensitivity_finds_the_same_thresholds_and_evsis_with_every_engine(seed, tmp_path):
    from sensorplan.planner.sensitivity import one_way, parameters

    compiled = compiled_network(seed, tmp_path)
    d = load(sorted((tmp_path / f"net{seed}").glob("*.desc")))
    tokens = {n: s.tokens for n, s in d.sensors.items()}
    modules = {label: r.model for label, r in compiled.requests.items()}
    for parameter in parameters(d, "net", compiled)[:6]:
        results = {e: one_way(d, compiled, parameter, tokens, modules, engine=e) for e in ENGINES}
        for e in ENGINES[1:]:
            assert [(round(t.at, 9), t.decision, t.before, t.after) for t in results[e].thresholds] == \
                [(round(t.at, 9), t.decision, t.before, t.after) for t in results["fast"].thresholds], (e, parameter)
            for model, (low, high) in results["fast"].evsi.items():
                assert results[e].evsi[model] == pytest.approx((low, high), abs=1e-9)


def test_reports_that_tell_nothing_are_worth_exactly_nothing_together_on_the_shipped_engines():
    """Round-off of the utilities' scale is 0 on the shipped engines (the oracle keeps its raw sums): 40
    networks where the sums leave ~1e-14."""
    rng = np.random.default_rng(1)
    for _ in range(40):
        z = ChanceVariable.root("z", ("a", "b", "c"), rng.dirichlet(np.ones(3)))
        w = ChanceVariable("w", ("x", "y"), ("z",), rng.dirichlet(np.ones(2), size=3).T)
        blind_z = np.repeat(rng.dirichlet(np.ones(2))[:, None], 3, axis=1)
        blind_w = np.repeat(rng.dirichlet(np.ones(2))[:, None], 2, axis=1)
        utilities = {"z": rng.normal(size=(3, 3)) * 100, "w": rng.normal(size=(3, 2)) * 100}
        problem = SensingProblem((z, w), ("p", "q", "r"), utilities,
                                 (SensoryAction("m", "z", ("yes", "no"), blind_z),
                                  SensoryAction("n", "w", ("yes", "no"), blind_w)))
        for engine in ("fast", "pgmpy"):
            assert together_evsi(problem, ["m", "n"], engine) == 0.0, engine
            assert valuation(problem, "joint", engine).evsi.tolist() == [0.0, 0.0], engine


def test_findings_impossible_together_are_refused_by_every_engine_and_a_possible_pair_is_not():
    from sensorplan.influence.sensing import Finding

    z = ChanceVariable.root("z", ("a", "b"), np.array([0.5, 0.5]))
    w = ChanceVariable("w", ("x", "y"), ("z",), np.array([[1.0, 0.0], [0.0, 1.0]]))  # w copies z
    utilities = {"z": np.array([[1.0, 0.0], [0.0, 1.0]])}
    says_a, says_y = Finding("z is a", ("z",), np.array([1.0, 0.0])), Finding("w is y", ("w",), np.array([0.0, 1.0]))
    says_x = Finding("w is x", ("w",), np.array([1.0, 0.0]))
    never = SensingProblem((z, w), ("p", "q"), utilities, findings=(says_a, says_y))
    fine = SensingProblem((z, w), ("p", "q"), utilities, findings=(says_a, says_x))
    for engine in ENGINES:
        with pytest.raises(ValueError, match="impossible together"):
            beliefs(never, engine)
        assert beliefs(fine, engine)["z"].tolist() == pytest.approx([1.0, 0.0]), engine
