"""``sensorplan check-module PLUGIN:NAME``: a module plug-in checked against the planner's protocol."""

from __future__ import annotations

import argparse
import sys

from .common import (add_files, add_plugins, add_task, load_files, named_plugins, parse_modules, seed,
                     task_requests, world_state)
from .errors import BadInput
from .output import print_json

#: Exit status of a module that breaks the protocol: the plug-in given is at fault.
EXIT_BREAKS_PROTOCOL = 2


def register(commands: argparse._SubParsersAction) -> None:
    parser = commands.add_parser(
        "check-module", help="check a module plug-in against the planner's protocol (as Gymnasium's env_checker)",
        description="Make the module plug-in PLUGIN stand for the task's module NAME in a world of the task "
                    "(default: its model world), drive it on the simulated clock through start, a grant preempted "
                    "at once, a grant left to work, rejections and stop, and check every message it sends against "
                    "the protocol and its models. Exit 0 when it conforms, 2 with every problem when it does not.")
    parser.add_argument("target", metavar="PLUGIN:NAME",
                        help="the module plug-in and the task's module it stands for, e.g. my_thermo:thermo")
    add_files(parser)
    add_task(parser, semantics=False, beliefs=False)
    add_plugins(parser)
    parser.add_argument("--seed", type=seed, default=0, help="seed of the world's draws")
    parser.add_argument("--json", action="store_true", help="print one JSON document")
    parser.set_defaults(run=run)


def parse_target(text: str) -> tuple[str, str]:
    """``PLUGIN:NAME`` as the plug-in's name and the task's module."""
    plugin, sep, name = (part.strip() for part in text.partition(":"))
    if not sep or not plugin or not name:
        raise BadInput(f"PLUGIN:NAME {text[:80]!r}: expected a module plug-in and the task's module it stands for, "
                       "e.g. my_thermo:thermo")
    return plugin, name


def run(args: argparse.Namespace) -> int:
    from sensorplan.planner.conformance import ModuleCheckError, check_module
    from sensorplan.sim.plugin_api import PluginFailed, WorldSetup

    plugin, name = parse_target(args.target)
    descriptions = load_files(args)
    task = descriptions.task(args.task)
    state = world_state(args, descriptions, task, "check-module", truth_flag=False)
    (module_name, plugin_name), = parse_modules([f"{name}={plugin}"], task).items()
    if args.module:
        raise BadInput("--module: check-module checks one plug-in, the one PLUGIN:NAME names")
    requests = task_requests(args, descriptions, task)
    plugins, world_factory, factories = named_plugins(args, {module_name: plugin_name})
    source = plugins.module(plugin_name).source
    problems: list[str] = []
    conformance = None
    world = None
    try:
        world = world_factory(WorldSetup(descriptions, args.task, tuple(requests), state, {}, args.seed,
                                         modules=factories))
        made = [m for m in world.modules() if getattr(m, "name", None) == module_name]
        if not made:
            problems.append(f"world {args.world!r} made no module named {module_name} from the plug-in")
        else:
            conformance = check_module(made[0], descriptions, args.task, world.variables())
    except ModuleCheckError as exc:
        problems = exc.problems
    except PluginFailed as exc:
        raise BadInput(str(exc)) from None
    finally:
        if world is not None:
            world.close()
    conforms = not problems
    if args.json:
        print_json({"plugin": plugin_name, "source": source, "module": module_name, "task": args.task,
                    "world": args.world, "conforms": conforms, "problems": problems,
                    "requests": [r.label() for r in conformance.requests] if conformance else [],
                    "reports": list(conformance.reports.values()) if conformance else []})
    else:
        out = sys.stdout if conforms else sys.stderr
        head = f"module plug-in {plugin_name} ({source}) as {module_name} of task {args.task}, world {args.world}"
        if conforms:
            assert conformance is not None
            out.write(f"{head}: conforms\n  requests: {', '.join(r.label() for r in conformance.requests)}\n"
                      f"  reports: {', '.join(conformance.reports.values()) or 'none'}\n")
        else:
            out.write(f"{head}: breaks the protocol\n" + "".join(f"  - {p}\n" for p in problems))
    return 0 if conforms else EXIT_BREAKS_PROTOCOL
