"""Hypothesis strategies for the myopic sensing problem of sec. 3.3."""

from __future__ import annotations

import numpy as np
from hypothesis import strategies as st

from sensorplan.influence import ChanceVariable, SensingProblem, SensoryAction

_weights = st.one_of(st.just(0.0), st.floats(0.01, 1.0))
utilities_values = st.floats(-100.0, 100.0, allow_nan=False).map(lambda x: round(x, 3))


@st.composite
def distributions(draw, size: int) -> np.ndarray:
    w = np.array(draw(st.lists(_weights, min_size=size, max_size=size)))
    if w.sum() == 0:
        w[draw(st.integers(0, size - 1))] = 1.0
    return w / w.sum()


@st.composite
def likelihoods(draw, reports: int, states: int) -> np.ndarray:
    """P(x | z): one distribution over the reports per state (a column each)."""
    return np.column_stack([draw(distributions(reports)) for _ in range(states)])


@st.composite
def sensing_problems(draw, max_variables: int = 3, max_sensing: int = 3) -> SensingProblem:
    n_vars = draw(st.integers(1, max_variables))
    n_actions = draw(st.integers(2, 4))
    variables = []
    utilities = {}
    for v in range(n_vars):
        q = draw(st.integers(2, 4))
        variables.append(ChanceVariable.root(f"v{v}", tuple(f"z{v}_{i}" for i in range(q)), draw(distributions(q))))
        table = draw(st.lists(utilities_values, min_size=n_actions * q, max_size=n_actions * q))
        utilities[f"v{v}"] = np.array(table).reshape(n_actions, q)
    sensing = []
    for s in range(draw(st.integers(1, max_sensing))):
        var = variables[draw(st.integers(0, n_vars - 1))]
        n = draw(st.integers(1, 4))
        cost = draw(st.floats(0.1, 100.0))
        sensing.append(SensoryAction(f"m{s}", var.name, tuple(f"x{s}_{j}" for j in range(n)),
                                     draw(likelihoods(n, len(var.states))), (cost,)))
    return SensingProblem(tuple(variables), tuple(f"a{k}" for k in range(n_actions)), utilities,
                          tuple(sensing), delta=draw(st.floats(0.0, 5.0)))
