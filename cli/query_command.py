"""``sensorplan query``: posterior marginals of a task's variables given evidence, and P(e)."""

from __future__ import annotations

import argparse
import os

from sensorplan.descriptions.errors import shown
from sensorplan.descriptions.suggestions import hint_for

from .common import add_engine, add_evidence, add_files, load_files, parse_evidence, parse_state
from .errors import BadInput
from .output import format_table, print_json


def register(commands: argparse._SubParsersAction) -> None:
    parser = commands.add_parser(
        "query", help="posterior marginals of a task's variables given evidence, and P(e)",
        description="Condition a task's world variables (its network, a network file's) on hard and virtual "
                    "evidence, and print each variable's posterior marginal and the probability of the evidence, "
                    "P(e), from the engine asked for.",
        epilog="Arguments that name an existing file, or end in .desc, are description files; the others are the "
               "variables to print (default: every variable).")
    add_files(parser)
    parser.add_argument("--task", required=True, metavar="NAME", help="the task whose variables to query")
    parser.add_argument("--state", action="append", default=[], metavar="KEY=VALUE",
                        help="a state variable the priors read, or a belief in a root's state; repeat for more")
    add_evidence(parser)
    add_engine(parser)
    parser.add_argument("--json", action="store_true", help="print one JSON document")
    parser.set_defaults(run=run, trailing="variables", variables=[])


def _files_and_variables(items: list[str]) -> tuple[list[str], list[str]]:
    """The positional arguments split: description files first (a path that exists, holds a separator or
    ends in .desc), then the variables asked for."""
    files: list[str] = []
    variables: list[str] = []
    for item in items:
        if not variables and (os.path.exists(item) or os.sep in item or item.endswith(".desc")):
            files.append(item)
        else:
            variables.append(item)
    return files, variables


def run(args: argparse.Namespace) -> int:
    from sensorplan.descriptions.compile import compile_task, evidence_probability, split_state
    from sensorplan.influence import engines

    args.files, asked = _files_and_variables(args.files)
    asked += args.variables
    descriptions = load_files(args)
    task = descriptions.task(args.task)
    grouping = descriptions.variables(task)
    if grouping.problems:
        from sensorplan.descriptions.errors import DescriptionError

        raise DescriptionError(grouping.problems)
    names = [v.name for v in grouping.variables]
    for name in asked:
        if name not in names:
            raise BadInput(f"task '{task.name}' has no variable {shown(name)}; "
                           + hint_for(name, names, "the variables are"))
    if len(set(asked)) != len(asked):
        raise BadInput("a variable is named twice")
    state = split_state(parse_state(args.state), descriptions, task)
    evidence = parse_evidence(args, grouping, task)
    p_e = evidence_probability(descriptions, task.name, state, evidence, args.engine)
    problem = compile_task(descriptions, task.name, state, (), args.engine).problem.with_findings(
        *(f for _, f in evidence))
    chosen = engines.choose(args.engine, problem)
    marginals = engines.beliefs(problem, chosen.engine)
    shown_names = asked or names
    by_name = {v.name: v for v in grouping.variables}
    if args.json:
        print_json({
            "task": task.name,
            "engine": chosen.engine.name,
            "engine_reason": chosen.reason,
            "evidence": [{"kind": given.value, "variable": f.variables[0],
                          "likelihood": dict(zip(by_name[f.variables[0]].labels, f.likelihood.tolist()))}
                         for given, f in evidence],
            "p_evidence": p_e,
            "marginals": {n: dict(zip(by_name[n].labels, marginals[n].tolist())) for n in shown_names},
        })
        return 0
    print(f"task {task.name}   engine {chosen.engine.name} ({chosen.reason})")
    print("evidence: " + (", ".join(f.name for _, f in evidence) if evidence else "none"))
    print(f"P(e) = {p_e:.10g}")
    print()
    rows = [(n, label, f"{p:.6f}") for n in shown_names for label, p in zip(by_name[n].labels, marginals[n].tolist())]
    print(format_table(("variable", "state", "P(state | e)"), rows, right=(2,)), end="")
    return 0
