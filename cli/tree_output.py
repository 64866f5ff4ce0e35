"""Writing a decision tree in the format a user asked for (shared by tree commands)."""

from __future__ import annotations

from pathlib import Path

from typing import TYPE_CHECKING

from .errors import BadInput
from .outputs import emit, open_output

if TYPE_CHECKING:
    import networkx as nx

TREE_FORMATS = ("text", "dot", "svg", "png", "json", "graphml")


def write_tree(tree: nx.DiGraph, fmt: str, output: str | None) -> None:
    """Print ``tree`` or write it to ``output``; pictures need an output file."""
    from sensorplan.influence import render, treeio

    if fmt in render.IMAGE_FORMATS:
        if not output:
            raise BadInput(f"--format {fmt} draws a picture: give a file with -o FILE.{fmt}")
        path = Path(output)
        if path.suffix.lower() != f".{fmt}":
            raise BadInput(f"-o {output}: a {fmt} picture needs a file name ending in .{fmt}")
        from sensorplan.influence.limits import TooLarge

        try:
            render.check_picture(tree)  # sized before any file is opened or anything drawn
        except TooLarge as exc:
            raise BadInput(f"--format {fmt}: {exc}; use --format json, dot or graphml for a tree this size, or "
                           "--format text") from None
        with open_output("-o", path) as temporary:
            render.draw(tree, temporary)
        return
    text = render.outline(tree) + "\n" + render.legend(tree) if fmt == "text" else treeio.serialise(tree, fmt)
    emit(text, output)

