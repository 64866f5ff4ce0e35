"""The dense joint belief of a sensing problem: one numpy array over every variable's states.

The ``fast`` engine's representation of a network (:mod:`sensorplan.influence.fast_engine`):
P(Z | e) as one array, axes in the problem's variable order, and every table (a
prior, a likelihood, a utility) broadcast onto those axes.  The value of a report
is then one matrix product:

    EVSI_i = sum_x max_a sum_Z P(Z, x | e) U(a, Z) - max_a sum_Z P(Z | e) U(a, Z)

Example, a clock that tells the time, which tells about the door:

>>> import numpy as np
>>> from sensorplan.influence.sensing import ChanceVariable, SensingProblem
>>> time = ChanceVariable.root("time", ("night", "day"), np.array([0.35, 0.65]))
>>> door = ChanceVariable("door", ("open", "closed"), ("time",), np.array([[0.2, 0.75], [0.8, 0.25]]))
>>> problem = SensingProblem((time, door), ("go", "abort"), {"door": np.array([[15.0, -30.0], [-15.0, 15.0]])})
>>> posterior(problem).sum(axis=0).round(4).tolist()
[0.5575, 0.4425]
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from . import chance
from .limits import MAX_TABLE_ENTRIES, check_size
from .sensing import SensingProblem

#: Variables one dense belief holds at most (a numpy array has at most 64 axes).
MAX_VARIABLES = 48


def axes(problem: SensingProblem) -> dict[str, int]:
    """Each variable's axis in the dense belief."""
    return {v.name: i for i, v in enumerate(problem.variables)}


def check_dense(problem: SensingProblem, what: str = "the joint belief over the world variables") -> int:
    """Refuse a dense belief of more than the table limit (or more axes than numpy has); else its entries."""
    entries = problem.joint_entries
    if len(problem.variables) > MAX_VARIABLES or entries > MAX_TABLE_ENTRIES:
        names = [v.name for v in problem.variables]
        check_size(what, names, len(names), MAX_VARIABLES, "variables")
        check_size(what, names, entries)
    return entries


def spread(problem: SensingProblem, table: np.ndarray, variables: Sequence[str]) -> np.ndarray:
    """A table over ``variables`` (after any leading axes) broadcast to the problem's variable axes."""
    where = axes(problem)
    lead = table.ndim - len(variables)
    order = sorted(range(len(variables)), key=lambda i: where[variables[i]])
    moved = np.transpose(table, [*range(lead), *(lead + i for i in order)])
    shape = list(moved.shape[:lead]) + [1] * len(where)
    for i in order:
        shape[lead + where[variables[i]]] = table.shape[lead + i]
    return moved.reshape(shape)


def network_product(problem: SensingProblem, order: Sequence[int] | None = None) -> np.ndarray:
    """P(Z): the product of the network's tables, axes in variable order or in ``order`` (positions in
    it); it sums to 1.

    A joint of at most :data:`SMALL_JOINT` entries is each table's entries gathered onto it and multiplied
    (:func:`_gathering`, planned once per structure); a larger one is one ``numpy.einsum`` contraction.
    """
    entries = check_dense(problem)
    variables = problem.variables
    if variables and entries <= SMALL_JOINT:
        index, shape = _gathering(chance.structure(variables), None if order is None else tuple(order))
        tables = np.concatenate([v.cpt.reshape(-1) for v in variables])
        return np.multiply.reduce(tables[index], axis=0).reshape(shape)
    where = axes(problem)
    operands: list[Any] = []
    for v in variables:
        operands += [v.cpt, [where[v.name], *(where[q] for q in v.parents)]]
    return np.einsum(*operands, list(range(len(where))) if order is None else list(order))


@functools.lru_cache(maxsize=64)
def _gathering(structure: chance.Structure, order: tuple[int, ...] | None) -> tuple[np.ndarray, tuple[int, ...]]:
    """Where each entry of a small joint reads each table: row k holds, for every entry of the joint
    (flattened, axes in ``order`` or the variables' order), the position of variable k's table entry in
    all the tables flattened one after another; and the joint's shape.  Read only: shared by every
    network of this structure."""
    number = {name: i for i, (name, _, _) in enumerate(structure)}
    cards = [card for _, card, _ in structure]
    axis_of = list(range(len(structure))) if order is None else list(order)
    shape = tuple(cards[a] for a in axis_of)
    grid = np.indices(shape).reshape(len(shape), -1)
    state = {a: grid[k] for k, a in enumerate(axis_of)}
    rows, offset = [], 0
    for name, card, parents in structure:
        family = [number[name], *(number[p] for p in parents)]
        dims = [cards[a] for a in family]
        rows.append(offset + np.ravel_multi_index([state[a] for a in family], dims))
        offset += math.prod(dims)
    index = np.array(rows)
    index.setflags(write=False)
    return index, shape


#: Joints of at most this many entries have their axis tables read in one matrix product
#: (:func:`axis_marginals`); beyond, the indicator matrix would outgrow the joint.
SMALL_JOINT = 4096


def axis_marginals(joint: np.ndarray) -> list[np.ndarray]:
    """The table of each axis but the last with the last: ``out[k][i, j]`` is the sum of the entries of
    ``joint`` with axis k at i and the last axis at j.

    A small joint is read in one product with the indicator matrix of its leading axes (one row per
    axis and state); a larger one is summed off one leading axis at a time, each axis's table read off
    on the way, so that the work is about twice the joint's size whatever the number of axes.

    >>> import numpy as np
    >>> joint = np.arange(24.0).reshape(2, 3, 4)
    >>> [t.tolist() for t in axis_marginals(joint)]
    [[[12.0, 15.0, 18.0, 21.0], [48.0, 51.0, 54.0, 57.0]], [[12.0, 14.0, 16.0, 18.0], [20.0, 22.0, 24.0, 26.0], [28.0, 30.0, 32.0, 34.0]]]
    """
    last = joint.shape[-1]
    lead = joint.shape[:-1]
    if joint.size <= SMALL_JOINT:
        stacked = axis_stack(joint)
        return [stacked[part] for part in _indicators(lead)[1]]
    rest = np.ascontiguousarray(joint).reshape(-1)
    out = []
    for n in lead:
        out.append(np.add.reduce(rest.reshape(n, -1, last), axis=1))
        rest = np.add.reduce(rest.reshape(n, -1), axis=0)
    return out


def axis_stack(joint: np.ndarray) -> np.ndarray:
    """The tables of :func:`axis_marginals` one above another, shape (sum of the leading axes, last).

    >>> import numpy as np
    >>> axis_stack(np.arange(6.0).reshape(1, 2, 3)).tolist()
    [[3.0, 5.0, 7.0], [0.0, 1.0, 2.0], [3.0, 4.0, 5.0]]
    """
    if joint.size <= SMALL_JOINT:
        return _indicators(joint.shape[:-1])[0] @ joint.reshape(-1, joint.shape[-1])
    return np.concatenate(axis_marginals(joint))


def pair_stack(joint: np.ndarray) -> np.ndarray:
    """Every axis's table with the last, one above another: :func:`axis_stack`, then the last axis's own,
    diagonal (``out[-n:]`` is ``diag(p)``, p the last axis's marginal, n its length).

    A small joint is read in one product and one mask (:func:`_pair_indicators`).

    >>> import numpy as np
    >>> pair_stack(np.arange(6.0).reshape(2, 3)).tolist()
    [[0.0, 1.0, 2.0], [3.0, 4.0, 5.0], [3.0, 0.0, 0.0], [0.0, 5.0, 0.0], [0.0, 0.0, 7.0]]
    """
    last = joint.shape[-1]
    if joint.ndim == 1:
        return np.diag(joint)
    if joint.size <= SMALL_JOINT:
        indicators, mask = _pair_indicators(joint.shape)
        return (indicators @ joint.reshape(-1, last)) * mask
    marginal = np.add.reduce(joint.reshape(-1, last), axis=0)
    return np.concatenate(axis_marginals(joint) + [np.diag(marginal)])


@functools.lru_cache(maxsize=128)
def _pair_indicators(shape: tuple[int, ...]) -> tuple[np.ndarray, np.ndarray]:
    """:func:`_indicators` of the leading axes with a row of ones for each of the last axis's states, and
    the mask that keeps every leading axis's rows and the diagonal of the last's (read only)."""
    last = shape[-1]
    lead, _ = _indicators(shape[:-1])
    indicators = np.concatenate([lead, np.ones((last, lead.shape[1]))])
    mask = np.concatenate([np.ones((lead.shape[0], last)), np.eye(last)])
    for a in (indicators, mask):
        a.setflags(write=False)
    return indicators, mask


@functools.lru_cache(maxsize=128)
def _indicators(shape: tuple[int, ...]) -> tuple[np.ndarray, tuple[slice, ...]]:
    """The (sum(shape), prod(shape)) matrix whose row for axis k at state i is 1 where the flattened
    array's index has axis k at i (read only: it is shared by every joint of this shape), and each axis's
    rows in it."""
    index = np.indices(shape).reshape(len(shape), -1)
    out = np.concatenate([index[k][None, :] == np.arange(n)[:, None] for k, n in enumerate(shape)]).astype(float)
    out.setflags(write=False)
    ends = [int(e) for e in np.cumsum(shape)]
    return out, tuple(slice(end - n, end) for n, end in zip(shape, ends))


def posterior(problem: SensingProblem) -> np.ndarray:
    """P(Z | e): the joint belief over the variables given the findings, axes in variable order.

    The network's product (:func:`network_product`) times each finding in turn,
    renormalised after each, so that hundreds of reports never underflow to 0.
    Findings impossible together are a ``ValueError``.
    """
    joint = network_product(problem)
    for f in problem.findings:
        joint = joint * spread(problem, f.likelihood, f.variables)
        total = float(joint.sum())
        if not total > 0:
            raise ValueError("the reports taken in are impossible together under the task's network")
        joint = joint / total
    return joint / float(joint.sum())


def utility_table(problem: SensingProblem, variables: Sequence[str] | None = None) -> np.ndarray:
    """U(a, Z) = sum_v U_v(a, z_v) over ``variables`` (default all), shape (p, *cards)."""
    where = axes(problem)
    cards = [len(v.states) for v in problem.variables]
    check_size("the utility over the world variables", ["actuator actions", *where],
               len(problem.actions) * math.prod(cards))
    total = np.zeros((len(problem.actions), *cards))
    for name in (where if variables is None else variables):
        shape = [len(problem.actions)] + [1] * len(cards)
        shape[1 + where[name]] = cards[where[name]]
        total = total + problem.utilities[name].reshape(shape)
    return total


def marginal(problem: SensingProblem, joint: np.ndarray, names: Sequence[str]) -> np.ndarray:
    """The distribution over ``names`` (axes in that order) from a dense one over every variable."""
    order = [v.name for v in problem.variables]
    keep = [order.index(n) for n in names]
    summed = joint.sum(axis=tuple(i for i in range(joint.ndim) if i not in keep))
    return np.transpose(summed, np.argsort(np.argsort(keep))) if names else summed
