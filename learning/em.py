"""Expected counts by EM when the truth is hidden (sec. 9.2: learning from the robot's own runs).

A run is its reports (each a report of a model in a bin of the state) and its
outcome: the action taken and the utility it realised, which leaves only the
world states z with U(a, z) equal to it (the robot passed the door: it was open).
A truth the runs carry (a simulation's) is not used: EM learns as a robot would,
without it.  Runs alike in all of that are one
*pattern*, counted once with their number.

Each iteration (Dempster, Laird and Rubin's EM for a latent class model):

- E: each pattern's posterior over the joint z of the task's world variables,
  P(z) O(z) prod_r P_m(x_r | z_m, b_r), as one matrix product of the patterns'
  report counts with the tables' logarithms;
- M: each table from the expected counts, n / N (a cell without any keeps its
  table), and P(z) from the mean posterior.

It stops when no table entry moves by more than
:data:`~.learner.EM_TOLERANCE`.  The log-likelihood never falls; a test holds it.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from sensorplan.descriptions.compile import State, TaskCompiler

from .bins import Bins
from .samples import Runs

if TYPE_CHECKING:
    from .learner import ModelShape, _Coded

#: A log-probability for probability 0, finite so that a report type a pattern lacks contributes 0 x it.
LOG_ZERO = -1e4


@dataclass(frozen=True)
class Fit:
    """EM's result: each model's expected counts, the prior over the world variables, and how it went."""

    counts: list[np.ndarray]
    prior: np.ndarray
    iterations: int
    converged: bool
    #: Runs whose outcome matched no world state (their outcome was not used).
    unmatched: int
    #: The log-likelihood of the runs after each iteration.
    log_likelihood: tuple[float, ...]


def world_joint(compiler: TaskCompiler, state: State, who: str) -> tuple[list[str], list[int], np.ndarray, Any]:
    """The world variables, their sizes, P(z) over their joint in ``state`` (axes in that order), and the
    problem; a joint over :data:`~.learner.EM_JOINT_LIMIT` entries is a :class:`~.learner.LearnError` that
    begins with ``who``."""
    from .learner import EM_JOINT_LIMIT, LearnError

    names = [v.name for v in compiler.grouping.variables]
    cards = [len(v.states) for v in compiler.grouping.variables]
    size = math.prod(cards)
    if size > EM_JOINT_LIMIT:
        raise LearnError(f"{who} keeps a belief over the joint of the task's world variables, {size} entries, "
                         f"more than {EM_JOINT_LIMIT}")
    problem = compiler.compile(state, []).problem
    return names, cards, world_prior(problem, names), problem


def world_prior(problem: Any, names: Sequence[str]) -> np.ndarray:
    """P(z) over the joint of the world variables ``names`` (axes in that order), given the problem's
    findings."""
    from sensorplan.influence import dense

    joint = dense.posterior(problem) if problem.findings else dense.network_product(problem)
    axes = [v.name for v in problem.variables]
    summed = joint.sum(axis=tuple(k for k, n in enumerate(axes) if n not in names))
    kept = [n for n in axes if n in names]
    return np.transpose(summed, [kept.index(n) for n in names])


def utilities_over(problem: Any, names: Sequence[str], cards: Sequence[int]) -> np.ndarray:
    """U(a, z) of every action over the joint of the world variables, (actions, joint): each variable's
    utility, and a joint utility's through its deterministic table."""
    out = np.zeros((len(problem.actions), *cards))
    for v in problem.variables:
        table = problem.utilities[v.name]
        if not np.any(table):
            continue
        if v.name in names:
            shape = [1] * (1 + len(names))
            shape[0], shape[1 + names.index(v.name)] = len(problem.actions), len(v.states)
            out = out + table.reshape(shape)
            continue
        over = np.einsum("as,s...->a...", table, v.cpt)  # the parents' combination decides the state
        order = [names.index(p) for p in v.parents]
        shape = [1] * (1 + len(names))
        shape[0] = len(problem.actions)
        for k, axis in enumerate(order):
            shape[1 + axis] = len(problem.variable(v.parents[k]).states)
        moved = np.transpose(over, [0, *(1 + int(i) for i in np.argsort(order))])
        out = out + moved.reshape(shape)
    return out.reshape(len(problem.actions), -1)


def expected_counts(compiler: TaskCompiler, runs: Runs, shapes: Sequence["ModelShape"], coded: Sequence["_Coded"],
                    bins: Sequence[Bins], starts: Sequence[np.ndarray], outcome: bool = True) -> Fit:
    """EM from ``starts`` (each model's table, its cells' shape); see the module's text."""
    from .learner import EM_ITERATIONS, EM_TOLERANCE

    means = {n: float(np.nanmean(np.concatenate([c.state[n] for c in coded])))
             for n in (coded[0].state if coded else {}) if any(np.any(~np.isnan(c.state[n])) for c in coded)}
    names, cards, prior_z, problem = world_joint(compiler, State(means),
                                                 "--method em (learn with the truth instead: mle, bayes)")
    joint = math.prod(cards)
    n_runs = runs.count
    # Each report type k = (model, report, bin cell), and each run's count of each.
    bin_cells = [b.count for b in bins]
    n_bins = math.prod(bin_cells) if bins else 1
    offsets, types = [], 0
    for s in shapes:
        offsets.append(types)
        types += len(s.reports) * n_bins
    run_ids = np.concatenate([c.run for c in coded]) if coded else np.zeros(0, np.int64)
    type_ids = np.concatenate([off + c.report * n_bins + (np.ravel_multi_index(c.bins.T, bin_cells) if bins else 0)
                               for off, c in zip(offsets, coded)]) if coded else np.zeros(0, np.int64)
    # What each run's outcome leaves possible: one of a few masks over the joint (0: anything), by number.
    masks = [np.ones(joint, dtype=bool)]
    leaves = np.zeros(n_runs, dtype=np.int64)
    unmatched = 0
    if outcome:
        utilities = utilities_over(problem, names, cards)
        actions = runs.outcomes.column("actuator_action").to_pylist()
        realised = runs.outcomes.column("utility").to_numpy(zero_copy_only=False)
        known = {a: k for k, a in enumerate(problem.actions)}
        for (action, u), where in _groups(list(zip(actions, realised.tolist()))).items():
            match = (np.abs(utilities[known[action]] - u) <= 1e-9 * max(1.0, abs(u))
                     if action in known and math.isfinite(u) else np.zeros(joint, dtype=bool))
            if not np.any(match):
                unmatched += len(where)
                continue
            leaves[where] = len(masks)
            masks.append(match)
    # Patterns: runs with the same report counts and the same outcome.
    counts = np.zeros((n_runs, types + 1), dtype=np.int32)
    np.add.at(counts, (run_ids, type_ids), 1)
    counts[:, types] = leaves
    unique, multiplicity = np.unique(counts, axis=0, return_counts=True)
    reports_of = unique[:, :types].astype(float)
    possible = np.array(masks)[unique[:, types]]
    weight = multiplicity.astype(float)
    tables = [np.array(t, dtype=float) for t in starts]
    prior = prior_z.reshape(-1).copy()
    history: list[float] = []
    converged = False
    iterations = 0
    for iterations in range(1, EM_ITERATIONS + 1):
        log_l = np.concatenate([_type_logs(s, t, names, cards) for s, t in zip(shapes, tables)]) \
            if types else np.zeros((0, joint))
        with np.errstate(divide="ignore"):
            log_post = np.where(possible, np.log(prior)[None, :], -np.inf) + reports_of @ log_l
        top = np.max(log_post, axis=1, keepdims=True)
        top = np.where(np.isfinite(top), top, 0.0)
        post = np.exp(log_post - top)
        total = post.sum(axis=1, keepdims=True)
        history.append(float(np.sum(weight * (np.log(np.maximum(total[:, 0], 1e-300)) + top[:, 0]))))
        post = post / np.maximum(total, 1e-300)
        expected = (reports_of * weight[:, None]).T @ post  # (types, joint)
        new_counts = [model_counts(s, e, names, cards, bins, n_bins)
                      for s, e in zip(shapes, np.split(expected, offsets[1:]) if types else [])]
        new_tables = []
        for t, n in zip(tables, new_counts):
            total_n = n.sum(axis=0, keepdims=True)
            new_tables.append(np.where(total_n > 0, n / np.maximum(total_n, 1e-300), t))
        new_prior = (weight[:, None] * post).sum(axis=0) / max(weight.sum(), 1e-300)
        moved = max([float(np.max(np.abs(a - b))) for a, b in zip(new_tables, tables)] or [0.0])
        tables, prior, found = new_tables, np.maximum(new_prior, 0.0), new_counts
        if moved <= EM_TOLERANCE:
            converged = True
            break
    return Fit(found if types else [], prior.reshape(cards), iterations, converged, unmatched, tuple(history))


def _groups(keys: Sequence[Any]) -> dict[Any, np.ndarray]:
    """The positions of each distinct key."""
    out: dict[Any, list[int]] = {}
    for k, key in enumerate(keys):
        out.setdefault(key, []).append(k)
    return {key: np.array(v) for key, v in out.items()}


def type_probabilities(shape: "ModelShape", table: np.ndarray, names: Sequence[str], cards: Sequence[int]) -> np.ndarray:
    """P_m(x | z_m, b) of each report type of the model (report, then bin cell: row ``x * cells + b``) over the
    world's joint, flattened."""
    n_x = len(shape.reports)
    local = table.reshape(n_x, *(len(s) for s in shape.states), -1)  # bins flattened last
    out = np.empty((n_x, local.shape[-1], *cards))
    order = [names.index(v) for v in shape.variables]
    for b in range(local.shape[-1]):
        for x in range(n_x):
            values = local[x, ..., b]
            view = [1] * len(names)
            for k, axis in enumerate(order):
                view[axis] = values.shape[k]
            moved = np.transpose(values, np.argsort(order)) if order else values
            out[x, b] = np.broadcast_to(moved.reshape(view), cards)
    return out.reshape(n_x * local.shape[-1], -1)


def _type_logs(shape: "ModelShape", table: np.ndarray, names: Sequence[str], cards: Sequence[int]) -> np.ndarray:
    """log :func:`type_probabilities`, a probability 0 as :data:`LOG_ZERO`."""
    with np.errstate(divide="ignore"):
        logs = np.log(type_probabilities(shape, table, names, cards))
    return np.maximum(logs, LOG_ZERO)


def model_counts(shape: "ModelShape", expected: np.ndarray, names: Sequence[str], cards: Sequence[int],
                  bins: Sequence[Bins], n_bins: int) -> np.ndarray:
    """The model's expected counts n[x, z_m, bins] from each report type's expected count over the joint."""
    n_x = len(shape.reports)
    order = [names.index(v) for v in shape.variables]
    others = tuple(k for k in range(len(names)) if k not in order)
    per = expected.reshape(n_x, n_bins, *cards).sum(axis=tuple(2 + k for k in others))
    # The remaining world axes are in the world's order; the table's are in the model's.
    kept = sorted(order)
    per = np.transpose(per, [0, 1, *(2 + kept.index(a) for a in order)])
    per = np.moveaxis(per, 1, -1)
    return per.reshape(n_x, *(len(s) for s in shape.states), *([b.count for b in bins]))
