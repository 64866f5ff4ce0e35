"""``sensorplan run``: any task, end to end, in its model world."""

from __future__ import annotations

import argparse
import contextlib
import sys

from sensorplan.planner.grant_rules import GrantRule

from .common import (add_engine, add_evidence, add_files, add_grant_rule, add_plugins, add_task, add_truth,
                     load_files, named_plugins, parse_modules, parse_truth, run_evidence, seed, task_requests,
                     world_spec_of, world_state)
from .cycles_output import write_run
from .lifelong_options import add_lifelong, learned_after, learning_json, lifelong_from_args, write_learning
from .errors import BadInput
from .output import print_json
from .outputs import open_output, output_file


def register(commands: argparse._SubParsersAction) -> None:
    parser = commands.add_parser(
        "run", help="run a task end to end in its model world: cycles, grants, reports, the action and its worth",
        description="Run a task once in its model world: the truth is given (--truth) or drawn from the task's "
                    "priors; each granted module's report is drawn from its own model under the truth. Prints "
                    "every cycle as 'door' does, then the truth, the utility the action realised, the sensing "
                    "cost, and the clairvoyant's action and utility. A module's requests are --request, or what "
                    "its models' 'asks' say.")
    add_files(parser)
    add_task(parser, beliefs=False, task_required=False)
    add_evidence(parser)
    add_truth(parser)
    parser.add_argument("--seed", type=seed, default=0, help="seed of the truth's and the reports' draws")
    parser.add_argument("--log", type=output_file, metavar="FILE", help="write every event as a JSON line to FILE")
    add_grant_rule(parser)
    add_engine(parser)
    add_plugins(parser)
    parser.add_argument("--doors", type=doors, metavar="N",
                        help=f"doors in a row, for a world that has them (corridor; 1 to {MAX_DOORS})")
    add_lifelong(parser)
    parser.add_argument("--json", action="store_true", help="print one JSON document")
    parser.set_defaults(run=run)


#: Doors a corridor may have (sensorplan.sim.corridor.MAX_DOORS, without importing pybullet's world).
MAX_DOORS = 100


def doors(text: str) -> int:
    """``--doors``: a whole number of doors, 1 to :data:`MAX_DOORS`."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text[:40]!r} is not a whole number of doors, e.g. --doors 5") from None
    if not 1 <= value <= MAX_DOORS:
        raise argparse.ArgumentTypeError(f"{value} doors: a corridor has 1 to {MAX_DOORS}")
    return value


def run(args: argparse.Namespace) -> int:
    from sensorplan.planner.control import PlannerConfig
    from sensorplan.planner.log import EventLog
    from sensorplan.sim.plugin_api import PluginFailed
    from sensorplan.sim.task_episode import run_task
    from sensorplan.sim.task_world import ImpossibleTruth

    spec = world_spec_of(args)
    if args.task is None:
        if spec.task is None:
            raise BadInput(f"--task is required: the world {args.world} runs no task of its own; give --task NAME")
        args.task = spec.task
    descriptions = load_files(args, spec.library)
    task = descriptions.task(args.task)
    state = world_state(args, descriptions, task, "run")
    truth = parse_truth(args.truth, descriptions, task)
    evidence = run_evidence(args, descriptions, task, state)
    requests = task_requests(args, descriptions, task)
    _, world, modules = named_plugins(args, parse_modules(args.module, task))
    lifelong = lifelong_from_args(args, descriptions, args.task, state)
    config = PlannerConfig(semantics=args.semantics, grant_rule=GrantRule(args.grant_rule), engine=args.engine)
    with contextlib.ExitStack() as stack:
        path = stack.enter_context(open_output("--log", args.log)) if args.log else None
        log = EventLog(path) if path else EventLog()
        try:
            episode = run_task(descriptions, args.task, requests, state, truth, args.seed, config, log, world,
                               modules, evidence, lifelong, {} if args.doors is None else {"doors": args.doors})
        except ImpossibleTruth as exc:
            raise BadInput(f"--truth: {exc}") from None
        except PluginFailed as exc:
            raise BadInput(str(exc)) from None
        finally:
            log.close()
    lifelong = learned_after(descriptions, args, lifelong, episode, evidence)
    if args.json:
        document = episode.to_json()
        if args.learn:
            document["learning"] = learning_json(lifelong)
        print_json(document)
        return 0
    out = sys.stdout
    shown_state = ", ".join(f"{k}={v:g}" for k, v in state.items())
    where = "its model world" if args.world == "model" else f"the world {args.world}"
    out.write(f"task {args.task} in {where}, seed {args.seed}"
              + (f", state {shown_state}" if shown_state else "")
              + (f"; requests {', '.join(r.label() for r in requests)}" if requests else
                 "; no requests (give --request, or say 'asks' in the models)" if args.world == "model" else
                 "; the world's modules make their own requests") + "\n")
    write_run(out, episode, lambda c: ", ".join(f"{k} = {v:.3g}" for k, v in c.state.items()))
    write_learning(out, lifelong, [args.learn_state] if args.learn_state else [])
    return 0
