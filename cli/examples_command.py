"""``sensorplan examples``: chapter 2's worked examples recomputed beside the paper."""

from __future__ import annotations

import argparse
import sys

from sensorplan.descriptions.suggestions import nearest

from .errors import BadInput
from .output import format_table, print_json
from .tree_output import add_tree_output, write_tree


def register(commands: argparse._SubParsersAction) -> None:
    parser = commands.add_parser(
        "examples",
        help="recompute chapter 2's worked examples (figs. 2.2-2.7) beside the paper's numbers",
        description="Recompute every number of chapter 2 (NN's lotteries, the Godfather, "
        "Mr Perfect and Mr Loose) through the influence engine and show it beside the "
        "value the paper prints; or, with --tree, show one figure's decision tree.",
    )
    parser.add_argument("--json", action="store_true", help="print one JSON document")
    parser.add_argument("--tree", metavar="FIG",
                        help="show the folded-back decision tree of one figure of chapter 2 (2.2 to 2.7)")
    add_tree_output(parser)
    parser.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from sensorplan.influence.examples import FIGURES, chapter2_results, figure_tree

    if args.tree is not None and args.tree not in FIGURES:
        close = nearest(args.tree, FIGURES, cutoff=0.5)
        raise BadInput(f"--tree {args.tree[:40]!r}: no such figure" + (f"; did you mean {close}?" if close else "")
                       + f" (figures: {', '.join(FIGURES)})")
    if args.tree:
        write_tree(figure_tree(args.tree), args.format, args.output, args.depth, args.collapse_below)
        return 0
    for flag, given in (("--format", args.format != "text"), ("-o", args.output), ("--depth", args.depth),
                        ("--collapse-below", args.collapse_below is not None)):
        if given:
            raise BadInput(f"{flag} applies to one figure's tree: add --tree FIG (figures: {', '.join(FIGURES)})")
    results = chapter2_results()
    if args.json:
        print_json({"results": [
            {"figure": r.figure, "quantity": r.quantity, "paper": r.paper,
             "computed": r.computed, "match": r.match, "note": r.note}
            for r in results
        ]})
        return 0
    rows = [
        (r.figure, r.quantity, f"{r.paper:g}", f"{r.computed:.4f}", "yes" if r.match else "no", r.note)
        for r in results
    ]
    sys.stdout.write(format_table(("fig.", "quantity", "paper", "computed", "match", "note"), rows, right=(2, 3)))
    return 0
