"""``sensorplan tree``: the myopic decision tree of a task (fig. 3.1 / 4.4)."""

from __future__ import annotations

import argparse

from .common import add_engine, add_files, add_task, compile_from_args
from .tree_output import add_tree_output, write_tree


def register(commands: argparse._SubParsersAction) -> None:
    parser = commands.add_parser(
        "tree", help="the myopic decision tree: sensory action -> report -> actuator action -> state",
        description="Build and fold back the myopic decision tree of a task in a state with the given "
                    "requests, and show it (text outline by default) or write it in another format.",
        epilog="In the text outline, [] is a decision (the branch marked * is taken), () a chance node, and -> a "
               "leaf with its utility U and p*U. At the root each request scores its ratio EVSI / cost (eq. 4.4) "
               "and A0, acting now, scores Delta (eq. 4.3). In paper semantics a request's branch is valued over "
               "its own variable only (fig. 4.4), so compare ratios, not EUs. The outline ends with this legend. "
               "A picture is folded to fit about 2000 px unless --depth or --collapse-below says how; a folded "
               "leaf stands for the subtree it replaces, with its EU.")
    add_files(parser)
    add_task(parser)
    add_engine(parser)
    add_tree_output(parser)
    parser.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from sensorplan.influence import myopic_tree

    _, compiled, _, _ = compile_from_args(args)
    tree = myopic_tree(compiled.problem, args.semantics, engine=args.engine)
    tree.graph["name"] = f"myopic decision tree of {args.task}"
    write_tree(tree, args.format, args.output, args.depth, args.collapse_below)
    return 0
