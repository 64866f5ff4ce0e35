"""A model's table P(x | z, bins) from counts: pgmpy's estimators, credible intervals, and smoothing.

The counts ``n[x, z_1, ..., z_k, b_1, ..., b_m]`` of each report x in each cell (the
states z of the variables the model testifies about, and a bin of each binned state
variable) are handed to pgmpy as weighted rows, one per cell and report seen:

- ``mle``: :class:`pgmpy.estimators.MaximumLikelihoodEstimator`, n / N;
- ``bayes``: :class:`pgmpy.estimators.BayesianEstimator` with a Dirichlet prior of
  pseudo-counts ``K * p0`` (``p0`` the current table in the cell: equivalent sample
  size K), the posterior mean (n + K p0) / (N + K).

Each entry's 95 % credible interval is the equal-tailed interval of its Beta
marginal, Beta(a_x, a_0 - a_x) with a = n + pseudo-counts; for ``mle``, whose
estimate has no prior, the pseudo-counts are 1 (a uniform prior), so that an
entry's interval is still a statement of how much the data say.  A cell without
data keeps the prior table; a cell whose estimate gives a report probability 0 is
smoothed to (n + 1/2) / (N + |X|/2) (the Jeffreys prior's posterior mean), since a
report of probability 0 would make any later such report impossible evidence.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from enum import StrEnum

import numpy as np


class Method(StrEnum):
    """How a table is learned (``--method``)."""

    MLE = "mle"
    BAYES = "bayes"
    EM = "em"


#: The two-sided level of each entry's credible interval.
LEVEL = 0.95


@dataclass(frozen=True)
class Estimate:
    """A table learned from counts: the estimate, its credible interval, and what was done to it.

    Arrays have the counts' shape, reports first; ``empty`` and ``smoothed`` have
    one entry per cell (the shape without the reports' axis).
    """

    table: np.ndarray
    low: np.ndarray
    high: np.ndarray
    counts: np.ndarray
    empty: np.ndarray
    smoothed: np.ndarray


def _pgmpy_table(counts: np.ndarray, pseudo: np.ndarray | None) -> np.ndarray:
    """P(x | cell) from pgmpy's estimator given the counts as weighted rows (and Dirichlet pseudo-counts)."""
    import pandas as pd

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        from pgmpy.estimators import BayesianEstimator, MaximumLikelihoodEstimator
        from pgmpy.models import DiscreteBayesianNetwork

    cells = counts.shape[1:]
    # Parents named so that pgmpy's sorted order is the counts' axis order.
    parents = [f"p{k:03d}" for k in range(len(cells))] or ["p000"]
    shaped = counts if cells else counts[:, None]
    index = np.nonzero(shaped)
    data = pd.DataFrame({"x": index[0], **{p: index[1 + k] for k, p in enumerate(parents)},
                         "_weight": shaped[index]})
    names = {"x": list(range(shaped.shape[0])), **{p: list(range(n)) for p, n in zip(parents, shaped.shape[1:])}}
    model = DiscreteBayesianNetwork([(p, "x") for p in parents])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        if pseudo is None:
            cpd = MaximumLikelihoodEstimator(model, data, state_names=names).estimate_cpd("x", weighted=True)
        else:
            shaped_pseudo = pseudo if cells else pseudo[:, None]
            cpd = BayesianEstimator(model, data, state_names=names).estimate_cpd(
                "x", prior_type="dirichlet", pseudo_counts=shaped_pseudo.reshape(shaped.shape[0], -1), weighted=True)
    values = np.asarray(cpd.values, dtype=float).reshape(shaped.shape)
    return values.reshape(counts.shape)


def estimate(counts: np.ndarray, prior: np.ndarray, method: Method, strength: float) -> Estimate:
    """The table of ``counts`` (reports first), ``prior`` the current table of the same shape.

    ``bayes`` centres a Dirichlet of equivalent sample size ``strength`` on
    ``prior``; ``mle`` and ``em`` (whose counts are expected counts) use none.

    Examples
    --------
    >>> import numpy as np
    >>> counts = np.array([[8.0, 0.0], [2.0, 0.0]])       # 10 runs in the first cell, none in the second
    >>> prior = np.array([[0.5, 0.3], [0.5, 0.7]])
    >>> e = estimate(counts, prior, Method.MLE, 1.0)
    >>> e.table.round(3).tolist(), e.empty.tolist()
    ([[0.8, 0.3], [0.2, 0.7]], [False, True])
    >>> estimate(counts, prior, Method.BAYES, 10.0).table[:, 0].round(3).tolist()   # (8 + 5) / (10 + 10)
    [0.65, 0.35]
    """
    counts = np.asarray(counts, dtype=float)
    prior = np.asarray(prior, dtype=float)
    bayes = method is Method.BAYES
    pseudo = strength * prior if bayes else None
    total = counts.sum(axis=0)
    empty = total <= 0
    table = _pgmpy_table(counts, pseudo) if np.any(~empty) else prior.copy()
    table = np.where(empty[None], prior, table)
    smoothed = np.any(table <= 0, axis=0) & ~empty  # a cell without data keeps the prior as written
    if np.any(smoothed):
        jeffreys = (counts + 0.5) / (total + 0.5 * counts.shape[0])[None]
        table = np.where(smoothed[None], jeffreys, table)
    alpha = counts + (pseudo if pseudo is not None else 1.0)
    low, high = _intervals(alpha)
    return Estimate(table, low, high, counts, empty, smoothed)


def _intervals(alpha: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Each entry's equal-tailed credible interval under Dirichlet(alpha) over the reports' axis."""
    from scipy.stats import beta

    a = np.maximum(alpha, 1e-12)
    b = np.maximum(a.sum(axis=0)[None] - a, 1e-12)
    tail = (1 - LEVEL) / 2
    return beta.ppf(tail, a, b), beta.ppf(1 - tail, a, b)
