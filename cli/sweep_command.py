"""``sensorplan sweep``: each module's ratio across a range of a state variable (fig. 4.6)."""

from __future__ import annotations

import argparse
import difflib
import sys
from pathlib import Path

from sensorplan.sim.facts import TASK as DOOR_TASK

from .common import add_engine, add_files, add_task, load_files, parse_request, parse_state
from .errors import BadInput
from .output import format_table, print_json
from .outputs import check_output, open_output, output_file


def register(commands: argparse._SubParsersAction) -> None:
    parser = commands.add_parser(
        "sweep", help="each module's ratio EVSI/cost across a range of one state variable (fig. 4.6)",
        description="Compile the task at every value of a state variable and show each purposive module's "
                    "ratio (eq. 4.4) against Delta. For door_traverser on the uncertainty, the requests are "
                    "the model world's modules' at each value; otherwise give --request.")
    add_files(parser)
    add_task(parser)
    add_engine(parser)
    parser.add_argument("--var", required=True, metavar="NAME", help="the state variable to sweep")
    parser.add_argument("--range", required=True, metavar="START:STOP:STEP")
    parser.add_argument("--plot", type=output_file, metavar="FILE.png", help="draw the ratios and the Delta line to a PNG")
    parser.add_argument("--json", action="store_true", help="print one JSON document")
    parser.set_defaults(run=run)


def _range(text: str) -> list[float]:
    from sensorplan.planner.sweeps import frange

    parts = text.split(":")
    try:
        start, stop, step = (float(p) for p in parts)
    except ValueError:
        raise BadInput(f"--range {text!r}: expected START:STOP:STEP, e.g. 0:0.8:0.01") from None
    try:
        return frange(start, stop, step)
    except ValueError as exc:
        raise BadInput(f"--range {text!r}: {exc}") from None


def _check_var(var: str, points: list[float], variables: frozenset[str], states: tuple[str, ...]) -> None:
    """``--var`` must be a state variable the task reads, or one of its world states (a belief)."""
    from sensorplan.descriptions.compile import check_state_value

    if var in variables:
        for value in (points[0], points[-1]):
            try:
                check_state_value(var, value)
            except ValueError as exc:
                raise BadInput(f"--range: {exc}") from None
        return
    if var in states:
        if not 0.0 <= points[0] <= points[-1] <= 1.0:
            raise BadInput(f"--range: {var} is a world state; its belief sweeps within [0, 1]")
        return
    close = difflib.get_close_matches(var, sorted(variables) + list(states), n=1)
    raise BadInput(f"--var {var[:80]!r}: the task reads no such state variable and has no such world state"
                   + (f"; did you mean {close[0]}?" if close else "")
                   + f" (state variables: {', '.join(sorted(variables)) or 'none'}; world states: {', '.join(states)})")


def run(args: argparse.Namespace) -> int:
    from sensorplan.descriptions.compile import State, compile_task, split_state
    from sensorplan.influence import engines
    from sensorplan.planner.sweeps import plot, sweep
    from sensorplan.sim.door import model_world_state, module_requests

    points = _range(args.range)
    if args.plot and Path(args.plot).suffix.lower() != ".png":
        raise BadInput(f"--plot {args.plot}: the plot is a PNG; give a file name ending in .png")
    if args.plot:
        check_output("--plot", args.plot)
    descriptions = load_files(args)
    task = descriptions.task(args.task)
    base = split_state(parse_state(args.state), descriptions, task)
    requests = [parse_request(r) for r in args.request]
    if requests:
        requests_at = lambda value: requests  # noqa: E731
    elif args.task == DOOR_TASK and args.var == "uncertainty":
        # The model world's modules ask, in the model world's state where none is given.
        requests_at = module_requests
        base = State({**model_world_state(points[0] if points else 0.0), **base.variables}, base.beliefs)
    else:
        raise BadInput("give the requests to evaluate with --request MODEL:SENSOR=SECONDS")
    _check_var(args.var, points, descriptions.state_variables(task), task.state_names())
    result = sweep(descriptions, args.task, args.var, points, requests_at, base, args.semantics, args.engine)
    used = engines.choose(args.engine, compile_task(descriptions, args.task, base).problem).name
    if args.plot:
        with open_output("--plot", args.plot) as temporary:
            plot(result, args.var, args.task, str(temporary), {"uncertainty": "m", "beta": "deg"},
                 belief=args.var in task.state_names())
    if args.json:
        print_json({"task": args.task, "var": args.var, "engine": used, "delta": result[0].delta if result else None,
                    "points": [{"value": p.value, "delta": p.delta, "ratios": p.ratios} for p in result]})
        return 0
    modules = sorted({m for p in result for m in p.ratios})
    rows = [(f"{p.value:g}", *(f"{p.ratios[m]:.4g}{'*' if p.ratios[m] > p.delta else ''}" if m in p.ratios else "-"
                              for m in modules)) for p in result]
    sys.stdout.write(format_table((args.var, *modules), rows, right=tuple(range(len(modules) + 1))))
    sys.stdout.write(f"* above Delta = {result[0].delta:g}; values by the {used} engine"
                     + (f"; plot in {args.plot}" if args.plot else "") + "\n")
    return 0
