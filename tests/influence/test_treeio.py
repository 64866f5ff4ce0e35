"""Tree exports read back, with networkx, into the same graph."""

import io
import json

import networkx as nx
import pytest

from sensorplan.influence import myopic_tree, treeio
from sensorplan.influence import examples
from sensorplan.influence.examples import figure_tree

TREES = {
    "fig. 2.3": lambda: figure_tree("2.3"),
    "fig. 2.7": lambda: figure_tree("2.7"),
    "myopic": lambda: myopic_tree(examples.godfather_problem()),
}


def _same(a: nx.DiGraph, b: nx.DiGraph) -> None:
    assert sorted(a.nodes) == sorted(b.nodes)
    assert sorted(a.edges) == sorted(b.edges)
    for n in a:
        _attrs_equal(a.nodes[n], b.nodes[n])
    for e in a.edges:
        _attrs_equal(a.edges[e], b.edges[e])
    assert a.graph["root"] == b.graph["root"]


def _attrs_equal(x: dict, y: dict) -> bool:
    assert set(x) == set(y), (x, y)
    for k in x:
        if isinstance(x[k], float):
            assert y[k] == pytest.approx(x[k], rel=1e-15, abs=1e-15), k
        else:
            assert x[k] == y[k], k
    return True


@pytest.mark.parametrize("name", TREES)
def test_node_link_json_reads_back_into_the_same_tree(name):
    tree = TREES[name]()
    data = json.loads(treeio.to_json(tree))
    assert all("kind" in n and "value" in n for n in data["nodes"])
    _same(tree, nx.node_link_graph(data, edges="edges"))


@pytest.mark.parametrize("name", TREES)
def test_graphml_reads_back_into_the_same_tree(name, tmp_path):
    tree = TREES[name]()
    path = tmp_path / "t.graphml"
    path.write_text(treeio.to_graphml(tree))
    _same(tree, treeio.read_graphml(path))
    raw = nx.read_graphml(io.BytesIO(path.read_bytes()), node_type=int)
    assert raw.number_of_nodes() == tree.number_of_nodes()


def _read_as(original, text: str):
    """A DOT attribute read back as text, converted to the original value's type."""
    text = text[1:-1] if text.startswith('"') and text.endswith('"') else text
    text = text.replace('\\"', '"').replace("\\\\", "\\")
    if isinstance(original, bool):
        return {"true": True, "false": False}[text]
    if isinstance(original, (int, float)):
        return type(original)(text)
    return text


@pytest.mark.parametrize("name", TREES)
def test_dot_reads_back_into_the_same_tree(name, tmp_path):
    pytest.importorskip("pydot")
    tree = TREES[name]()
    path = tmp_path / "t.dot"
    path.write_text(treeio.to_dot(tree))
    back = nx.nx_pydot.read_dot(path)
    hints = {"shape", "xlabel", "penwidth", "color"}
    assert sorted(int(n) for n in back.nodes) == sorted(tree.nodes)
    assert sorted((int(u), int(v)) for u, v in back.edges()) == sorted(tree.edges)
    for n, data in tree.nodes(data=True):
        read = {k: v for k, v in back.nodes[str(n)].items() if k not in hints}
        assert set(read) == set(data)
        assert {k: _read_as(data[k], v) for k, v in read.items()} == data
    for u, v, data in tree.edges(data=True):
        read = {k: x for k, x in back.edges[str(u), str(v), 0].items() if k not in hints}
        assert set(read) == set(data)
        assert {k: _read_as(data[k], x) for k, x in read.items()} == data


def test_unknown_format_is_refused():
    with pytest.raises(ValueError, match="unknown tree format"):
        treeio.serialise(figure_tree("2.2"), "yaml")
