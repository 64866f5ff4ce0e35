"""``sensorplan sensitivity``: one-way sensitivity with exact thresholds, and two-way decision regions (sec. 9.3)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from sensorplan.descriptions.suggestions import nearest
from sensorplan.influence.limits import TooLarge

from .common import add_engine, add_files, add_task, compile_from_args
from .errors import BadInput
from .output import format_table, print_json
from .outputs import check_output, open_output, output_file


def register(commands: argparse._SubParsersAction) -> None:
    parser = commands.add_parser(
        "sensitivity", help="every number of a task varied alone: exact thresholds of the decisions, EVSI ranges",
        description="Vary each parameter of the compiled task alone (priors, utilities, the models' table "
                    "entries with their columns co-varying, sensor costs, Delta) and show where the best actuator "
                    "action now and the ranking and grants of the requests change, solved exactly, with each "
                    "model's EVSI at -10 %% and +10 %% of the parameter.",
        epilog="Parameters are named P(z), U(a, z), MODEL: P(x | z), cost(SENSOR) and delta. A number computed "
               "by a function or a state-dependent expression is varied as its value at the given state.")
    add_files(parser)
    add_task(parser)
    add_engine(parser)
    parser.add_argument("--parameter", action="append", default=[], metavar="NAME",
                        help="analyse only this parameter (repeat for more; default: all of them)")
    parser.add_argument("--two-way", nargs=2, metavar=("P1", "P2"),
                        help="draw the regions of the best action now over two parameters (needs --plot)")
    parser.add_argument("--plot", type=output_file, metavar="FILE.png", help="the tornado chart of the EVSIs, or the two-way regions")
    parser.add_argument("--json", action="store_true", help="print one JSON document")
    parser.set_defaults(run=run)


def _g(x: float) -> str:
    return f"{x + 0.0:.6g}"


def _bound(x: float) -> float | None:
    """A range's end for JSON: None where the parameter's domain has none."""
    return None if x in (float("inf"), float("-inf")) else x


def run(args: argparse.Namespace) -> int:
    from sensorplan.planner.sensitivity import check_analysis, one_way, parameters

    if args.plot is not None:
        if Path(args.plot).suffix.lower() != ".png":
            raise BadInput(f"--plot {args.plot}: the picture is a PNG; give a file name ending in .png")
        check_output("--plot", args.plot)
    if args.two_way and not args.plot:
        raise BadInput("--two-way draws a picture: give --plot FILE.png")
    descriptions, compiled, _, _ = compile_from_args(args)
    task = descriptions.task(args.task)
    params = parameters(descriptions, args.task, compiled)
    names = [p.name for p in params]
    for flag, name in [*(("--two-way", n) for n in args.two_way or ()), *(("--parameter", n) for n in args.parameter)]:
        if name not in names:
            close = nearest(name, names, cutoff=0.5)
            raise BadInput(f"{flag} {name[:80]!r}: no such parameter"
                           + (f"; did you mean {close!r}?" if close else f" (parameters: {', '.join(names[:12])}, ...)"))
    every = {p.name: p for p in params}
    if args.parameter:
        chosen = set(args.parameter)
        params = [p for p in params if p.name in chosen]
    if args.two_way and args.two_way[0] == args.two_way[1]:
        raise BadInput(f"--two-way {args.two_way[0]!r} {args.two_way[1]!r}: give two different parameters")
    tokens = {name: s.tokens for name, s in descriptions.sensors.items()}
    modules = {label: descriptions.models[r.model].module(task.module_set()) for label, r in compiled.requests.items()}
    from sensorplan.influence import engines

    engine = engines.choose(args.engine, compiled.problem).engine
    try:
        check_analysis(compiled, len(params), args.semantics, engine)
    except TooLarge as exc:
        raise BadInput(f"{exc}; name the parameters to analyse with --parameter NAME, or give fewer "
                       "requests") from None
    results = [one_way(descriptions, compiled, p, tokens, modules, args.semantics, engine) for p in params]
    if args.plot:
        from sensorplan.planner.sensitivity_plots import tornado, two_way

        with open_output("--plot", args.plot) as temporary:
            if args.two_way:
                two_way(compiled, every[args.two_way[0]], every[args.two_way[1]], str(temporary))
            else:
                valued = engines.valuation(compiled.problem, args.semantics, engine)
                now = {compiled.requests[n].model: float(e) for n, e in zip(valued.names, valued.evsi)}
                tornado(results, now, str(temporary))
    if args.json:
        print_json({"task": args.task, "engine": engine.name, "semantics": args.semantics or compiled.problem.semantics, "parameters": [
            {"name": r.parameter.name, "file": r.parameter.where.file if r.parameter.where else None,
             "line": r.parameter.where.line if r.parameter.where else None, "value": r.parameter.value,
             "evaluated": r.parameter.evaluated,
             "range": [_bound(x) for x in r.stable()], "act_now_range": [_bound(x) for x in r.stable("act_now")],
             "thresholds": [{"at": t.at, "decision": t.decision, "from": t.before, "to": t.after}
                            for t in r.thresholds],
             "evsi": {m: list(v) for m, v in r.evsi.items()},
             "evsi_swing": {m: {"least": w.least, "most": w.most, "monotone": w.monotone}
                            for m, w in r.swing.items()}} for r in results]})
        return 0
    rows = []
    for r in results:
        p = r.parameter
        changes = "; ".join(f"{t.decision} {t.before} -> {t.after} at {_g(t.at)}" for t in r.thresholds) or "none"
        low, high = r.stable()
        rows.append((p.name + (" *" if p.evaluated else ""), _g(p.value), f"[{_g(low)}, {_g(high)}]", changes))
    sys.stdout.write(format_table(("parameter", "value", "same decisions over", "where the decisions change"),
                                  rows, right=(1,)))
    sys.stdout.write("* evaluated at the state: a function or a state-dependent expression, varied as its value\n"
                     "act_now is the best actuator action now (eq. 3.4); grant:MODEL a request granted or not, and "
                     "rank the\norder of the requests by ratio (eq. 4.3-4.4); "
                     + (f"the tornado chart is in {args.plot}" if args.plot and not args.two_way else
                        f"the regions are in {args.plot}" if args.plot else "--plot FILE.png draws the EVSIs' tornado")
                     + f"\nEVSIs and grants by the {engine.name} engine, in "
                     f"{args.semantics or compiled.problem.semantics} semantics\n")
    return 0

