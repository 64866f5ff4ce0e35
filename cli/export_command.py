"""``sensorplan export``: the compiled diagram of a task in a state, for other tools."""

from __future__ import annotations

import argparse
from pathlib import Path

from sensorplan.descriptions.errors import shown
from sensorplan.influence.diagram_io import FORMATS, SUFFIXES, diagram_text  # pgmpy only when writing

from .common import add_files, add_task, compile_from_args
from .errors import BadInput
from .outputs import check_output, emit, output_file


def register(commands: argparse._SubParsersAction) -> None:
    parser = commands.add_parser(
        "export", help="write the compiled influence diagram (BN formats, or the whole diagram)",
        description="Compile a task in a state and write its influence diagram: the chance part in pgmpy's "
                    "formats (xmlbif, bif, xdsl, net), or the whole diagram with decisions and utilities as "
                    "pyAgrum BIFXML (id-bifxml) or Hugin NET (id-net).  There is one report node per module "
                    "model of the task; the actuator decision observes the reports of the --request'ed models.")
    add_files(parser)
    add_task(parser, semantics=False)
    parser.add_argument("--format", choices=FORMATS, required=True, help="output format")
    parser.add_argument("-o", "--output", type=output_file, metavar="FILE", help="write to FILE instead of stdout")
    parser.set_defaults(run=run)


def _own_names(problem):
    """``problem`` with every state by its own name (``yes``, not ``smoke=yes``), as the tools that read the
    export name them: a state is qualified only within a task, where two variables share a name."""
    from dataclasses import replace

    from sensorplan.descriptions.variables import own_name
    from sensorplan.influence.chance import ChanceVariable

    variables = tuple(ChanceVariable(v.name, tuple(own_name(v.name, z) for z in v.states), v.parents, v.cpt)
                      for v in problem.variables)
    return replace(problem, variables=variables)


def run(args: argparse.Namespace) -> int:
    from sensorplan.descriptions.compile import model_action
    from sensorplan.influence.sensing import to_influence_diagram

    if args.output:
        check_output("-o", args.output)
        endings = SUFFIXES[args.format]
        path = Path(args.output)
        if path.suffix.lower() not in endings:
            raise BadInput(f"-o {shown(args.output)}: the readers of {args.format} want a file ending in "
                           f"{' or '.join(endings)}; e.g. -o {shown(str(path.with_suffix(endings[0])))}")
    descriptions, compiled, state, requests = compile_from_args(args)
    task = descriptions.task(args.task)
    reports = tuple(model_action(descriptions, compiled, m.name, state) for m in descriptions.models_for(task))
    problem = _own_names(compiled.problem.with_sensing(reports))
    observed = list(dict.fromkeys(r.model for r in requests))
    diagram = to_influence_diagram(problem, observed)
    text = diagram_text(diagram, args.format, name=args.task)
    emit(text, args.output)
    return 0
