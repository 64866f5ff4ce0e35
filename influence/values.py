"""The value functions of chapters 2-4 as pure functions on numpy arrays.

Conventions, as in the paper: z ranges over q world states, x over n reports,
a over p actuator actions.  ``prior[l] = P(z_l)``; ``likelihood[j, l] = P(x_j | z_l)``
(a module model, the rows of tables 2.1, B.1, C.1, D.1); ``utility[k, l] = U(a_k, z_l)``.

Every function here is a direct transcription of one equation and is cheap enough
for the planner's hot loop; :func:`evsi_batch` evaluates many reports at once.

Example, Mr Loose of sec. 2.6 (table 2.1) on the Godfather's mood:

>>> import numpy as np
>>> prior = np.array([0.7, 0.3])                       # good, bad
>>> loose = np.array([[0.8, 0.1], [0.2, 0.9]])          # happy, angry
>>> utility = np.array([[50.0, 50.0], [106.0, -90.0]])  # state lottery, family lottery
>>> round(eu_uninformed(prior, utility), 6)
50.0
>>> round(evsi(prior, loose, utility), 6)
27.16
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .choices import SEMANTICS, CostRule  # noqa: F401  (the choices the value functions take)
from .limits import PROBABILITY_TOLERANCE  # noqa: F401 - the one tolerance, named where tables are checked

#: An EVSI within this fraction of the utilities' largest magnitude is round-off, and is 0.
EVSI_TOLERANCE = 1e-12


def expected_utilities(probabilities: np.ndarray, utility: np.ndarray) -> np.ndarray:
    """EU(a_i) = sum_j P(z_j | a_i) U(a_i, z_j) for every action (eq. 2.3).

    ``probabilities`` is P(z) of shape (q,) when the outcome does not depend on the
    action, or P(z | a) of shape (p, q).
    """
    probabilities = np.asarray(probabilities, dtype=float)
    utility = np.asarray(utility, dtype=float)
    if probabilities.ndim == 1:
        return utility @ probabilities
    return np.einsum("kl,kl->k", probabilities, utility)


def bayes_decision(expected: np.ndarray) -> tuple[int, float]:
    """Bayes decision rule: the index of the best action and its value (eq. 2.4-2.5).

    Ties go to the first action, so that the choice is reproducible.
    """
    expected = np.asarray(expected, dtype=float)
    best = int(np.argmax(expected))
    return best, float(expected[best])


def bayes_rule(prior: np.ndarray, likelihood: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """P(x_j) by marginalisation and P(z_l | x_j) by Bayes rule (eq. 2.7).

    Returns ``(p_report, posterior)`` with ``posterior[j, l] = P(z_l | x_j)``.  A
    report of probability zero gets the prior as its posterior; it carries no
    weight in any expectation.
    """
    prior = np.asarray(prior, dtype=float)
    joint = np.asarray(likelihood, dtype=float) * prior
    p_report = joint.sum(axis=1)
    safe = np.where(p_report > 0, p_report, 1.0)
    posterior = np.where(p_report[:, None] > 0, joint / safe[:, None], prior)
    return p_report, posterior


def report_action_values(posterior: np.ndarray, utility: np.ndarray) -> np.ndarray:
    """EU(a_k | x_j) = sum_l P(z_l | x_j) U(a_k, z_l), shape (n, p) (eq. 3.1)."""
    return np.asarray(posterior, dtype=float) @ np.asarray(utility, dtype=float).T


def report_values(posterior: np.ndarray, utility: np.ndarray) -> np.ndarray:
    """EU(x_j) = max_a EU(a_k | x_j) for every report (eq. 3.2)."""
    return report_action_values(posterior, utility).max(axis=1)


def eu_informed(prior: np.ndarray, likelihood: np.ndarray, utility: np.ndarray) -> float:
    """sum_j P(x_j) EU(x_j): the value of acting after the report, before costs.

    The first term of eq. 3.3 and of the numerators of eq. 4.1, 4.2 and 4.4.
    """
    p_report, posterior = bayes_rule(prior, likelihood)
    return float(p_report @ report_values(posterior, utility))


def eu_uninformed(prior: np.ndarray, utility: np.ndarray) -> float:
    """EU(A_0) = max_a sum_l P(z_l) U(a_k, z_l): acting now, without sensing (eq. 3.4)."""
    return bayes_decision(expected_utilities(prior, utility))[1]


def evsi(
    prior: np.ndarray,
    likelihood: np.ndarray,
    utility: np.ndarray,
    other: np.ndarray | None = None,
) -> float:
    """The expected value of sample information: the numerator of eq. 4.2.

    ``other[k]``, when given, is the expected utility action a_k earns from world
    state variables the report says nothing about; it is added inside every max
    (the exact, ``joint`` evaluation of an additive utility).  Always >= 0.
    """
    return float(evsi_batch(prior, np.asarray(likelihood)[None], utility, other)[0])


def evpi(prior: np.ndarray, utility: np.ndarray) -> float:
    """The expected value of perfect information on z: sum_l P(z_l) max_a U - EU(A_0)."""
    prior = np.asarray(prior, dtype=float)
    utility = np.asarray(utility, dtype=float)
    return float(prior @ utility.max(axis=0) - eu_uninformed(prior, utility))


def combined_cost(costs: Sequence[float], rule: CostRule = CostRule.SUM) -> float:
    """C(A_i) from the costs of its sensors, by ``rule`` (eq. 4.4 or sec. 4.4.5).

    >>> combined_cost([8.0, 1.0, 1.0]), combined_cost([8.0, 1.0, 1.0], CostRule.MAX)
    (10.0, 8.0)
    """
    return float(sum(costs)) if rule is CostRule.SUM else float(max(costs, default=0.0))


def investment_ratio(evsi_value, cost):
    """EU(A_i) = EVSI / C(A_i), expected utility gained per unit of cost (eq. 4.2, 4.4).

    The one ratio of the project: the planner, ``voi`` and ``sweep`` all compare it
    with EU(A_0) = Delta (eq. 4.3).  Scalars give a float, arrays an array.  Costs
    must be > 0.

    >>> investment_ratio(39.2, 8.0)
    4.9
    """
    costs = np.asarray(cost, dtype=float)
    if not np.all(costs > 0):
        raise ValueError(f"a sensory action's cost must be positive, got {cost}")
    with np.errstate(over="ignore"):  # an overflow is inf, refused by the callers that need a number
        ratio = np.asarray(evsi_value, dtype=float) / costs
    return float(ratio) if ratio.ndim == 0 else ratio


def is_round_off(gain, scale: float):
    """Whether ``gain`` is round-off of utilities of magnitude ``scale``: within EVSI_TOLERANCE of it.

    >>> bool(is_round_off(3.5e-15, 100.0)), bool(is_round_off(1e-6, 100.0))
    (True, False)
    """
    return np.abs(gain) <= EVSI_TOLERANCE * max(scale, 1e-300)


def evsi_batch(
    prior: np.ndarray,
    likelihoods: np.ndarray,
    utility: np.ndarray,
    other: np.ndarray | None = None,
) -> np.ndarray:
    """EVSI of m reports about one variable at once, shape (m,).

    ``likelihoods`` has shape (m, n, q); models with fewer reports are padded with
    rows of zeros (a report that never occurs adds nothing).  Uses
    sum_j P(x_j) max_a sum_l P(z_l | x_j) U = sum_j max_a sum_l P(x_j, z_l) U, so no
    division is needed.
    """
    prior = np.asarray(prior, dtype=float)
    likelihoods = np.asarray(likelihoods, dtype=float)
    utility = np.asarray(utility, dtype=float)
    joint = likelihoods * prior  # (m, n, q): P(x_j, z_l)
    informed = joint @ utility.T  # (m, n, p)
    base = utility @ prior  # (p,)
    if other is not None:
        other = np.asarray(other, dtype=float)
        informed = informed + joint.sum(axis=2)[:, :, None] * other
        base = base + other
    best = base.max()
    gain = informed.max(axis=2).sum(axis=1) - best
    # A worthless report leaves round-off of the order of the utilities' scale times
    # the machine epsilon, of either sign; below EVSI_TOLERANCE of that scale it is 0.
    scale = float(np.max(np.abs(utility), initial=0.0)) + (float(np.max(np.abs(other))) if other is not None else 0.0)
    return np.where(is_round_off(gain, scale), 0.0, gain)


def normalised(table: np.ndarray) -> np.ndarray:
    """``table`` (axis 0 the distribution) clipped to [0, 1] and each column divided by its sum: the one
    renormalisation of a table whose columns sum to 1 within :data:`PROBABILITY_TOLERANCE` (the caller has
    checked that they do).  A table already exact is returned as it is.

    >>> normalised(np.array([0.3333333, 0.3333333, 0.3333333])).sum()
    np.float64(1.0)
    """
    clipped = np.clip(table, 0.0, 1.0)
    sums = clipped.sum(axis=0)
    return table if np.array_equal(clipped, table) and np.all(sums == 1.0) else clipped / sums
