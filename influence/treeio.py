"""Reading and writing decision trees: node-link JSON, GraphML and DOT.

JSON is networkx node-link data (``edges`` key), so ``nx.node_link_graph(data,
edges="edges")`` reads it; GraphML is networkx's writer (typed attributes, read
back with ``nx.read_graphml(path, node_type=int)``); DOT is written here, laid
out left to right as the paper draws its trees (decisions as boxes, chance nodes
as circles, terminals as plain text, optimal branches bold), and keeps every
attribute so that a DOT reader gets the tree back.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import networkx as nx

from .trees import CHANCE, DECISION, TERMINAL

TEXT_FORMATS = ("json", "graphml", "dot")


def to_node_link(tree: nx.DiGraph) -> dict[str, Any]:
    """The tree as node-link data: ``{"directed", "graph", "nodes", "edges", ...}``."""
    return nx.node_link_data(tree, edges="edges")


def _directed(graph: nx.Graph) -> nx.DiGraph:
    """``graph``, checked to be directed as every decision tree is."""
    if not isinstance(graph, nx.DiGraph):
        raise ValueError("a decision tree is a directed graph; this one is undirected")
    return graph


def to_json(tree: nx.DiGraph) -> str:
    """The tree as node-link JSON text (:func:`to_node_link`), NaN refused."""
    return json.dumps(to_node_link(tree), indent=2, allow_nan=False)


def to_graphml(tree: nx.DiGraph) -> str:
    """The tree as GraphML text, every node and edge attribute kept."""
    return "\n".join(nx.generate_graphml(tree)) + "\n"


def read_graphml(path: str | Path) -> nx.DiGraph:
    """A tree written by :func:`to_graphml`, with integer node ids."""
    tree = _directed(nx.read_graphml(path, node_type=int))
    tree.graph["root"] = int(tree.graph["root"])
    return tree


_SHAPES = {DECISION: "box", CHANCE: "circle", TERMINAL: "plaintext"}


def _dot_value(value: object) -> str:
    if isinstance(value, bool):
        text = "true" if value else "false"
    elif isinstance(value, float):
        text = repr(value)
    else:
        text = str(value)
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n") + '"'


def _dot_attributes(attributes: dict[str, object]) -> str:
    return ", ".join(f"{k}={_dot_value(v)}" for k, v in attributes.items())


def to_dot(tree: nx.DiGraph) -> str:
    """The tree in Graphviz DOT; every node and edge attribute is kept.

    Display hints (``shape``, ``xlabel`` with the value or probability, ``penwidth``)
    are added beside the tree's own attributes.
    """
    lines = [f"digraph {_dot_value(tree.graph.get('name') or 'decision tree')} {{"]
    graph_attributes = {k: v for k, v in tree.graph.items() if k != "name"}
    lines.append(f"  graph [rankdir=\"LR\", {_dot_attributes(graph_attributes)}];")
    lines.append('  node [fontname="Helvetica"];')
    lines.append('  edge [fontname="Helvetica", fontsize="10"];')
    for node, data in tree.nodes(data=True):
        hints: dict[str, object] = {"shape": _SHAPES.get(str(data.get("kind")), "ellipse")}
        if "value" in data:
            hints["xlabel"] = f"{data['value']:.6g}"
        lines.append(f"  {node} [{_dot_attributes({**data, **hints})}];")
    for u, v, data in tree.edges(data=True):
        hints = {}
        if "probability" in data:
            hints["xlabel"] = f"p={data['probability']:.4g}"
        if data.get("optimal"):
            hints["penwidth"] = "2.5"
        elif data.get("optimal") is False:
            hints["color"] = "gray55"
        lines.append(f"  {u} -> {v} [{_dot_attributes({**data, **hints})}];")
    lines.append("}")
    return "\n".join(lines) + "\n"


def serialise(tree: nx.DiGraph, fmt: str) -> str:
    """The tree as text in one of :data:`TEXT_FORMATS`."""
    writers = {"json": to_json, "graphml": to_graphml, "dot": to_dot}
    if fmt not in writers:
        raise ValueError(f"unknown tree format {fmt!r}; expected one of {TEXT_FORMATS}")
    return writers[fmt](tree)
