"""Beliefs about the world variables between planning cycles (sec. 4.4.1).

A report is evidence: it is kept as a finding, P(x_seen | z), the module model's
table evaluated in the state the request was granted in, and the beliefs are the
posterior given every finding, by the engine the planner was given (Bayes rule,
eq. 2.7, for the paper's structure; the network's posterior otherwise).  A variable
whose prior the task computes from state variables (the position's, from the
uncertainty) is re-derived instead when a module changes those variables: the door
finder's work changes the very state it reports on, so the findings about it are
dropped.
"""

from __future__ import annotations

from collections.abc import Collection, Mapping, Sequence
from dataclasses import dataclass
from enum import StrEnum

from sensorplan.influence.sensing import Finding, SensoryAction


class Update(StrEnum):
    """How a report changed the beliefs (the ``how`` of a ``belief_update`` event)."""

    #: The finding about one variable of the paper's structure: Bayes rule on it (eq. 2.7).
    BAYES = "Bayes rule"
    #: The finding in a network: the posterior given every finding.
    NETWORK = "network posterior"
    #: The module changed the state the variable's prior is computed from; its findings are dropped.
    REDERIVED = "re-derived from the state"


@dataclass(frozen=True)
class TakenIn:
    """The findings after a report, how the report was taken in, and the variables it spoke of."""

    findings: tuple[Finding, ...]
    how: Update
    variables: tuple[str, ...]


def depends_on(prior_names: frozenset[str], changed: Mapping[str, float]) -> bool:
    """Whether a prior that reads ``prior_names`` must be re-derived after ``changed``."""
    return bool(set(changed) & set(prior_names))


def take_in(findings: Sequence[Finding], action: SensoryAction, report: str, stale: Collection[str],
            independent: bool) -> TakenIn:
    """The findings after ``report`` of ``action``, given the variables ``stale`` whose priors are re-derived.

    >>> import numpy as np
    >>> loose = SensoryAction("loose", "mood", ("happy", "angry"), np.array([[0.8, 0.1], [0.2, 0.9]]))
    >>> after = take_in((), loose, "happy", set(), True)
    >>> after.how.value, after.findings[0].likelihood.tolist()
    ('Bayes rule', [0.8, 0.1])
    >>> take_in(after.findings, loose, "angry", {"mood"}, True).findings
    ()
    """
    if set(stale) & set(action.variables):
        kept = tuple(f for f in findings if not set(stale) & set(f.variables))
        return TakenIn(kept, Update.REDERIVED, action.variables)
    return TakenIn((*findings, action.finding(report)), Update.BAYES if independent else Update.NETWORK,
                   action.variables)
