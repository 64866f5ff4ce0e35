"""``sensorplan voi``: the value of information of a task's modules and requests."""

from __future__ import annotations

import argparse
import math
import sys

from typing import TYPE_CHECKING

from sensorplan.descriptions.errors import listing, shown
from sensorplan.descriptions.suggestions import nearest
from sensorplan.planner.grant_rules import GrantRule


from .common import add_engine, add_files, add_grant_rule, add_task, load_files, task_inputs
from .errors import BadInput
from .output import format_table, print_json

if TYPE_CHECKING:
    from sensorplan.planner.grants import Evaluation


def register(commands: argparse._SubParsersAction) -> None:
    parser = commands.add_parser(
        "voi", help="value of information: EVSI, cost, ratio and grants for a task's requests",
        description="Evaluate a task in a state: EU of every actuator action, acting now (eq. 3.4), EVPI, "
                    "each module model's EVSI and each request's cost, ratio (eq. 4.4) and grant against "
                    "Delta (eq. 4.3) and the sensors' tokens.")
    add_files(parser)
    add_task(parser, task_required=False)
    parser.add_argument("--cost", action="append", default=[], metavar="NODE=C",
                        help="with a diagram file: the cost of observing a chance node, so that its ratio EVSI / C "
                             "is granted or not against --delta; repeat for more")
    parser.add_argument("--delta", type=float, default=None, metavar="D",
                        help="with a diagram file: Delta, the ratio a costed observation must beat (eq. 4.3)")
    parser.add_argument("--together", action="append", default=[], metavar="MODEL,MODEL[,...]",
                        help="module models valued as observed together (exact, joint semantics), beside the sum "
                             "of their own values and the redundancy; repeat for more sets")
    parser.add_argument("--report", action="append", default=[], metavar="MODEL=REPORT",
                        help="a report taken in before valuing, e.g. clock_watch=night_seen: the beliefs are "
                             "updated by it (through the task's network when it has one); repeat for more, in order")
    add_grant_rule(parser)
    add_engine(parser)
    parser.add_argument("--json", action="store_true", help="print one JSON document")
    parser.set_defaults(run=run)


def _together(texts: list[str], models: list[str]) -> list[tuple[str, ...]]:
    """``--together`` sets as model names, each checked: two or more known models, none twice."""
    out = []
    for text in texts:
        names = tuple(n.strip() for n in text.split(","))
        given = shown(text)
        if len(names) < 2 or not all(names):
            raise BadInput(f"--together {given}: give two or more module models, e.g. --together "
                           f"{','.join(models[:2]) or 'MODEL,MODEL'}")
        for name in names:
            if name not in models:
                close = nearest(name, models)
                raise BadInput(f"--together {given}: no module model {shown(name)} in the task"
                               + (f"; did you mean {close}?" if close else f" (models: {', '.join(models)})"))
        if len(set(names)) != len(names):
            raise BadInput(f"--together {given}: a model is named twice")
        out.append(names)
    return out


def _g(x: float) -> str:
    return f"{x + 0.0:.6g}"


def _valued(e: Evaluation) -> tuple[float, float, float]:
    """EVSI, cost and ratio of a request ``voi`` valued (every one of its requests is)."""
    if e.evsi is None or e.cost is None or e.ratio is None:
        raise ValueError(f"{e.request.label()} was not valued")
    return e.evsi, e.cost, e.ratio


#: The file-name endings of whole influence diagrams ``voi`` reads: pyAgrum's BIFXML, Hugin's NET.
DIAGRAM_ENDINGS = (".bifxml", ".xml", ".net")


def _diagram_run(args: argparse.Namespace) -> int:
    """``voi FILE.bifxml|FILE.net``: EU of each option of the first decision, the EVPI, and every observable
    chance node's EVSI, with ratios and grants for those given a --cost."""
    from pathlib import Path

    from sensorplan.descriptions.errors import DescriptionError
    from sensorplan.descriptions.networks import MAX_NETWORK_BYTES
    from sensorplan.descriptions.source import read_source
    from sensorplan.influence.diagram_readers import DiagramError, read_diagram
    from sensorplan.influence.information import diagram_value, observable

    if len(args.files) != 1:
        raise BadInput("a diagram file is valued alone: give one .bifxml or .net file")
    for flag, given in (("--task", args.task), ("--request", args.request), ("--state", args.state),
                        ("--evidence", args.evidence), ("--likelihood", args.likelihood), ("--report", args.report),
                        ("--together", args.together)):
        if given:
            raise BadInput(f"{flag}: is for description files; a diagram file brings its own decisions and "
                           "utilities (give --cost NODE=C and --delta D)")
    path = args.files[0]
    source = read_source(path, MAX_NETWORK_BYTES)
    try:
        diagram = read_diagram(source.text, Path(path).suffix.lower(), path)
    except DiagramError as exc:
        raise DescriptionError.at(path, str(exc).removeprefix(f"{path}: ")) from None
    costs: dict[str, float] = {}
    for item in args.cost:
        node, sep, value = (part.strip() for part in item.rpartition("="))
        try:
            cost = float(value)
        except ValueError:
            cost = math.nan
        if not sep or not node or not (math.isfinite(cost) and cost > 0):
            raise BadInput(f"--cost {shown(item)}: expected NODE=C with a cost above 0, e.g. --cost "
                           f"{diagram.chance_variables[0]}=1")
        if node in costs:
            raise BadInput(f"--cost {node} is given twice")
        costs[node] = cost
    if args.delta is not None and not (math.isfinite(args.delta) and args.delta > 0):
        raise BadInput(f"--delta {args.delta!r}: Delta must be a number above 0 (eq. 4.3)")
    nodes = observable(diagram)
    for node in costs:
        if node not in nodes:
            close = nearest(node, diagram.chance_variables)
            raise BadInput(f"--cost {node}: not a chance node the first decision ({diagram.decisions[0].name}) could "
                           f"observe; those are {', '.join(nodes) or 'none'}"
                           + (f" (did you mean {close}?)" if close else ""))
    value = diagram_value(diagram, costs, args.delta)
    if args.json:
        print_json({"diagram": path, "decision": value.decision, "options": value.options, "meu": value.meu,
                    "evpi": value.evpi, "delta": value.delta,
                    "observations": [{"node": o.node, "evsi": o.evsi, "cost": o.cost, "ratio": o.ratio,
                                      "granted": o.granted} for o in value.observations]})
        return 0
    out = sys.stdout
    out.write(f"diagram {path}: {len(diagram.chance_variables)} chance nodes, decisions "
              f"{', '.join(d.name for d in diagram.decisions)}; MEU = {_g(value.meu)}\n\n")
    best = max(value.options, key=value.options.__getitem__)
    out.write(format_table((f"{value.decision}", "EU if always chosen", ""),
                           [(a, _g(u), "<- best" if a == best else "") for a, u in value.options.items()],
                           right=(1,)))
    out.write(f"the later decisions taken optimally; EVPI of every node {value.decision} could observe: "
              f"{_g(value.evpi)}\n\n")
    rows = [(o.node, _g(o.evsi), "" if o.cost is None else _g(o.cost), "" if o.ratio is None else _g(o.ratio),
             "" if o.granted is None else ("yes" if o.granted else "no")) for o in value.observations]
    out.write(format_table(("observed before " + value.decision, "EVSI", "cost", "ratio", "granted"), rows,
                           right=(1, 2, 3)))
    out.write("EVSI: the MEU with the node observed before the first decision, minus the MEU (eq. 4.2); ratio = "
              "EVSI / cost (eq. 4.4), granted when it beats --delta (eq. 4.3)\n")
    return 0


def run(args: argparse.Namespace) -> int:
    if args.files and any(f.lower().endswith(DIAGRAM_ENDINGS) for f in args.files):
        return _diagram_run(args)
    for flag, given in (("--cost", args.cost), ("--delta", args.delta is not None)):
        if given:
            raise BadInput(f"{flag}: is for a diagram file (.bifxml or .net); a task's costs are its sensors'")
    if not args.task:
        raise BadInput("--task NAME is required with description files (e.g. --task door_traverser)")
    return _task_run(args)


def _task_run(args: argparse.Namespace) -> int:
    from sensorplan.descriptions.compile import take_report
    from sensorplan.planner.voi import value_of_information

    descriptions = load_files(args)
    state, requests = task_inputs(args, descriptions)
    for text in args.report:
        model, sep, seen = text.partition("=")
        if not sep or not model.strip() or not seen.strip():
            raise BadInput(f"--report {shown(text)}: expected MODEL=REPORT, e.g. --report clock_watch=night_seen")
        state = take_report(descriptions, args.task, state, model.strip(), seen.strip())
    together = _together(args.together, [m.name for m in descriptions.models_for(descriptions.task(args.task))])
    report = value_of_information(descriptions, args.task, state, requests, args.semantics, together,
                                  GrantRule(args.grant_rule), args.engine)
    if args.json:
        print_json(report.to_json())
        return 0
    out = sys.stdout
    out.write(f"task {report.task}   semantics {report.semantics}   cost rule {report.cost_rule}   "
              f"Delta = {_g(report.delta)}   engine {report.engine}\n")
    if args.engine == "auto":
        out.write(f"auto chose {report.engine}: {report.engine_reason}\n")
    if report.findings:
        out.write(f"after the evidence and reports {listing(report.findings)}\n")
    beliefs = "; ".join(f"{v}" + (f" (depends on {', '.join(report.parents[v])})" if v in report.parents else "")
                        + ": " + ", ".join(f"P({z})={_g(report.priors[z])}" for z in s)
                        for v, s in report.variables.items())
    out.write(f"beliefs  {beliefs}\n\n")
    out.write(format_table(("actuator action", "EU(a)", ""),
                           [(a, _g(v), "<- acting now, EU(A_0) (eq. 3.4)" if a == report.action_uninformed else "")
                            for a, v in report.actions.items()], right=(1,)))
    how = "knowing them all before acting" if report.semantics == "joint" else "the sum of each one's on its own"
    out.write(f"EVPI of all variables ({how}): {_g(report.evpi)}\n\n")
    if report.models:
        out.write(format_table(("model", "module", "variable", "EVSI", "EU informed", "EU baseline"),
                               [(m.model, m.module, m.variable, _g(m.evsi), _g(m.eu_informed), _g(m.eu_baseline))
                                for m in report.models], right=(3, 4, 5)))
        if report.semantics == "paper":
            out.write("EU informed and EU baseline are over the model's own variable only (paper semantics, "
                      "fig. 4.4):\nthe baseline is EU(A_0) of that variable's utilities, not the EU(A_0) above; "
                      "EVSI = informed - baseline (eq. 4.2)\n")
        else:
            out.write("EU informed and EU baseline are over all the variables (joint semantics); "
                      "EVSI = informed - baseline (eq. 4.2)\n")
        out.write("\n")
    if report.together:
        out.write(format_table(("models together", "EVSI together", "sum of EVSIs", "redundancy"),
                               [(", ".join(t.models), _g(t.evsi), _g(t.sum_single), _g(t.redundancy))
                                for t in report.together], right=(1, 2, 3)))
        out.write("together: exact, joint semantics, the reports independent given the state (sec. 3.3); "
                  "redundancy = the sum\nof the models' own EVSIs minus their EVSI together (sec. 4.4.1)\n\n")
    if report.requests:
        joint = report.grant_rule == GrantRule.JOINT.value
        rows = [(r.request.label(), _g(cost), _g(evsi), _g(ratio), ">" if ratio > report.delta else "<=",
                 _g(report.delta), *([_g(r.marginal_ratio) if r.marginal_ratio is not None else "-"] * joint),
                 "yes" if r.granted else f"no ({r.reason})")
                for r, (evsi, cost, ratio) in zip(report.requests, map(_valued, report.requests))]
        out.write(format_table(("request", "cost", "EVSI", "ratio (4.4)", "", "Delta",
                                *(["marginal ratio"] * joint), "granted"), rows, right=(1, 2, 3, 6)))
        if joint:
            out.write("joint grant rule: requests are granted best marginal ratio first, the marginal ratio being "
                      "the joint EVSI\nthey add to those granted, per cost, while it beats Delta (sec. 4.4.1)\n")
        combined = "summed (eq. 4.4)" if report.cost_rule == "sum" else "the dearest one's (sec. 4.4.5)"
        out.write(f"cost: C(A_i), the costs of the sensors asked for, {combined}; ratio = EVSI / cost; a request is "
                  "granted\nwhen its ratio beats Delta, the minimum rate of return acting now is scored at in the "
                  "ratio criterion\n(eq. 4.3; not the expected utility of acting now above), and its sensors have "
                  "free tokens, best ratio first\n")
    else:
        out.write("no requests: give --request MODEL:SENSOR=SECONDS to cost and rank them\n")
    return 0
