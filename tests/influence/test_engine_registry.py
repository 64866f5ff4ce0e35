"""An engine is one file and one registration: the oracle plugs into voi, lookahead, tree and the planner."""

import json

import numpy as np
import pytest

from sensorplan.cli.main import main
from sensorplan.descriptions.loader import library_files
from sensorplan.influence import engines
from sensorplan.influence.sensing import ChanceVariable, SensingProblem, SensoryAction
from support.oracle_engine import OracleEngine, register_oracle

NIGHT = [str(p) for p in library_files("night_door")]
NIGHT_REQUESTS = ["--request", "clock_watch:lights=0.2", "--request", "beta_est_linestriper:vehicle=2+linestriper=2",
                  "--request", "pinger_sonars:sonars=0.5"]


@pytest.fixture(autouse=True)
def oracle():
    register_oracle()


def output(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    assert code == 0, err
    return out


def test_a_registered_engine_answers_voi_as_the_built_in_ones_do(capsys):
    docs = {e: json.loads(output(capsys, "voi", *NIGHT, "--task", "night_door", *NIGHT_REQUESTS, "--engine", e,
                                 "--json")) for e in ("oracle", "fast", "pgmpy")}
    assert docs["oracle"]["engine"] == "oracle" and docs["oracle"]["engine_reason"] == "asked for"
    for e in ("fast", "pgmpy"):
        for key in ("evpi", "eu_uninformed"):
            assert docs["oracle"][key] == pytest.approx(docs[e][key], abs=1e-9)
        assert docs["oracle"]["evpi_by_variable"] == pytest.approx(docs[e]["evpi_by_variable"], abs=1e-9)
        assert [m["evsi"] for m in docs["oracle"]["models"]] == pytest.approx([m["evsi"] for m in docs[e]["models"]],
                                                                              abs=1e-9)
        assert [r["granted"] for r in docs["oracle"]["requests"]] == [r["granted"] for r in docs[e]["requests"]]


def test_a_registered_engine_plans_the_lookahead_and_draws_the_tree(capsys):
    plans = {e: json.loads(output(capsys, "lookahead", *NIGHT, "--task", "night_door", *NIGHT_REQUESTS,
                                  "--engine", e, "--json")) for e in ("oracle", "fast")}
    assert plans["oracle"]["engine"] == "oracle"
    for key in ("optimal", "myopic"):
        assert plans["oracle"][key]["value"] == pytest.approx(plans["fast"][key]["value"], abs=1e-9)
        assert plans["oracle"][key]["first"] == plans["fast"][key]["first"]
    trees = {e: json.loads(output(capsys, "tree", *NIGHT, "--task", "night_door", *NIGHT_REQUESTS, "--engine", e,
                                  "--format", "json")) for e in ("oracle", "fast")}
    values = {e: sorted(round(n["value"], 9) for n in t["nodes"] if "value" in n) for e, t in trees.items()}
    assert values["oracle"] == values["fast"]


def test_the_planner_runs_on_a_registered_engine_and_takes_the_same_actions(capsys):
    runs = {e: json.loads(output(capsys, "door", "--beta", "90", "--uncertainty", "medium", "--engine", e, "--json"))
            for e in ("oracle", "fast")}
    assert {c["engine"] for c in runs["oracle"]["cycles"]} == {"oracle"}
    assert runs["oracle"]["actions"] == runs["fast"]["actions"] == ["beta_est", "finder", "pinger"]
    assert runs["oracle"]["actuator_action"] == runs["fast"]["actuator_action"] == "go"
    for a, b in zip(runs["oracle"]["cycles"], runs["fast"]["cycles"]):
        assert a["beliefs"] == pytest.approx(b["beliefs"], abs=1e-12)
        assert [r["evsi"] for r in a["requests"]] == pytest.approx([r["evsi"] for r in b["requests"]], abs=1e-9)


def test_an_unknown_engine_is_a_usage_error_listing_the_registered_ones(capsys):
    assert main(["voi", *NIGHT, "--task", "night_door", "--engine", "orcale"]) == 2
    err = capsys.readouterr().err
    assert "--engine" in err and "oracle" in err and "Traceback" not in err
    with pytest.raises(ValueError, match="no engine named 'orcale'; the engines are auto, fast, pgmpy, oracle"):
        engines.engine("orcale")


@pytest.mark.parametrize("bad", [object(), "auto", "no spaces allowed"])
def test_an_engine_without_the_protocol_or_a_usable_name_is_refused_at_registration(bad):
    with pytest.raises((TypeError, ValueError)):
        if isinstance(bad, str):
            engines.register(OracleEngine(), bad)
        else:
            engines.register(bad, "broken")
    assert "broken" not in engines.names()


def _chain(n: int) -> SensingProblem:
    """n binary variables in a chain, each depending on the one before, with a report about the last."""
    first = ChanceVariable.root("v0", ("a", "b"), np.array([0.5, 0.5]))
    rest = [ChanceVariable(f"v{i}", ("a", "b"), (f"v{i - 1}",), np.array([[0.9, 0.2], [0.1, 0.8]]))
            for i in range(1, n)]
    report = SensoryAction("r", (f"v{n - 1}",), ("x", "y"), np.array([[0.8, 0.3], [0.2, 0.7]]))
    return SensingProblem((first, *rest), ("go", "stay"), {"v0": np.array([[1.0, -1.0], [0.0, 0.0]])}, (report,))


def test_auto_takes_fast_while_the_dense_belief_is_small_and_the_junction_tree_and_pgmpy_beyond_and_says_why():
    small, large = _chain(16), _chain(17)
    assert small.joint_entries == engines.AUTO_DENSE_LIMIT
    assert engines.choose("auto", small).name == "fast"
    chosen = engines.choose("auto", large)
    assert chosen.name == "fast+pgmpy" and "131072 entries" in chosen.reason
    assert engines.valuation(large).evsi == pytest.approx(engines.valuation(large, engine="fast").evsi, abs=1e-12)


def test_every_question_takes_the_problems_own_semantics_when_none_is_given():
    from sensorplan.descriptions import State, compile_task, load_library
    from sensorplan.descriptions.model import Request

    requests = [Request("finder_sonars", {"vehicle": 100.0, "sonars": 100.0}),
                Request("beta_est_linestriper", {"vehicle": 8.0, "sonars": 8.0, "linestriper": 8.0})]
    problem = compile_task(load_library("door"), "door_traverser",
                           State({"uncertainty": 0.18, "heading_uncertainty": 2.0}), requests).problem
    assert problem.semantics == "paper"
    paper, joint = engines.evpi(problem, semantics="paper"), engines.evpi(problem, semantics="joint")
    assert paper != pytest.approx(joint)
    assert engines.evpi(problem) == paper
    for engine in ("fast", "pgmpy"):
        assert engines.valuation(problem, engine=engine).evsi.tolist() == pytest.approx(
            engines.valuation(problem, "paper", engine).evsi.tolist(), abs=1e-12)
    assert engines.valuation(problem, "joint").evsi.tolist() != pytest.approx(engines.valuation(problem).evsi.tolist())
    # The door task's cost rule is the dearest sensor's (sec. 4.4.5), in every valuation.
    assert problem.action_costs().tolist() == [100.0, 8.0]
    assert engines.valuation(problem).cost.tolist() == [100.0, 8.0]


def test_an_unregistered_engine_is_gone_and_an_unknown_one_cannot_be_unregistered():
    engines.register(OracleEngine(), "second_oracle")
    assert "second_oracle" in engines.names()
    engines.unregister("second_oracle")
    assert "second_oracle" not in engines.names() and "oracle" in engines.names()
    with pytest.raises(ValueError, match="no engine named 'second_oracle'"):
        engines.engine("second_oracle")
    with pytest.raises(ValueError, match="no engine named 'second_oracle' to unregister; the engines are fast, pgmpy"):
        engines.unregister("second_oracle")


def test_the_posterior_and_a_reports_probabilities_under_auto_are_the_chosen_engines():
    z = ChanceVariable.root("z", ("a", "b"), np.array([0.25, 0.75]))
    w = ChanceVariable("w", ("x", "y"), ("z",), np.array([[0.9, 0.2], [0.1, 0.8]]))
    problem = SensingProblem((z, w), ("p", "q"), {"z": np.eye(2)},
                             (SensoryAction("m", "w", ("yes", "no"), np.array([[0.7, 0.4], [0.3, 0.6]])),))
    joint = np.array([[0.25 * 0.9, 0.25 * 0.1], [0.75 * 0.2, 0.75 * 0.8]])
    assert engines.posterior(problem, ["z", "w"]) == pytest.approx(joint)
    assert engines.posterior(problem, ["w", "z"]) == pytest.approx(joint.T)
    p_w = joint.sum(axis=0)
    assert engines.report_probabilities(problem, "m") == pytest.approx([0.7 * p_w[0] + 0.4 * p_w[1],
                                                                       0.3 * p_w[0] + 0.6 * p_w[1]])
