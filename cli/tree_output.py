"""Writing a decision tree in the format a user asked for, folded as asked (shared by tree commands)."""

from __future__ import annotations

import argparse
from pathlib import Path

from typing import TYPE_CHECKING

from .common import collapse_below, depth
from .errors import BadInput
from .outputs import emit, open_output, output_file

if TYPE_CHECKING:
    import networkx as nx

TREE_FORMATS = ("text", "dot", "svg", "png", "json", "graphml", "html")


def add_tree_output(parser: argparse.ArgumentParser, what: str = "tree") -> None:
    """``--format``, ``-o`` and the folding flags ``--depth`` and ``--collapse-below``."""
    parser.add_argument("--format", choices=TREE_FORMATS, default="text",
                        help=f"{what} output format (default: text outline; html: an interactive page)")
    parser.add_argument("-o", "--output", type=output_file, metavar="FILE",
                        help=f"write the {what} to FILE instead of stdout")
    parser.add_argument("--depth", type=depth, metavar="K",
                        help="fold every subtree below depth K (the root is depth 0) into one leaf with its EU")
    parser.add_argument("--collapse-below", type=collapse_below, metavar="P",
                        help="merge the branches of probability < P out of each chance node into one leaf "
                             "with their EU (where two or more are)")


def folded(tree: nx.DiGraph, fmt: str, fold_depth: int | None, threshold: float | None) -> nx.DiGraph:
    """``tree`` folded as asked; a picture asked for without folding is folded to fit
    (:func:`sensorplan.influence.render.fitted`)."""
    from sensorplan.influence import render, tree_folding

    if fold_depth is not None or threshold is not None:
        return tree_folding.fold(tree, fold_depth, threshold or 0.0)
    if fmt in render.IMAGE_FORMATS:
        return render.fitted(tree)
    return tree


def write_tree(tree: nx.DiGraph, fmt: str, output: str | None, fold_depth: int | None = None,
               threshold: float | None = None) -> None:
    """Print ``tree`` or write it to ``output``, folded as asked; pictures and pages need an output file."""
    from sensorplan.influence import render, treeio

    if fmt in (*render.IMAGE_FORMATS, "html"):
        if not output:
            raise BadInput(f"--format {fmt} {'writes a page' if fmt == 'html' else 'draws a picture'}: give a "
                           f"file with -o FILE.{fmt}")
        path = Path(output)
        if path.suffix.lower() != f".{fmt}":
            raise BadInput(f"-o {output}: a {fmt} file needs a name ending in .{fmt}")
    shown = folded(tree, fmt, fold_depth, threshold)
    from sensorplan.influence.limits import TooLarge

    try:
        if fmt in render.IMAGE_FORMATS:
            render.check_picture(shown)  # sized before any file is opened or anything drawn
        elif fmt == "html":
            from sensorplan.influence import tree_page

            page = tree_page.page(shown)
    except TooLarge as exc:
        others = "json, dot or graphml" if fmt == "html" else "json, dot, graphml or html"
        raise BadInput(f"--format {fmt}: {exc}; fold it with --depth K or --collapse-below P, or use "
                       f"--format {others} for a tree this size") from None
    if fmt in render.IMAGE_FORMATS:
        with open_output("-o", path) as temporary:
            render.draw(shown, temporary)
        return
    if fmt == "html":
        emit(page, output)
        return
    text = render.outline(shown) + "\n" + render.legend(shown) if fmt == "text" else treeio.serialise(shown, fmt)
    emit(text, output)
