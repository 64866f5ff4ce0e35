"""``sensorplan run``: any task, end to end, in its model world."""

from __future__ import annotations

import argparse
import contextlib
import difflib
import sys
from collections.abc import Sequence
from typing import TYPE_CHECKING

from sensorplan.descriptions.errors import shown
from sensorplan.planner.grant_rules import GrantRule

from .common import add_engine, add_files, add_grant_rule, add_task, load_files, parse_request, parse_state, seed
from .cycles_output import write_cycles, write_ending
from .errors import BadInput
from .output import print_json
from .outputs import open_output

if TYPE_CHECKING:
    from sensorplan.descriptions.loader import Descriptions
    from sensorplan.descriptions.model import Request, Task


def register(commands: argparse._SubParsersAction) -> None:
    parser = commands.add_parser(
        "run", help="run a task end to end in its model world: cycles, grants, reports, the action and its worth",
        description="Run a task once in its model world: the truth is given (--truth) or drawn from the task's "
                    "priors; each granted module's report is drawn from its own model under the truth. Prints "
                    "every cycle as 'door' does, then the truth, the utility the action realised, the sensing "
                    "cost, and the clairvoyant's action and utility. A module's requests are --request, or what "
                    "its models' 'asks' say.")
    add_files(parser)
    add_task(parser, beliefs=False)
    parser.add_argument("--truth", action="append", default=[], metavar="VAR=STATE",
                        help="the true state of a world variable, e.g. mood=mood_good; repeat for more; the "
                             "others are drawn from the task's network given these")
    parser.add_argument("--seed", type=seed, default=0, help="seed of the truth's and the reports' draws")
    parser.add_argument("--log", metavar="FILE", help="write every event as a JSON line to FILE")
    add_grant_rule(parser)
    add_engine(parser)
    parser.add_argument("--json", action="store_true", help="print one JSON document")
    parser.set_defaults(run=run)


def parse_truth(items: Sequence[str], descriptions: "Descriptions", task: "Task") -> dict[str, str]:
    """``VAR=STATE`` items as the states of the task's variables, each named once, with suggestions."""
    grouping = descriptions.variables(task)
    states = {v.name: v.states for v in grouping.variables}
    out: dict[str, str] = {}
    for item in items:
        name, sep, state = (part.strip() for part in item.partition("="))
        if not sep or not name or not state:
            example = next(iter(states.items()), ("VAR", ("STATE",)))
            raise BadInput(f"--truth {shown(item)}: expected VAR=STATE, e.g. --truth {example[0]}={example[1][0]}")
        if name not in states:
            close = difflib.get_close_matches(name, list(states), n=1)
            if name in grouping.by_state:
                owner = grouping.variable_of(name).name
                hint = f"{name} is a state of {owner}: --truth {owner}={name}"
            elif close:
                hint = f"did you mean {close[0]}?"
            else:
                hint = f"the variables are {', '.join(states)}"
            raise BadInput(f"--truth {shown(item)}: task '{task.name}' has no variable {shown(name)}; {hint}")
        if state not in states[name]:
            close = difflib.get_close_matches(state, list(states[name]), n=1)
            hint = f"did you mean {close[0]}?" if close else f"its states are {', '.join(states[name])}"
            raise BadInput(f"--truth {shown(item)}: {shown(state)} is not a state of {name}; {hint}")
        if name in out:
            raise BadInput(f"--truth {name} is given twice")
        out[name] = state
    return out


def _requests(args: argparse.Namespace, descriptions: "Descriptions", task: "Task") -> list["Request"]:
    """``--request``s, or the task's models' declared ones; a model asked for twice is refused."""
    if args.request:
        requests = [parse_request(r) for r in args.request]
    else:
        requests = [r for m in descriptions.models_for(task) if (r := m.default_request()) is not None]
    seen: set[str] = set()
    for r in requests:
        if r.model in seen:
            raise BadInput(f"--request {r.label()}: model {r.model} is asked for twice; a module makes one "
                           "request per model")
        seen.add(r.model)
    return requests


def run(args: argparse.Namespace) -> int:
    from sensorplan.descriptions.compile import split_state
    from sensorplan.planner.control import PlannerConfig
    from sensorplan.planner.log import EventLog
    from sensorplan.sim.task_episode import run_task
    from sensorplan.sim.task_world import ImpossibleTruth

    descriptions = load_files(args)
    task = descriptions.task(args.task)
    given = split_state(parse_state(args.state), descriptions, task)
    if given.beliefs:
        name = next(iter(given.beliefs))
        raise BadInput(f"--state {name}: a belief in a world state; run draws the truth from the task's priors "
                       f"(fix some with --truth, or change the priors in the task)")
    state = dict(given.variables)
    truth = parse_truth(args.truth, descriptions, task)
    requests = _requests(args, descriptions, task)
    config = PlannerConfig(semantics=args.semantics, grant_rule=GrantRule(args.grant_rule), engine=args.engine)
    with contextlib.ExitStack() as stack:
        path = stack.enter_context(open_output("--log", args.log)) if args.log else None
        log = EventLog(path) if path else EventLog()
        try:
            episode = run_task(descriptions, args.task, requests, state, truth, args.seed, config, log)
        except ImpossibleTruth as exc:
            raise BadInput(f"--truth: {exc}") from None
        finally:
            log.close()
    if args.json:
        print_json(episode.to_json())
        return 0
    out = sys.stdout
    shown_state = ", ".join(f"{k}={v:g}" for k, v in state.items())
    out.write(f"task {args.task} in its model world, seed {args.seed}"
              + (f", state {shown_state}" if shown_state else "")
              + (f"; requests {', '.join(r.label() for r in requests)}" if requests else
                 "; no requests (give --request, or say 'asks' in the models)") + "\n")
    write_cycles(out, episode.result.cycles, lambda c: ", ".join(f"{k} = {v:.3g}" for k, v in c.state.items()))
    result = episode.result
    write_ending(out, result)
    truth_text = ", ".join(f"{v}={s}" for v, s in episode.truth.states.items())
    out.write(f"actions: {', '.join(result.actions) or 'none'}; sensing time {result.sensing_time:.2f} s, "
              f"cost {episode.sensing_cost:g}\n")
    out.write(f"truth: {truth_text}\n")
    out.write(f"utility realised: U({result.actuator_action}) = {episode.utility:.6g}; less Delta x cost: "
              f"{episode.utility - episode.delta * episode.sensing_cost:.6g}\n")
    out.write(f"clairvoyant: {episode.clairvoyant_action}, U = {episode.clairvoyant_utility:.6g} ("
              + ("the action taken is as good" if episode.right else "better than the action taken") + ")\n")
    return 0
