"""Invariants of the value of information, for any problem hypothesis can think of."""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from sensorplan.influence import (
    SensingProblem,
    SensoryAction,
    action_values,
    assess,
    assess_all,
    diagram_evsi,
    meu,
    to_influence_diagram,
)
from sensorplan.influence import engines as sensing_module
from sensorplan.influence import values
from support.strategies import distributions, likelihoods, sensing_problems

TOL = 1e-9
fast = settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def _with_action(problem: SensingProblem, action: SensoryAction) -> SensingProblem:
    return SensingProblem(problem.variables, problem.actions, problem.utilities, (action,), problem.delta)


@fast
@given(sensing_problems(), st.sampled_from(values.SEMANTICS))
def test_evsi_lies_between_zero_and_evpi(problem, semantics):
    for a in assess_all(problem, semantics):
        var = problem.sensory_action(a.name).variables[0]
        bound = sensing_module.evpi(problem, [var], semantics=semantics)
        assert -TOL <= a.evsi <= bound + TOL
        assert bound <= sensing_module.evpi(problem, semantics=semantics) + TOL


@fast
@given(sensing_problems(), st.data())
def test_uninformative_report_is_worth_nothing(problem, data):
    var = problem.variables[0]
    column = data.draw(distributions(3))
    flat = SensoryAction("flat", var.name, ("x0", "x1", "x2"), np.tile(column[:, None], (1, len(var.states))))
    for semantics in values.SEMANTICS:
        assert assess(_with_action(problem, flat), "flat", semantics).evsi == pytest.approx(0.0, abs=TOL)


@fast
@given(sensing_problems(), st.randoms(use_true_random=False))
def test_perfect_report_is_worth_the_evpi_of_its_variable(problem, rnd):
    var = problem.variables[0]
    order = list(range(len(var.states)))
    rnd.shuffle(order)
    perfect = SensoryAction("perfect", var.name, tuple(f"x{i}" for i in order), np.eye(len(order))[order])
    p = _with_action(problem, perfect)
    for semantics in values.SEMANTICS:
        expected = sensing_module.evpi(p, [var.name], semantics=semantics)
        assert assess(p, "perfect", semantics).evsi == pytest.approx(expected, abs=1e-7)


@fast
@given(sensing_problems(), st.floats(0.01, 50.0), st.floats(-1000.0, 1000.0))
def test_affine_change_of_utilities_eq_2_6_keeps_every_ranking(problem, scale, shift):
    changed = SensingProblem(problem.variables, problem.actions,
                             {k: scale * u + shift for k, u in problem.utilities.items()},
                             problem.sensing, scale * problem.delta)
    before, after = action_values(problem), action_values(changed)
    assert after == pytest.approx(scale * before + shift * len(problem.variables), abs=1e-6)
    # EU(a) moves by the same affine map, so the ranking of actuator actions is kept.
    for i in range(len(before)):
        for j in range(len(before)):
            if before[i] > before[j] + 1e-6:
                assert after[i] > after[j]
    for semantics in values.SEMANTICS:
        a, b = assess_all(problem, semantics), assess_all(changed, semantics)
        assert [scale * x.evsi for x in a] == pytest.approx([y.evsi for y in b], abs=1e-6)
        # With Delta scaled alike (sec. 4.3), each ratio's margin over Delta scales by A > 0:
        # the ranking of requests and which of them beat Delta are unchanged.
        assert [scale * (x.ratio - problem.delta) for x in a] == pytest.approx(
            [y.ratio - changed.delta for y in b], abs=1e-6)


@fast
@given(sensing_problems(max_variables=1))
def test_paper_and_joint_agree_on_single_variable_tasks(problem):
    paper = assess_all(problem, "paper")
    joint = assess_all(problem, "joint")
    for p, j in zip(paper, joint):
        assert (p.evsi, p.eu_informed, p.eu_baseline) == pytest.approx((j.evsi, j.eu_informed, j.eu_baseline), abs=TOL)


@settings(max_examples=60, deadline=None)
@given(sensing_problems(max_variables=2, max_sensing=2))
def test_joint_fast_path_agrees_with_the_exact_influence_diagram(problem):
    base = meu(to_influence_diagram(problem))
    for a in assess_all(problem, "joint"):
        exact = meu(to_influence_diagram(problem, [a.name])) - base
        assert a.evsi == pytest.approx(exact, abs=1e-9)
        assert a.eu_baseline == pytest.approx(base, abs=1e-9)


@fast
@given(sensing_problems())
def test_batch_and_single_evaluation_agree(problem):
    for semantics in values.SEMANTICS:
        batch = assess_all(problem, semantics)
        single = [assess(problem, s.name, semantics) for s in problem.sensing]
        assert [a.evsi for a in batch] == pytest.approx([a.evsi for a in single], abs=1e-12)


@fast
@given(st.integers(2, 4), st.integers(2, 4), st.data())
def test_evsi_never_negative_on_raw_tables(q, n, data):
    prior = data.draw(distributions(q))
    likelihood = data.draw(likelihoods(n, q))
    utility = np.array(data.draw(st.lists(st.floats(-100, 100), min_size=3 * q, max_size=3 * q))).reshape(3, q)
    gain = values.evsi(prior, likelihood, utility)
    assert gain >= 0.0
    assert gain <= values.evpi(prior, utility) + TOL


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 10_000))
def test_general_evsi_is_bounded_by_evpi_of_the_reported_variable(seed):
    from support.random_diagrams import random_case
    from sensorplan.influence import diagram_evpi

    case = random_case(seed)
    gain = diagram_evsi(case.diagram, case.report)
    assert -TOL <= gain <= diagram_evpi(case.diagram, [case.report.parents[0]]) + TOL


@fast
@given(sensing_problems(), st.sampled_from(list(values.CostRule)), st.lists(st.floats(0.0, 100.0), min_size=1,
                                                                             max_size=3))
def test_combined_costs_follow_the_cost_rule_however_the_problem_is_built(problem, rule, costs):
    priced = [SensoryAction(s.name, s.variables, s.reports, s.likelihood, tuple(costs)) for s in problem.sensing]
    built = SensingProblem(problem.variables, problem.actions, problem.utilities, priced, problem.delta, rule)
    expected = [values.combined_cost(costs, rule)] * len(priced)
    assert built.action_costs().tolist() == expected
    assert [built.action_cost(s) for s in priced] == expected
    trusted = SensingProblem.trusted(built.variables, built.actions, built.utilities, priced, built.delta, rule)
    assert trusted.action_costs().tolist() == expected
    cheaper = [SensoryAction(s.name, s.variables, s.reports, s.likelihood, (0.5,)) for s in priced]
    assert built.with_sensing(cheaper).action_costs().tolist() == [0.5] * len(cheaper)
    assert not built.action_costs().flags.writeable
