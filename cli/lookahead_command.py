"""``sensorplan lookahead``: the optimal sensing plan, the myopic plan, and the gap between them."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from .common import add_engine, add_files, add_grant_rule, add_task, compile_from_args, horizon
from .errors import BadInput
from .outputs import check_output, emit, output_file
from .tree_output import write_tree

FORMATS = ("text", "json", "png", "svg", "html")
#: The formats that draw both plans in one tree (:func:`sensorplan.influence.lookahead.plans_tree`).
PICTURES = ("png", "svg", "html")


def register(commands: argparse._SubParsersAction) -> None:
    parser = commands.add_parser(
        "lookahead", help="the optimal sensing plan to a horizon, beside the myopic rule's, and the gap",
        description="Solve for the plan of requests that maximises E[U(final action)] - Delta * E[total cost] "
                    "(exact dynamic programming over the beliefs; each request at most once, one at a time), "
                    "value the planner's own rule's plan the same way (in the task's semantics and the grant "
                    "rule asked for), and show both.",
        epilog="The one-step version of the objective is the paper's rule: EVSI - Delta * C > 0 exactly when "
               "EVSI / C > Delta. Ties go to acting, then to the request listed first.")
    add_files(parser)
    add_task(parser)
    add_grant_rule(parser)
    add_engine(parser)
    parser.add_argument("--horizon", type=horizon, default=None, metavar="K",
                        help="at most K requests in a plan (default: all the requests)")
    parser.add_argument("--format", choices=FORMATS, default="text",
                        help="output format (default: text); png, svg and html draw the optimal and the myopic plan "
                             "side by side, an action or request at every node, and need -o FILE")
    parser.add_argument("-o", "--output", type=output_file, metavar="FILE",
                        help="write to FILE (a png, svg or html needs one)")
    parser.add_argument("--json", action="store_true", help="print one JSON document (the same as --format json)")
    parser.set_defaults(run=run)


def _outline(node, depth: int = 0) -> list[str]:
    pad = "  " * depth
    if node.sense is None:
        return [f"{pad}act: {node.action}  (value {node.value:.6g})"]
    lines = [f"{pad}sense {node.sense}  (cost {node.cost:g}, value {node.value:.6g})"]
    for report, p, then in node.reports:
        lines.append(f"{pad}  if {report} (p={p:.4g}):")
        lines += _outline(then, depth + 2)
    return lines


def run(args: argparse.Namespace) -> int:
    from sensorplan.influence.lookahead import myopic_plan, optimal_plan
    from sensorplan.planner.grants import GrantRule

    fmt = "json" if args.json else args.format
    if fmt in PICTURES:
        if not args.output or Path(args.output).suffix.lower() != f".{fmt}":
            raise BadInput(f"--format {fmt} draws the optimal and the myopic plan: give -o FILE.{fmt}")
    if args.output:
        check_output("-o", args.output)
    _, compiled, _, requests = compile_from_args(args)
    if not requests:
        raise BadInput("give the requests to plan with --request MODEL:SENSOR=SECONDS (repeat for more)")
    problem = compiled.problem
    rule = GrantRule(args.grant_rule)
    semantics = "joint" if rule is GrantRule.JOINT else problem.semantics
    best = optimal_plan(problem, args.horizon, args.engine)
    myopic = myopic_plan(problem, args.horizon, args.engine, semantics)
    horizon = len(problem.sensing) if args.horizon is None else args.horizon
    model = {label: r.model for label, r in compiled.requests.items()}
    document = {"horizon": horizon, "engine": args.engine, "semantics": semantics, "grant_rule": rule.value,
                "optimal": {"value": best.value, "first": best.first, "tree": best.tree.to_json()},
                "myopic": {"value": myopic.value, "first": myopic.first, "tree": myopic.tree.to_json()},
                "gap": best.value - myopic.value}
    if fmt in PICTURES:
        from sensorplan.influence.lookahead import plans_tree

        write_tree(plans_tree(best, myopic, f"sensing plans of {args.task}"), fmt, args.output)
        return 0
    if fmt == "json":
        text = json.dumps(document, indent=2, allow_nan=False) + "\n"
    else:
        lines = [f"optimal plan to horizon {horizon}: value {best.value:.6g}, first "
                 f"{best.first or 'act now'}", *_outline(best.tree),
                 f"myopic plan (the planner's {rule.value} rule, requests ranked in {semantics} semantics): value "
                 f"{myopic.value:.6g}, first {myopic.first or 'act now'}",
                 f"gap (optimal - myopic): {best.value - myopic.value:.6g}",
                 "value of a plan: E[U(final action)] - Delta * E[total cost] over all variables; requests: "
                 + ", ".join(f"{label} ({m})" for label, m in model.items())]
        text = "\n".join(lines) + "\n"
    emit(text, args.output)
    return 0
