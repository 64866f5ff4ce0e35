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


def test_dot_draws_each_kind_in_its_shape_with_values_probabilities_and_the_chosen_branches(tmp_path):
    """Fig. 2.2 in DOT: a box for the decision, circles for the lotteries, plain leaves; values and
    probabilities as outside labels; the chosen branch (a2, EU 206) bold, the other grey."""
    pydot = pytest.importorskip("pydot")
    tree = figure_tree("2.2")
    text = treeio.to_dot(tree)
    assert text.endswith("}\n") and text.count("\n}\n") == 1
    (graph,) = pydot.graph_from_dot_data(text)
    assert graph.get_name().strip('"') == tree.graph["name"]
    assert graph.get_graph_defaults()[0]["rankdir"].strip('"') == "LR"
    assert graph.get_node_defaults()[0]["fontname"].strip('"') == "Helvetica"
    assert {k: v.strip('"') for k, v in graph.get_edge_defaults()[0].items()} == {"fontname": "Helvetica",
                                                                                  "fontsize": "10"}
    shapes = {"decision": "box", "chance": "circle", "terminal": "plaintext"}
    for node, data in tree.nodes(data=True):
        (drawn,) = graph.get_node(str(node))
        attrs = {k: v.strip('"') for k, v in drawn.get_attributes().items()}
        assert attrs["shape"] == shapes[data["kind"]]
        assert attrs["xlabel"] == f"{data['value']:.6g}"
    chosen = 0
    for u, v, data in tree.edges(data=True):
        (drawn,) = graph.get_edge(str(u), str(v))
        attrs = {k: x.strip('"') for k, x in drawn.get_attributes().items()}
        if "probability" in data:
            assert attrs["xlabel"] == f"p={data['probability']:.4g}"
        else:
            assert "xlabel" not in attrs
        if data.get("optimal"):
            chosen += 1
            assert attrs["penwidth"] == "2.5" and "color" not in attrs
        elif data.get("optimal") is False:
            assert attrs["color"] == "gray55" and "penwidth" not in attrs
        else:
            assert "color" not in attrs and "penwidth" not in attrs
    assert chosen == 1
    unnamed = figure_tree("2.2")
    unnamed.graph["name"] = ""
    assert treeio.to_dot(unnamed).startswith('digraph "decision tree" {')
    quoted = figure_tree("2.2")
    quoted.graph["name"] = 'say "hi"\\\nthere'
    assert treeio.to_dot(quoted).startswith('digraph "say \\"hi\\"\\\\\\nthere" {')


def test_a_tree_with_nan_is_refused_as_json_and_an_undirected_graphml_file_is_not_a_tree(tmp_path):
    tree = figure_tree("2.2")
    assert treeio.to_json(tree).startswith('{\n  "directed": true,')  # indented for a reader
    tree.nodes[tree.graph["root"]]["value"] = float("nan")
    with pytest.raises(ValueError, match="not JSON compliant"):
        treeio.to_json(tree)
    path = tmp_path / "flat.graphml"
    undirected = nx.Graph(root=0)
    undirected.add_edge(0, 1)
    nx.write_graphml(undirected, path)
    with pytest.raises(ValueError) as refused:
        treeio.read_graphml(path)
    assert str(refused.value) == "a decision tree is a directed graph; this one is undirected"
    text = treeio.to_graphml(figure_tree("2.2"))
    assert text.startswith("<graphml ") and text.endswith("\n  </graph>\n</graphml>\n")
