"""The paper's value functions, equation by equation, on the paper's numbers."""

import numpy as np
import pytest

from sensorplan.influence import values
from sensorplan.influence.examples import LOOSE, LOOSE_POSTERIOR_ROUNDED

PRIOR = np.array([0.7, 0.3])  # Godfather: good, bad
UTILITY = np.array([[50.0, 50.0], [106.0, -90.0]])  # state lottery, family lottery


def test_expected_utility_eq_2_3_with_action_dependent_odds_gives_60_and_206():
    p = np.array([[0.5, 0.5], [0.4, 0.6]])
    u = np.array([[100.0, 20.0], [500.0, 10.0]])
    assert values.expected_utilities(p, u) == pytest.approx([60.0, 206.0])


def test_bayes_decision_rule_eq_2_4_picks_the_best_and_breaks_ties_to_the_first():
    assert values.bayes_decision(np.array([60.0, 206.0])) == (1, 206.0)
    assert values.bayes_decision(np.array([5.0, 5.0])) == (0, 5.0)


def test_bayes_rule_on_table_2_1_gives_table_2_2():
    p_report, posterior = values.bayes_rule(PRIOR, LOOSE)
    assert p_report == pytest.approx([0.59, 0.41])
    assert np.round(posterior.T, 2) == pytest.approx(LOOSE_POSTERIOR_ROUNDED)


def test_report_of_probability_zero_keeps_the_prior_without_dividing_by_zero():
    with np.errstate(all="raise"):  # 0 / 0 would raise here
        p_report, posterior = values.bayes_rule(PRIOR, np.array([[1.0, 1.0], [0.0, 0.0]]))
    assert p_report == pytest.approx([1.0, 0.0])
    assert posterior[1] == pytest.approx(PRIOR)
    assert posterior[0] == pytest.approx(PRIOR)


def test_integer_tables_are_valued_as_real_numbers():
    """Tables given as integers give floats: EU and EU(a | x) are never integer arrays."""
    eu = values.expected_utilities(np.array([[1, 0], [0, 1]]), np.array([[3, 1], [1, 2]]))
    assert eu.dtype == np.float64 and eu.tolist() == [3.0, 2.0]
    by_report = values.report_action_values(np.array([[1, 0], [0, 1]]), np.array([[3, 1], [1, 2]]))
    assert by_report.dtype == np.float64 and by_report.tolist() == [[3.0, 1.0], [1.0, 2.0]]


def test_report_values_eq_3_2_take_the_best_action_per_report():
    _, posterior = values.bayes_rule(PRIOR, np.eye(2))
    assert np.allclose(values.report_action_values(posterior, UTILITY), [[50, 106], [50, -90]])
    assert values.report_values(posterior, UTILITY) == pytest.approx([106, 50])


def test_eu_uninformed_eq_3_4_and_eu_informed_the_first_term_of_eq_3_3():
    assert values.eu_uninformed(PRIOR, UTILITY) == pytest.approx(50.0)
    assert values.eu_informed(PRIOR, np.eye(2), UTILITY) == pytest.approx(89.2)


def test_evsi_is_the_numerator_of_eq_4_2():
    assert values.evsi(PRIOR, LOOSE, UTILITY) == pytest.approx(77.16 - 50.0)
    assert values.evpi(PRIOR, UTILITY) == pytest.approx(39.2)


def test_investment_ratio_eq_4_2_and_over_summed_sensor_costs_eq_4_4():
    assert values.investment_ratio(39.2, 8.0) == pytest.approx(4.9)
    assert values.investment_ratio(39.2, values.combined_cost([8.0, 1.0, 1.0])) == pytest.approx(3.92)
    with pytest.raises(ValueError, match="positive"):
        values.investment_ratio(1.0, 0.0)


def test_other_variables_enter_inside_the_max():
    # With a large bonus for the state lottery from elsewhere, the report cannot change the action.
    assert values.evsi(PRIOR, np.eye(2), UTILITY, other=np.array([100.0, 0.0])) == pytest.approx(0.0)
    # A bonus for the family lottery makes it the default; the report's value changes accordingly.
    bonus = np.array([0.0, 10.0])
    informed = 0.7 * (106 + 10) + 0.3 * 50
    assert values.evsi(PRIOR, np.eye(2), UTILITY, other=bonus) == pytest.approx(informed - 57.2)


def test_evsi_batch_pads_models_with_fewer_reports():
    three = np.array([[0.6, 0.1], [0.3, 0.2], [0.1, 0.7]])
    padded = np.zeros((2, 3, 2))
    padded[0, :2] = LOOSE
    padded[1] = three
    batch = values.evsi_batch(PRIOR, padded, UTILITY)
    assert batch == pytest.approx([values.evsi(PRIOR, LOOSE, UTILITY), values.evsi(PRIOR, three, UTILITY)], abs=1e-12)


def test_round_off_is_judged_against_the_utilities_own_scale_however_small():
    """Utilities in units of 1e-15: Mr Loose is still worth 27.16 of them, not round-off."""
    from sensorplan.influence import examples
    from sensorplan.influence.engines import valuation

    problem = examples.godfather_problem()
    tiny = problem.__class__(problem.variables, problem.actions,
                             {v: u * 1e-15 for v, u in problem.utilities.items()}, problem.sensing, problem.delta)
    assert valuation(tiny).evsi.tolist() == pytest.approx([39.2e-15, 27.16e-15], rel=1e-9)
    assert values.is_round_off(1e-28, 1e-15) and not values.is_round_off(1e-20, 1e-15)
