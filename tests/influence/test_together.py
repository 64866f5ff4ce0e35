"""The value of requests observed together: exact, against brute force and the diagram solver."""

import itertools

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from sensorplan.influence import assess, diagram_evsi, meu, solve, to_influence_diagram
from sensorplan.influence.engines import together_evsi
from support.strategies import sensing_problems

TOL = 1e-9


def brute_force(problem, names):
    """Enumerate every joint state and every joint report; the action after them maximises the total."""
    chosen = [problem.sensory_action(n) for n in names]
    variables = problem.variables
    best_now = max(sum(float(v.prior @ problem.utilities[v.name][a]) for v in variables)
                   for a in range(len(problem.actions)))
    total = 0.0
    for reports in itertools.product(*(range(len(s.reports)) for s in chosen)):
        scores = np.zeros(len(problem.actions))
        for states in itertools.product(*(range(len(v.states)) for v in variables)):
            p = np.prod([v.prior[z] for v, z in zip(variables, states)])
            index = {v.name: z for v, z in zip(variables, states)}
            for s, x in zip(chosen, reports):
                p *= s.likelihood[x, index[s.variables[0]]]
            scores += p * np.array([sum(problem.utilities[v.name][a, index[v.name]] for v in variables)
                                    for a in range(len(problem.actions))])
        total += scores.max()
    return total - best_now


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(sensing_problems(max_variables=3, max_sensing=3), st.data())
def test_together_evsi_is_the_brute_force_value(problem, data):
    k = data.draw(st.integers(1, len(problem.sensing)))
    names = [s.name for s in problem.sensing][:k]
    assert together_evsi(problem, names) == pytest.approx(brute_force(problem, names), abs=TOL * 1e3)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(sensing_problems(max_variables=2, max_sensing=3))
def test_together_evsi_is_the_exact_diagram_with_every_report_observed(problem):
    names = [s.name for s in problem.sensing]
    informed = solve(to_influence_diagram(problem, observe=names)).meu
    assert together_evsi(problem, names) == pytest.approx(informed - meu(to_influence_diagram(problem)), abs=1e-7)


@settings(max_examples=80, deadline=None)
@given(sensing_problems(max_variables=3, max_sensing=3))
def test_one_request_together_is_its_joint_evsi_and_adding_one_never_loses(problem):
    names = [s.name for s in problem.sensing]
    for name in names:
        assert together_evsi(problem, [name]) == pytest.approx(assess(problem, name, "joint").evsi, abs=1e-7)
    for k in range(1, len(names)):
        assert together_evsi(problem, names[:k + 1]) >= together_evsi(problem, names[:k]) - 1e-7


def test_a_report_repeated_is_refused_and_none_is_worth_nothing():
    from sensorplan.influence import examples

    p = examples.godfather_problem()
    with pytest.raises(ValueError, match="twice"):
        together_evsi(p, ["loose", "loose"])
    assert together_evsi(p, []) == 0.0
    assert diagram_evsi(examples.godfather(), examples.mr_loose()) == pytest.approx(together_evsi(p, ["loose"]))
