"""The fast engine's value of requests when the utility depends on one hypothesis variable: every request's
P(x, h | e) read off the pairs P(O, H | e) in one gather, checked against pgmpy's elimination."""

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from sensorplan.influence import SensingProblem, SensoryAction, engines
from sensorplan.influence.sensing import Finding
from support.random_networks import random_variables


def hypothesis_problem(seed: int, finding: bool) -> SensingProblem:
    """A random network, a utility on one variable, and one to six requests of one to four reports, each
    about any variable (H itself, and one variable twice, included)."""
    rng = np.random.default_rng(seed)
    variables = random_variables(seed)
    h = variables[int(rng.integers(len(variables)))]
    actions = tuple(f"a{k}" for k in range(int(rng.integers(2, 4))))
    sensing = []
    for i in range(int(rng.integers(1, 7))):
        v = variables[int(rng.integers(len(variables)))]
        table = rng.gamma(0.7, size=(int(rng.integers(1, 5)), v.card))
        sensing.append(SensoryAction(f"r{i}", v.name, tuple(f"x{j}" for j in range(len(table))),
                                     table / table.sum(axis=0, keepdims=True)))
    findings = ()
    if finding:
        seen = variables[int(rng.integers(len(variables)))]
        findings = (Finding("e", (seen.name,), rng.uniform(0.1, 1.0, seen.card)),)
    utility = rng.normal(0.0, 10.0, size=(len(actions), h.card))
    return SensingProblem(tuple(variables), actions, {h.name: utility}, tuple(sensing), findings=findings)


@given(st.integers(0, 2**32 - 1), st.booleans(), st.sampled_from(["joint", "paper"]))
@settings(max_examples=80, deadline=None)
def test_requests_of_any_shape_about_any_variable_are_valued_as_pgmpys_elimination_does(seed, finding, semantics):
    problem = hypothesis_problem(seed, finding)
    fast = engines.valuation(problem, semantics, "fast")
    slow = engines.valuation(problem, semantics, "pgmpy")
    np.testing.assert_allclose(fast.evsi, slow.evsi, atol=1e-9)
    np.testing.assert_allclose(fast.eu_baseline, slow.eu_baseline, atol=1e-9)
    np.testing.assert_allclose(fast.eu_informed, slow.eu_informed, atol=1e-9)


def test_a_request_of_one_report_tells_nothing_and_is_worth_exactly_nothing():
    problem = hypothesis_problem(5, False)
    v = problem.variables[0]
    mute = SensoryAction("mute", v.name, ("x",), np.ones((1, v.card)))
    valued = engines.valuation(SensingProblem(problem.variables, problem.actions, problem.utilities,
                                              problem.sensing + (mute,)), "joint", "fast")
    assert valued.evsi[-1] == 0.0
    assert valued.eu_informed[-1] == pytest.approx(valued.eu_baseline[-1], abs=0.0)
