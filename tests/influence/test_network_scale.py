"""``auto`` beyond the dense limit: the fast engine's junction tree for what it answers, pgmpy for the rest,
each answer the same as pgmpy's alone."""

import subprocess
import sys

import numpy as np
import pytest

from sensorplan.influence import engines
from sensorplan.influence.chance import ChanceVariable
from sensorplan.influence.network_scale import NetworkScale
from sensorplan.influence.sensing import Finding, SensingProblem, SensoryAction


def _network(n: int = 17, utility_on: tuple[str, ...] = ("v0",)) -> SensingProblem:
    """n binary variables, each with one or two parents before it, a noisy report about every third, and
    utilities on ``utility_on``: beyond the dense limit from n = 17."""
    rng = np.random.default_rng(n)
    variables = [ChanceVariable.root("v0", ("a", "b"), np.array([0.3, 0.7]))]
    for i in range(1, n):
        parents = (f"v{i - 1}",) if i % 3 or i // 2 == i - 1 else (f"v{i - 1}", f"v{i // 2}")
        table = rng.dirichlet([1.0, 1.0], size=[2] * len(parents))
        variables.append(ChanceVariable(f"v{i}", ("a", "b"), parents, np.moveaxis(table, -1, 0)))
    sensing = tuple(SensoryAction(f"r{i}", (f"v{i}",), ("x", "y", "z"),
                                  rng.dirichlet([1.0, 1.0, 1.0], size=2).T) for i in range(0, n, 3))
    utilities = {u: rng.normal(0, 5, size=(3, 2)) for u in utility_on}
    return SensingProblem(tuple(variables), ("go", "wait", "stay"), utilities, sensing)


def test_auto_beyond_the_dense_limit_says_which_engines_answer():
    problem = _network()
    assert problem.joint_entries > engines.AUTO_DENSE_LIMIT
    chosen = engines.choose("auto", problem)
    assert chosen.name == "fast+pgmpy" and "junction tree" in chosen.reason and "pgmpy for the rest" in chosen.reason
    assert isinstance(chosen.engine, engines.Engine)


@pytest.mark.parametrize("utility_on", [("v0",), ("v8",), ("v3", "v11")], ids=["root", "middle", "two"])
@pytest.mark.parametrize("semantics", ["joint", "paper"])
def test_every_question_answers_as_pgmpy_alone_does(utility_on, semantics):
    problem = _network(17, utility_on).with_findings(Finding("seen", ("v5",), np.array([0.8, 0.3])))
    routed, pgmpy = NetworkScale(), engines.engine("pgmpy")
    for name, p in routed.beliefs(problem).items():
        np.testing.assert_allclose(p, pgmpy.beliefs(problem)[name], atol=1e-12)
    np.testing.assert_allclose(routed.posterior(problem, ["v9"]), pgmpy.posterior(problem, ["v9"]), atol=1e-12)
    np.testing.assert_allclose(routed.posterior(problem, ["v9", "v2"]), pgmpy.posterior(problem, ["v9", "v2"]),
                               atol=1e-12)
    np.testing.assert_allclose(routed.action_values(problem), pgmpy.action_values(problem), atol=1e-10)
    np.testing.assert_allclose(routed.report_probabilities(problem, "r3"), pgmpy.report_probabilities(problem, "r3"),
                               atol=1e-12)
    mine, theirs = routed.valuation(problem, semantics), pgmpy.valuation(problem, semantics)
    np.testing.assert_allclose(mine.evsi, theirs.evsi, atol=1e-10)
    np.testing.assert_allclose(mine.eu_baseline, theirs.eu_baseline, atol=1e-10)
    assert routed.together_evsi(problem, ["r0", "r6"]) == pytest.approx(pgmpy.together_evsi(problem, ["r0", "r6"]),
                                                                        abs=1e-10)
    for variables in (["v0"], ["v12"], ["v0", "v12"], [v.name for v in problem.variables]):
        assert routed.evpi(problem, variables) == pytest.approx(pgmpy.evpi(problem, variables), abs=1e-10)
    for variables in (None, ["v0"], ["v12"], ["v3", "v8"]):
        assert engines.evpi(problem, variables, semantics, routed) == pytest.approx(
            engines.evpi(problem, variables, semantics, pgmpy), abs=1e-10)


def test_the_value_of_observations_on_one_hypothesis_never_loads_pgmpy_in_either_semantics():
    script = ("import sys\n"
              "sys.path.insert(0, 'tests/influence')\n"
              "from test_network_scale import _network\n"
              "from sensorplan.influence import engines\n"
              "p = _network(24)\n"
              "engines.valuation(p, 'joint'); engines.beliefs(p); engines.evpi(p, semantics='joint')\n"
              "engines.valuation(p, 'paper'); engines.evpi(p, semantics='paper'); engines.evpi(p, ['v5'], 'paper')\n"
              "engines.action_values(p); engines.posterior(p, ['v3'])\n"
              "print(any(m == 'pgmpy' or m.startswith('pgmpy.') for m in sys.modules))\n")
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120)
    assert done.stdout.strip() == "False", done.stderr


def test_a_question_the_junction_tree_does_not_answer_goes_to_pgmpy():
    problem = _network(30, ("v3", "v11"))  # a utility on two variables: no one hypothesis
    assert engines.valuation(problem, "joint").evsi == pytest.approx(
        engines.valuation(problem, "joint", "pgmpy").evsi, abs=1e-10)
    with pytest.raises(Exception, match="entries"):
        engines.valuation(problem, "joint", "fast")  # the fast engine alone refuses it with its size
