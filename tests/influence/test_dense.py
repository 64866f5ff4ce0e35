"""The dense joint's tables: every axis with the last, read in one product for a small joint and summed off
axis by axis for a large one, equal to summing out the other axes by brute force."""

import numpy as np
from hypothesis import given, settings, strategies as st

from sensorplan.influence import dense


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
