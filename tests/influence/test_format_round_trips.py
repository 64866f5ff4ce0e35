"""Every chance-network format written and read back gives the same tables, to every digit."""

import itertools
import warnings

import numpy as np
import pytest

from sensorplan.descriptions.networks import read_network
from sensorplan.influence.chance import ChanceVariable
from sensorplan.influence.diagram_io import BN_FORMATS, bn_text
from sensorplan.influence.network import ChanceNetwork

#: Random networks, the same ones written in every format.
NETWORKS = 300


def random_network(rng: np.random.Generator) -> ChanceNetwork:
    """A random DAG of 2-6 variables with 2-4 states each, at most 3 parents, tables with awkward decimals."""
    n = int(rng.integers(2, 7))
    variables = []
    for i in range(n):
        card = int(rng.integers(2, 5))
        parents = sorted(rng.choice(i, size=min(i, int(rng.integers(0, 4))), replace=False).tolist()) if i else []
        shape = (card, *(variables[p].card for p in parents))
        table = rng.dirichlet(np.ones(card) * 0.7, size=int(np.prod(shape[1:]))).T.reshape(shape)
        table[0] = 1.0 - table[1:].sum(axis=0)  # columns sum to 1 as floats do, as a file's would
        variables.append(ChanceVariable(f"v{i}", tuple(f"s{i}_{k}" for k in range(card)),
                                        tuple(f"v{p}" for p in parents), table))
    return ChanceNetwork(variables)


@pytest.mark.parametrize("fmt", BN_FORMATS)
def test_random_networks_come_back_from_every_format_with_identical_tables(tmp_path, fmt):
    rng = np.random.default_rng(0)
    ending = {"xmlbif": ".xmlbif", "bif": ".bif", "xdsl": ".xdsl", "net": ".net"}[fmt]
    for k in range(NETWORKS):
        net = random_network(rng)
        path = tmp_path / f"n{k}{ending}"
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            path.write_text(bn_text(net, fmt))
        read = {v.name: v for v in read_network(path.name, tmp_path, False).variables}
        assert set(read) == set(net.variables)
        for name in net.variables:
            mine, theirs = net.variable(name), read[name]
            assert theirs.states == mine.states and theirs.parents == mine.parents
            np.testing.assert_array_equal(theirs.cpt, mine.cpt, err_msg=f"{fmt} network {k}, {name}")


def test_a_third_survives_every_format():
    net = ChanceNetwork([ChanceVariable.root("a", ("x", "y", "z"), np.array([1 / 3, 1 / 3, 1 / 3]))])
    for fmt in BN_FORMATS:
        text = bn_text(net, fmt)
        assert "0.3333333333333333" in text, fmt
