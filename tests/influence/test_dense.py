"""The dense joint: the network's product, gathered for a small joint and contracted for a large one, equal
to the tables multiplied entry by entry; and its tables, every axis with the last, read in one product for
a small joint and summed off axis by axis for a large one, equal to summing out the other axes by brute
force."""

import itertools

import numpy as np
from hypothesis import given, settings, strategies as st

from sensorplan.influence import dense
from sensorplan.influence.chance import ChanceVariable
from sensorplan.influence.sensing import SensingProblem
from support.random_networks import random_variables


@given(st.lists(st.integers(1, 5), min_size=2, max_size=7), st.integers(0, 2**32 - 1))
@settings(max_examples=80, deadline=None)
def test_each_axis_table_is_the_joint_summed_over_every_other_leading_axis(shape, seed):
    joint = np.random.default_rng(seed).random(shape)
    tables = dense.axis_marginals(joint)
    assert len(tables) == len(shape) - 1
    for k, table in enumerate(tables):
        others = tuple(i for i in range(len(shape) - 1) if i != k)
        assert table.shape == (shape[k], shape[-1])
        np.testing.assert_allclose(table, joint.sum(axis=others), rtol=1e-12, atol=1e-12)


def test_a_joint_beyond_the_small_limit_is_summed_off_axis_by_axis_to_the_same_tables():
    rng = np.random.default_rng(3)
    small = rng.random((4, 4, 4, 4, 4, 4))                       # 4096 entries: one product
    large = rng.random((4, 4, 4, 4, 4, 4, 2))                    # 8192: axis by axis
    assert small.size <= dense.SMALL_JOINT < large.size
    for joint in (small, large):
        for k, table in enumerate(dense.axis_marginals(joint)):
            others = tuple(i for i in range(joint.ndim - 1) if i != k)
            np.testing.assert_allclose(table, joint.sum(axis=others), rtol=1e-12)


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 10**6), st.booleans())
def test_a_small_joint_gathered_is_the_product_of_its_tables_in_any_axis_order(seed, permuted):
    variables = random_variables(seed)
    problem = SensingProblem(tuple(variables), ("a",), {})
    rng = np.random.default_rng(seed)
    order = [int(k) for k in rng.permutation(len(variables))] if permuted else None
    joint = dense.network_product(problem, order)
    assert problem.joint_entries <= dense.SMALL_JOINT
    index = {v.name: k for k, v in enumerate(variables)}
    axis_of = order or list(range(len(variables)))
    for entry in itertools.product(*(range(n) for n in joint.shape)):
        state = {axis_of[k]: s for k, s in enumerate(entry)}
        expected = np.prod([v.cpt[(state[index[v.name]], *(state[index[q]] for q in v.parents))]
                            for v in variables])
        assert abs(joint[entry] - expected) <= 1e-15 * expected


def test_a_joint_beyond_the_small_limit_is_contracted_to_the_same_product_as_a_small_one():
    rng = np.random.default_rng(3)
    tables = [rng.gamma(1.0, size=(5,)), rng.gamma(1.0, size=(5, 5)), rng.gamma(1.0, size=(4, 5, 5))]
    parents = [(), ("v0",), ("v0", "v1")]
    cards = [5, 5, 4]

    def network(extra: int) -> SensingProblem:
        variables = [ChanceVariable(f"v{k}", tuple(f"s{j}" for j in range(cards[k])), parents[k],
                                    t / t.sum(axis=0, keepdims=True)) for k, t in enumerate(tables)]
        variables += [ChanceVariable.root(f"w{k}", tuple(f"s{j}" for j in range(8)), np.full(8, 1 / 8))
                      for k in range(extra)]
        return SensingProblem(tuple(variables), ("a",), {})

    small, large = network(0), network(2)
    assert small.joint_entries <= dense.SMALL_JOINT < large.joint_entries
    np.testing.assert_allclose(dense.network_product(large)[..., 0, 0] * 64, dense.network_product(small),
                               rtol=1e-13)


@given(st.lists(st.integers(1, 5), min_size=1, max_size=6), st.integers(0, 2**32 - 1))
@settings(max_examples=80, deadline=None)
def test_each_axis_pairs_with_the_last_and_the_last_with_itself_on_the_diagonal(shape, seed):
    joint = np.random.default_rng(seed).random(shape)
    stacked = dense.pair_stack(joint)
    last = shape[-1]
    expected = [joint.sum(axis=tuple(i for i in range(len(shape) - 1) if i != k)) for k in range(len(shape) - 1)]
    expected.append(np.diag(joint.reshape(-1, last).sum(axis=0)))
    np.testing.assert_allclose(stacked, np.concatenate(expected), rtol=1e-12, atol=1e-12)


def test_the_pairs_of_a_joint_beyond_the_small_limit_are_the_same_as_of_a_small_one():
    large = np.random.default_rng(4).random((4, 4, 4, 4, 4, 4, 2))
    assert large.size > dense.SMALL_JOINT
    small = large[:, :, :, :, :, :1, :]
    for joint in (small, large):
        stacked = dense.pair_stack(joint)
        np.testing.assert_allclose(stacked[:4], joint.sum(axis=(1, 2, 3, 4, 5)), rtol=1e-12)
        np.testing.assert_allclose(stacked[-2:], np.diag(joint.sum(axis=(0, 1, 2, 3, 4, 5))), rtol=1e-12)


def test_the_pairs_of_a_network_of_one_variable_are_its_prior_on_the_diagonal():
    rain = ChanceVariable.root("rain", ("yes", "no"), np.array([0.2, 0.8]))
    joint = dense.network_product(SensingProblem((rain,), ("a",), {}), [0])
    assert dense.pair_stack(joint).tolist() == [[0.2, 0.0], [0.0, 0.8]]


def test_the_pairs_of_a_network_beyond_the_small_limit_are_summed_as_a_small_ones_are():
    wide = tuple(ChanceVariable.root(f"w{k}", tuple(f"s{j}" for j in range(8)), np.arange(1.0, 9.0) / 36)
                 for k in range(5))
    problem = SensingProblem(wide, ("a",), {})
    assert problem.joint_entries > dense.SMALL_JOINT
    pairs = dense.pair_stack(dense.network_product(problem, [4, 3, 2, 1, 0]))
    prior = np.arange(1.0, 9.0) / 36
    np.testing.assert_allclose(pairs[:8], np.outer(prior, prior), rtol=1e-13)
    np.testing.assert_allclose(pairs[-8:], np.diag(prior), rtol=1e-13)
