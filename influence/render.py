"""Pictures and outlines of decision trees.

:func:`outline` is the text view: one line per branch, the value of every node,
``*`` on optimal branches and probability x utility at every leaf, so that a reader
sees why a decision came out as it did.  :func:`draw` writes PNG or SVG: with
Graphviz's ``dot`` when it is installed (``engine="auto"``), otherwise with
matplotlib alone, which needs nothing beyond PyPI.  Trees are drawn left to right,
the paper's implicit time axis.
"""

from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

import networkx as nx

from .limits import MAX_PICTURE_NODES, MAX_PICTURE_PIXELS, TooLarge
from .treeio import to_dot
from .trees import CHANCE, DECISION, TERMINAL

_MARK = {DECISION: "[]", CHANCE: "()", TERMINAL: "<|"}
IMAGE_FORMATS = ("png", "svg")
#: Pixels per inch of a drawn picture.
DPI = 120


def _edge_caption(edge: dict, digits: int) -> str:
    """A branch's label with its probability, cost and ratio where it has them."""
    text = str(edge["label"])
    if "probability" in edge:
        text += f"  p={edge['probability']:.{digits}g}"
    if edge.get("cost"):
        text += f"  cost={edge['cost']:.{digits}g}"
    if "score" in edge:
        text += f"  ratio={edge['score']:.{digits}g}"
    return text


def legend(tree: nx.DiGraph) -> str:
    """What the marks and numbers of :func:`outline` mean, for this tree.

    >>> from sensorplan.influence import examples, fold_back
    >>> t = examples.two_lotteries_tree(); _ = fold_back(t)
    >>> print(legend(t).splitlines()[1])
      []  a decision: the branch marked * is taken (the Bayes decision rule, eq. 2.4-2.5)
    """
    lines = [
        "legend:",
        "  []  a decision: the branch marked * is taken (the Bayes decision rule, eq. 2.4-2.5)",
        "  ()  a chance node: its EU is the mean of its branches weighted by their p (eq. 2.3)",
        "  ->  a leaf: U is its utility, p*U what it adds to the EU above it",
    ]
    if tree.graph.get("folded"):
        lines += [
            "  ~>  a folded leaf: it stands for a subtree, or for merged branches, and its U is their EU, so",
            f"  every EU above it is exact ({tree.graph['folded']}; --depth and --collapse-below set it)",
        ]
    root = tree.nodes[tree.graph["root"]]
    if root.get("rule") == "ratio":
        lines += [
            "  at the sensory-action root each request scores its ratio EVSI / cost (eq. 4.4) and A0, acting",
            "  now, scores Delta (eq. 4.3); the best score is taken, so a request is chosen when its ratio",
            "  beats Delta, and the root's EU is the chosen branch's",
        ]
        if tree.graph.get("semantics") == "paper":
            lines += [
                "  paper semantics: a request's branch is valued over its own variable only (fig. 4.4), so its",
                "  EU is not on the scale of A0's EU over all variables; compare ratios (--semantics joint",
                "  values every branch over all variables)",
            ]
    return "\n".join(lines) + "\n"


def outline(tree: nx.DiGraph) -> str:
    """An indented text outline of a folded-back tree.

    >>> from sensorplan.influence import examples, fold_back
    >>> t = examples.two_lotteries_tree(); _ = fold_back(t)
    >>> print(outline(t).splitlines()[0])
    [] NN  EU=206
    """

    def describe(node: int) -> str:
        data = tree.nodes[node]
        text = f"{_MARK.get(data['kind'], '?')} {data['label']}"
        if "value" in data and data["kind"] != TERMINAL:
            text += f"  EU={data['value']:.6g}"
        if "score" in data:
            text += f"  ratio={data['score']:.6g} (delta={data.get('delta', 0):.6g})"
        return text

    lines = [describe(tree.graph["root"])]

    def walk(node: int, depth: int) -> None:
        for _, child, e in tree.out_edges(node, data=True):
            star = "*" if e.get("optimal") else " "
            branch = f"{'  ' * depth}{star}-{_edge_caption(e, 6)}"
            data = tree.nodes[child]
            if data["kind"] == TERMINAL:
                u = data["utility"]
                if data.get("folded"):
                    branch += f"  ~> {data['label']}"
                if "probability" in e:
                    branch += f"  -> U={u:.6g}  p*U={e['probability'] * u + 0.0:.6g}"
                else:
                    branch += f"  -> U={u:.6g}"
                lines.append(branch)
            else:
                lines.append(f"{branch}  {describe(child)}")
                walk(child, depth + 1)

    walk(tree.graph["root"], 1)
    return "\n".join(lines) + "\n"


def draw(tree: nx.DiGraph, path: str | Path, engine: str = "auto") -> str:
    """Draw ``tree`` to ``path`` (.png or .svg); return the engine used.

    ``engine``: ``"auto"`` (dot if installed, else matplotlib), ``"dot"`` or
    ``"matplotlib"``.
    """
    path = Path(path)
    fmt = path.suffix.lstrip(".").lower()
    if fmt not in IMAGE_FORMATS:
        raise ValueError(f"cannot draw to {path.name!r}: use a .png or .svg file")
    if engine not in ("auto", "dot", "matplotlib"):
        raise ValueError(f"unknown drawing engine {engine!r}")
    check_picture(tree)
    dot = shutil.which("dot")
    if engine == "dot" and dot is None:
        raise ValueError("Graphviz's dot is not installed; use engine='matplotlib'")
    if engine in ("auto", "dot") and dot is not None:
        subprocess.run([dot, f"-T{fmt}", "-o", str(path)], input=to_dot(tree), text=True, check=True)
        return "dot"
    _draw_matplotlib(tree, path)
    return "matplotlib"


def _layout(tree: nx.DiGraph) -> dict[int, tuple[float, float]]:
    """Leaves one unit apart top to bottom; a parent at the middle of its children."""
    position: dict[int, tuple[float, float]] = {}
    next_leaf = [0.0]

    def place(node: int, depth: int) -> float:
        children = [v for _, v in tree.out_edges(node)]
        if not children:
            y = next_leaf[0]
            next_leaf[0] += 1.0
        else:
            ys = [place(c, depth + 1) for c in children]
            y = (ys[0] + ys[-1]) / 2
        position[node] = (float(depth), -y)
        return y

    place(tree.graph["root"], 0)
    return position


#: Characters per line of a branch's caption in a picture: it must end before the child's node.
CAPTION_WIDTH = 26
#: Characters per line of a node's label (a plan's ``sense REQUEST`` is long): it must start after its parent.
NODE_WIDTH = 34


def _wrapped(text: str, width: int = CAPTION_WIDTH) -> list[str]:
    """``text`` in lines of about ``width`` characters, broken after ``+``, ``,`` or a space.

    A line runs over ``width`` only where one unbroken piece is longer; no line
    starts or ends with a space, and nothing else of ``text`` is lost.
    """
    lines, line = [], ""
    for piece in re.split(r"(?<=[+, ])", text):
        if line.strip() and len((line + piece).rstrip()) > width:
            lines.append(line.rstrip())
            line = ""
        line += piece if line else piece.lstrip()
    return [*lines, line.rstrip()] if line.strip() else lines


def _picture_caption(edge: dict) -> str:
    """A branch's label, wrapped, over its probability, cost and ratio."""
    numbers = _edge_caption({**edge, "label": ""}, 3).strip()
    return "\n".join([*_wrapped(str(edge["label"])), *([numbers] if numbers else [])])


def figure(tree: nx.DiGraph):
    """The tree as a matplotlib ``Figure``.

    A node's label and EU stand above the end of the branch into it, a branch's
    caption below that branch: on either side of the line, so they cannot meet,
    and nodes of one depth are at least one row apart.  Every text is tagged
    (``gid`` ``branch`` or ``node``), so that a test can check that none overlap.
    """
    from matplotlib.figure import Figure

    pos = _layout(tree)
    depth = max(x for x, _ in pos.values()) + 1
    leaves = sum(1 for n in tree if tree.out_degree(n) == 0)
    fig = Figure(figsize=_inches(depth, leaves))
    ax = fig.add_subplot()
    ax.set_axis_off()
    for u, v, e in tree.edges(data=True):
        (x0, y0), (x1, y1) = pos[u], pos[v]
        optimal = e.get("optimal")
        ax.plot([x0, x0 + 0.25, x1], [y0, y1, y1], color="black" if optimal is not False else "0.65",
                linewidth=2.2 if optimal else 0.9, zorder=1)
        ax.text(x0 + 0.3, y1 - 0.06, _picture_caption(e), fontsize=7, va="top", ha="left", gid="branch")
    markers = {DECISION: ("s", "#cfe0f5"), CHANCE: ("o", "#f5e3c8"), TERMINAL: ("<", "#ffffff")}
    for node, data in tree.nodes(data=True):
        x, y = pos[node]
        marker, face = markers.get(data["kind"], ("o", "white"))
        face = "#d9d9d9" if data.get("folded") else face
        ax.scatter([x], [y], marker=marker, s=160, c=face, edgecolors="black", zorder=2)
        if data["kind"] == TERMINAL:
            text = f"{data['utility']:.4g}"
            if "action" in data:  # a plan's act: what to do, and its value
                text = f"act {data['action']}  {text}"
            if data.get("folded"):
                text = f"EU={text}  " + "\n".join(_wrapped(str(data["label"])))
            ax.text(x + 0.08, y, text, fontsize=7, va="center", ha="left", gid="node",
                    style="italic" if data.get("folded") else "normal")
        else:
            caption = "\n".join(_wrapped(str(data["label"]), NODE_WIDTH)) + (
                f"  EU={data['value']:.4g}" if "value" in data else "")
            ax.text(x - 0.1, y + 0.06, caption, fontsize=7, va="bottom", ha="right", gid="node")
    ax.set_xlim(-0.8, depth - 0.2)
    title = [str(tree.graph["title"])] if tree.graph.get("title") else []
    if tree.graph.get("folded"):
        title.append(f"{tree.graph['folded']} (italic leaves: their EU; --depth, --collapse-below)")
    if title:
        ax.set_title("\n".join(title), fontsize=8, loc="left", gid="caption")
    fig.tight_layout()
    return fig


#: The long side, in pixels, that a tree's picture is folded to fit by default (:func:`fitted`): about 2000,
#: so that chapter 2's largest figures (2.6, 2.7: 2052 px wide) are drawn whole.
FIT_PIXELS = 2100


def _pixels(depth: float, leaves: int) -> tuple[int, int]:
    width, height = _inches(depth, leaves)
    return round(width * DPI), round(height * DPI)


def fitted(tree: nx.DiGraph, long_side: int = FIT_PIXELS) -> nx.DiGraph:
    """``tree`` folded as little as lets its picture's long side be at most ``long_side`` pixels: every
    level with ever more chance branches merged, then a level less (:mod:`.tree_folding`); the tree itself
    when it fits, and the most folded when nothing does.

    >>> from sensorplan.influence import examples, fold_back
    >>> t = examples.two_lotteries_tree(); _ = fold_back(t)
    >>> fitted(t) is t, fitted(t, long_side=300).graph.get("folded")
    (True, 'folded below depth 1: 4 of 7 nodes not shown')
    """
    from .tree_folding import candidates, fold, levels, shown

    deepest = levels(tree)
    last: tuple[int | None, float] = (None, 0.0)
    for depth, threshold in candidates(deepest):
        last = (depth, threshold)
        if _pixels(min(deepest, depth or deepest) + 1, 1)[0] > long_side:
            continue  # too wide at this depth whatever is merged: no need to count its leaves
        leaves, drawn = shown(tree, depth, threshold)
        if max(_pixels(drawn + 1, leaves)) <= long_side:
            break
    if last == (None, 0.0):
        return tree
    return fold(tree, *last)


def picture_size(tree: nx.DiGraph) -> tuple[int, int]:
    """The width and height in pixels of ``tree``'s picture, from its layout, before anything is drawn."""
    depth = max(x for x, _ in _layout(tree).values()) + 1
    leaves = sum(1 for n in tree if tree.out_degree(n) == 0)
    return _pixels(depth, leaves)


def check_picture(tree: nx.DiGraph) -> None:
    """Refuse (:class:`~.limits.TooLarge`) a picture over :data:`~.limits.MAX_PICTURE_NODES` nodes or
    :data:`~.limits.MAX_PICTURE_PIXELS` pixels, saying so and what to use instead."""
    nodes = tree.number_of_nodes()
    if nodes > MAX_PICTURE_NODES:
        raise TooLarge("the tree's picture", [], nodes, MAX_PICTURE_NODES, "nodes drawn")
    width, height = picture_size(tree)
    if width * height > MAX_PICTURE_PIXELS:
        raise TooLarge(f"the tree's picture ({width} x {height} px)", [], width * height, MAX_PICTURE_PIXELS,
                       "pixels")


def _inches(depth: float, leaves: int) -> tuple[float, float]:
    return 2.6 * depth + 1.5, max(2.5, 0.62 * leaves + 1.0)


def _draw_matplotlib(tree: nx.DiGraph, path: Path) -> None:
    import matplotlib

    fmt = path.suffix.lstrip(".").lower()
    # SVG text stays text (searchable, selectable), not glyph outlines.
    with matplotlib.rc_context({"svg.fonttype": "none"}):
        figure(tree).savefig(path, format=fmt, dpi=DPI)
