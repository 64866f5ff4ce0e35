"""``sensorplan door``: one door scenario, cycle by cycle."""

from __future__ import annotations

import argparse
import contextlib
import asyncio
import sys
from pathlib import Path

from sensorplan.influence.choices import SEMANTICS
from sensorplan.planner.grant_rules import GrantRule
from sensorplan.sim.facts import UNCERTAINTY, check_beta
from sensorplan.sim.worlds import WORLDS


from .common import add_engine, add_grant_rule, add_plugins, module_plugins, parse_modules, seed
from .cycles_output import write_run
from .lifelong_options import add_lifelong, learned_after, learning_json, lifelong_from_args, write_learning
from .errors import BadInput
from .output import print_json
from .outputs import open_output, output_file



def register(commands: argparse._SubParsersAction) -> None:
    parser = commands.add_parser(
        "door", help="drive through a door: the sensor planner's cycles, grants, reports and the action",
        description="Drive from room A to the door, then run the door_traverser task with the finder, the beta "
                    "estimator and the pinger until the robot goes through or aborts: 'run' of the door library's "
                    "task in a door world (door-model or door-sim) with its door at --beta, printed and scored "
                    "as 'run' does. Uncertainty levels: "
                    + ", ".join(f"{k} = {v:g} m" for k, v in UNCERTAINTY.items()) + ", or a number of metres.")
    parser.add_argument("--beta", required=True, type=float, metavar="DEGREES", help="the door's angle")
    parser.add_argument("--uncertainty", required=True, metavar="small|medium|large|METRES",
                        help="positional uncertainty on arrival at the door")
    parser.add_argument("--world", choices=WORLDS, default="model",
                        help="the rule-based model world (default) or the pybullet world")
    parser.add_argument("--seed", type=seed, default=0, help="seed of the world's noise")
    parser.add_argument("--log", type=output_file, metavar="FILE", help="write every event as a JSON line to FILE")
    parser.add_argument("--snapshot", type=output_file, metavar="FILE.png",
                        help="with --world sim: draw the scene from above at the end of the task")
    parser.add_argument("--camera", type=output_file, metavar="FILE.png",
                        help="with --world sim: save the robot's camera view at the end of the task")
    parser.add_argument("--semantics", choices=SEMANTICS, default=None,
                        help="value a report in joint or paper semantics (default: as the door library declares, "
                             "paper)")
    add_grant_rule(parser)
    add_engine(parser)
    add_plugins(parser, world=False)
    add_lifelong(parser)
    parser.add_argument("--json", action="store_true", help="print one JSON document")
    parser.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from sensorplan.descriptions.loader import load_library
    from sensorplan.planner.control import PlannerConfig
    from sensorplan.planner.log import EventLog
    from sensorplan.sim.door import door_episode, model_world_state, parse_uncertainty
    from sensorplan.sim.facts import TASK
    from sensorplan.sim.plugin_api import PluginFailed

    try:
        check_beta(args.beta)
    except ValueError as exc:
        raise BadInput(f"--beta {args.beta:g}: {exc}") from None
    try:
        uncertainty = parse_uncertainty(args.uncertainty)
    except ValueError as exc:
        raise BadInput(f"--{exc}") from None
    for option, value in (("--snapshot", args.snapshot), ("--camera", args.camera)):
        if value is None:
            continue
        if args.world != "sim":
            raise BadInput(f"{option}: pictures are of the pybullet world; add --world sim")
        if Path(value).suffix.lower() != ".png" or not Path(value).parent.exists():
            raise BadInput(f"{option} {value}: give a .png file in an existing folder")
    descriptions = load_library("door")
    modules = module_plugins(args, parse_modules(args.module, descriptions.task(TASK)))
    lifelong = lifelong_from_args(args, descriptions, TASK, model_world_state(uncertainty))

    with contextlib.ExitStack() as stack:
        # Every output is checked, and its temporary file made, before the episode runs.
        files = {flag: stack.enter_context(open_output(flag, value))
                 for flag, value in (("--log", args.log), ("--snapshot", args.snapshot), ("--camera", args.camera))
                 if value}

        drawn = {}

        def pictures(world, modules) -> None:  # drawn while the world is open, titled once the run is scored
            from sensorplan.sim.modules.purposive import SimFinder
            from sensorplan.sim.pictures import camera_figure, scene_figure

            if "--snapshot" in files:
                finder = next(m for m in modules if isinstance(m, SimFinder))
                drawn["--snapshot"] = scene_figure(world, door_map=finder.door_map)
            if "--camera" in files:
                drawn["--camera"] = camera_figure(world)

        log = EventLog(files["--log"]) if "--log" in files else EventLog()
        try:
            episode = asyncio.run(door_episode(args.beta, uncertainty, args.world, args.seed, log,
                                               descriptions=descriptions,
                                               config=PlannerConfig(semantics=args.semantics,
                                                                    grant_rule=GrantRule(args.grant_rule),
                                                                    engine=args.engine),
                                               at_end=pictures if (args.snapshot or args.camera) else None,
                                               modules=modules, lifelong=lifelong))
        except PluginFailed as exc:
            raise BadInput(str(exc)) from None
        finally:
            log.close()
        if "--snapshot" in drawn:
            from sensorplan.sim.pictures import scene_title, title_scene

            title_scene(drawn["--snapshot"], scene_title(args.beta, uncertainty, episode.result.actions,
                                                         episode.result.actuator_action, episode.exit))
        for flag, figure in drawn.items():
            figure.savefig(files[flag], dpi=110 if flag == "--snapshot" else 100)
    lifelong = learned_after(descriptions, args, lifelong, episode.run)
    if args.json:
        document = episode.to_json()
        if args.learn:
            document["learning"] = learning_json(lifelong)
        print_json(document)
        return 0
    out = sys.stdout
    out.write(f"door at beta = {episode.beta:g} deg, positional uncertainty {episode.uncertainty:g} m, "
              f"{episode.world} world\n")
    write_run(out, episode.run, lambda c: f"uncertainty = {c.state.get('uncertainty', float('nan')):.3g} m")
    write_learning(out, lifelong, [args.learn_state] if args.learn_state else [])
    return 0
