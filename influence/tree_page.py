"""A decision tree as one self-contained, interactive HTML page.

The page holds everything it needs: the drawing library, vis-network (as the
``pyvis`` package ships it, laid out by vis-network's hierarchical layout, left
to right as the paper draws its trees), the tree's numbers as JSON, and a short
script.  A content security policy forbids every fetch, so the page works with no
network.  It opens at a readable scale, its root at the left.  Clicking a node folds its subtree or unfolds it; hovering shows the
branch's P, the leaf's U and the node's EU; the chosen branches are bold, and
each node's numbers are a row of the table below the drawing (``#node-N``), which
a click selects.  Large trees open folded to a few hundred nodes.

>>> from sensorplan.influence import examples, fold_back
>>> t = examples.two_lotteries_tree(); _ = fold_back(t)
>>> html = page(t)
>>> html.startswith("<!DOCTYPE html>"), "EU at the root: 206" in html, "<link" in html, "<script src" in html
(True, True, False, False)
"""

from __future__ import annotations

import html
import json
import re
from importlib import resources
from typing import Any

import networkx as nx

from .limits import MAX_PAGE_NODES, check_size
from .trees import CHANCE, DECISION, TERMINAL

#: Nodes a page shows when it opens; a larger tree opens folded at the deepest level that keeps to it.
OPEN_NODES = 300

_STYLE = """
body { font-family: Helvetica, Arial, sans-serif; margin: 0 1.5em; color: #222; }
header p { margin: 0.3em 0; }
#tree { width: 100%; height: 70vh; border: 1px solid #ccc; }
#numbers table { border-collapse: collapse; font-size: 0.85em; margin: 1em 0 3em; }
#numbers td, #numbers th { border: 1px solid #ddd; padding: 0.2em 0.6em; text-align: left; }
#numbers tr.chosen td { font-weight: bold; }
#numbers tr.selected td { background: #fff3b0; }
#numbers tr:target td { background: #fff3b0; }
"""

_SCRIPT = r"""
(function () {
  "use strict";
  const data = JSON.parse(document.getElementById("tree-data").textContent);
  const byId = new Map(data.nodes.map(n => [n.id, n]));
  const children = new Map(data.nodes.map(n => [n.id, []]));
  data.nodes.forEach(n => { if (n.parent !== null) children.get(n.parent).push(n.id); });
  const folded = new Set();
  const READABLE = 0.8;  // the least scale a page opens at
  const shape = {decision: "box", chance: "ellipse", terminal: "text"};
  const fill = {decision: "#cfe0f5", chance: "#f5e3c8", terminal: "#ffffff"};
  const nodes = new vis.DataSet(data.nodes.map(n => ({
    id: n.id, level: n.level, label: n.label, title: n.title, shape: shape[n.kind] || "ellipse",
    color: {background: n.folded ? "#d9d9d9" : fill[n.kind], border: "#444"},
  })));
  const edges = new vis.DataSet(data.nodes.filter(n => n.parent !== null).map(n => ({
    id: n.id, from: n.parent, to: n.id, label: n.branch,
    width: n.optimal === true ? 3 : 1, color: {color: n.optimal === false ? "#aaaaaa" : "#222222"},
  })));
  const container = document.getElementById("tree");
  const network = new vis.Network(container, {nodes: nodes, edges: edges}, {
    layout: {hierarchical: {direction: "LR", sortMethod: "directed", levelSeparation: 260, nodeSpacing: 70}},
    physics: false,
    interaction: {hover: true, tooltipDelay: 80},
    edges: {font: {size: 11, align: "horizontal"}, smooth: false},
    nodes: {font: {size: 13}},
  });
  function hiddenNodes() {
    const hidden = new Set();
    const stack = [data.root];
    while (stack.length) {
      const id = stack.pop();
      for (const child of children.get(id)) {
        if (hidden.has(id) || folded.has(id)) hidden.add(child);
        stack.push(child);
      }
    }
    return hidden;
  }
  function refresh() {
    const hidden = hiddenNodes();
    nodes.update(data.nodes.map(n => ({
      id: n.id, hidden: hidden.has(n.id),
      label: folded.has(n.id) ? n.label + "\n[+" + children.get(n.id).length + "]" : n.label,
      borderWidth: folded.has(n.id) ? 3 : 1,
    })));
    edges.update(data.nodes.filter(n => n.parent !== null).map(n => ({id: n.id, hidden: hidden.has(n.id)})));
    const status = document.getElementById("status");
    status.textContent = "showing " + (data.nodes.length - hidden.size) + " of " + data.nodes.length +
      " nodes; " + folded.size + " folded";
    status.dataset.shown = String(data.nodes.length - hidden.size);
  }
  function toggle(id) {
    if (!children.get(id).length) return;
    if (folded.has(id)) folded.delete(id); else folded.add(id);
    refresh();
  }
  function select(id) {
    document.querySelectorAll("#numbers tr.selected").forEach(r => r.classList.remove("selected"));
    const row = document.getElementById("node-" + id);
    if (row) { row.classList.add("selected"); }
    const link = document.createElement("a");
    link.href = "#node-" + id;
    link.textContent = "the numbers of node " + id + " (" + byId.get(id).path + ")";
    const chosen = document.getElementById("selected");
    chosen.replaceChildren("Selected: ", link);
  }
  const body = document.querySelector("#numbers tbody");
  data.nodes.forEach(n => {
    const row = document.createElement("tr");
    row.id = "node-" + n.id;
    if (n.chosen) row.classList.add("chosen");
    [n.id, n.path, n.kind, n.p, n.u, n.eu].forEach(text => {
      const cell = document.createElement("td");
      cell.textContent = text;
      row.appendChild(cell);
    });
    body.appendChild(row);
  });
  network.on("click", function (params) {
    if (params.nodes.length) { toggle(params.nodes[0]); select(params.nodes[0]); }
  });
  // A large tree opens folded at the deepest level that shows at most data.open nodes.
  const perLevel = new Map();
  data.nodes.forEach(n => perLevel.set(n.level, (perLevel.get(n.level) || 0) + 1));
  let total = 0, openLevel = null;
  for (let level = 0; perLevel.has(level); level++) {
    total += perLevel.get(level);
    if (total > data.open) { openLevel = Math.max(0, level - 1); break; }
  }
  if (openLevel !== null) data.nodes.forEach(n => { if (n.level === openLevel && children.get(n.id).length) folded.add(n.id); });
  refresh();
  // A wide tree fitted whole is too small to read: open it at a readable scale, its root at the left.
  network.once("afterDrawing", function () {
    if (network.getScale() < READABLE) {
      const root = network.getPositions([data.root])[data.root];
      network.moveTo({position: root, scale: READABLE, offset: {x: 120 - container.clientWidth / 2, y: 0}});
    }
  });
  window.sensorplanTree = {
    toggle: toggle, network: network,
    position: id => network.canvasToDOM(network.getPositions([id])[id]),
  };
})();
"""


def _number(value: object) -> str:
    return f"{value:.6g}" if isinstance(value, (int, float)) else ""


def _payload(tree: nx.DiGraph) -> dict:
    """Each node with its parent, depth, labels, hover text and the numbers of its row."""
    root = tree.graph["root"]
    rows = []
    stack = [(root, None, 0, "")]
    while stack:
        node, parent, level, path = stack.pop()
        data = tree.nodes[node]
        edge: dict[str, Any] = dict(tree.edges[parent, node]) if parent is not None else {}
        kind = str(data.get("kind"))
        value = data.get("value")
        label = str(data["label"])
        if kind == TERMINAL:
            named = data.get("folded") or "action" in data  # a folded leaf, a plan's act: say what it is
            label = (label + "\n" if named else "") + f"U={_number(data.get('utility'))}"
        elif value is not None:
            label += f"\nEU={_number(value)}"
        title = [f"{ {DECISION: 'decision', CHANCE: 'chance node', TERMINAL: 'leaf'}.get(kind, kind)}: {data['label']}"]
        if "probability" in edge:
            title.append(f"P = {_number(edge['probability'])}")
        if kind == TERMINAL:
            title.append(f"U = {_number(data.get('utility'))}")
        if value is not None:
            title.append(f"EU = {_number(value)}")
        if edge.get("cost"):
            title.append(f"cost = {_number(edge['cost'])}")
        if "score" in edge:
            title.append(f"ratio = {_number(edge['score'])}")
        if data.get("folded"):
            title.append(f"stands for {data['folded']} nodes")
        branch = str(edge.get("label", ""))
        here = f"{path} / {branch}" if path else (branch or str(data["label"]))
        rows.append({
            "id": node, "parent": parent, "level": level, "kind": kind, "label": label,
            "title": "\n".join(title), "branch": branch, "optimal": edge.get("optimal"),
            "folded": int(data.get("folded", 0)), "path": here if parent is not None else str(data["label"]),
            "chosen": bool(edge.get("optimal")), "p": _number(edge.get("probability")),
            "u": _number(data.get("utility")) if kind == TERMINAL else "", "eu": _number(value),
        })
        for child in reversed(list(tree.successors(node))):
            stack.append((child, node, level + 1, here if parent is not None else ""))
    rows.sort(key=lambda r: r["id"])
    return {"root": root, "nodes": rows, "open": OPEN_NODES}


def _library(name: str) -> str:
    """One file of the vis-network build that pyvis ships."""
    return (resources.files("pyvis") / "lib" / "vis-9.1.2" / name).read_text(encoding="utf-8")


def _inline(text: str, element: str) -> str:
    """Text that cannot end the ``<script>`` or ``<style>`` element it sits in: each ``</script`` (or
    ``</style``) gets a backslash before its slash, the same text in a script's strings and patterns."""
    return re.sub(f"(?i)</(?={element})", "<\\\\/", text)


def page(tree: nx.DiGraph) -> str:
    """The folded-back ``tree`` as one self-contained HTML page (:mod:`this module <.tree_page>`)."""
    check_size("the tree's page", [], tree.number_of_nodes(), MAX_PAGE_NODES, "nodes")
    name = str(tree.graph.get("name") or "decision tree")
    root_value = tree.nodes[tree.graph["root"]].get("value")
    data = json.dumps(_payload(tree), allow_nan=False).replace("</", "<\\/")
    data = data.replace("\u2028", "\\u2028").replace("\u2029", "\\u2029")
    folded = tree.graph.get("folded")
    return "\n".join([
        "<!DOCTYPE html>",
        '<html lang="en"><head><meta charset="utf-8">',
        "<meta http-equiv=\"Content-Security-Policy\" content=\"default-src 'none'; "
        "script-src 'unsafe-inline'; style-src 'unsafe-inline'; img-src data:\">",
        f"<title>{html.escape(name)}</title>",
        f"<style>{_inline(_library('vis-network.css'), 'style')}{_STYLE}</style>",
        "</head><body>",
        f"<header><h1>{html.escape(name)}</h1>",
        f'<p id="title">{html.escape(str(tree.graph["title"]))}</p>' if tree.graph.get("title") else "",
        f'<p id="root-eu">EU at the root: {html.escape(_number(root_value))}</p>',
        f'<p id="folded-note">{html.escape(str(folded))}</p>' if folded else "",
        '<p id="status"></p>',
        '<p id="selected"></p>',
        "<p>Click a node to fold or unfold it; hover over it for P, U and EU. Bold branches are chosen, grey "
        "ones not; a folded leaf (grey) stands for the subtree it replaced, with its EU.</p></header>",
        '<div id="tree"></div>',
        '<section id="numbers"><h2>Every node\'s numbers</h2><table><thead><tr><th>node</th><th>branches from '
        "the root</th><th>kind</th><th>P</th><th>U</th><th>EU</th></tr></thead><tbody></tbody></table></section>",
        f"<script>{_inline(_library('vis-network.min.js'), 'script')}</script>",
        f'<script id="tree-data" type="application/json">{data}</script>',
        f"<script>{_SCRIPT}</script>",
        "</body></html>",
        "",
    ])
