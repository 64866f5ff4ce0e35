"""Beliefs about world-state variables between planning cycles (sec. 4.4.1).

A report is evidence: the belief in its variable is updated by Bayes rule with the
module model's P(x | z), evaluated in the state the request was granted in.  A
variable whose prior the task computes from state variables (the position's, from
the uncertainty) is re-derived instead when a module changes those variables: the
door finder's work changes the very state it reports on.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from sensorplan.influence import SensoryAction, values


def bayes_update(prior: np.ndarray, action: SensoryAction, report: str) -> np.ndarray:
    """P(z | x) for the report ``x`` of ``action`` (eq. 2.7)."""
    j = action.reports.index(report)
    p_report, posterior = values.bayes_rule(prior, action.likelihood)
    if p_report[j] <= 0:
        raise ValueError(f"report {report!r} of {action.name} has probability zero under the current belief")
    return posterior[j]


def depends_on(prior_names: frozenset[str], changed: Mapping[str, float]) -> bool:
    """Whether a prior that reads ``prior_names`` must be re-derived after ``changed``."""
    return bool(set(changed) & set(prior_names))
