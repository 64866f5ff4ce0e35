"""``sensorplan door``: one door scenario, cycle by cycle."""

from __future__ import annotations

import argparse
import contextlib
import asyncio
import sys
from pathlib import Path

from sensorplan.planner.grant_rules import GrantRule
from sensorplan.sim.facts import UNCERTAINTY, check_beta
from sensorplan.sim.worlds import WORLDS


from .common import add_engine, add_grant_rule, seed
from .errors import BadInput
from .output import format_table, print_json
from .outputs import open_output



def register(commands: argparse._SubParsersAction) -> None:
    parser = commands.add_parser(
        "door", help="drive through a door: the sensor planner's cycles, grants, reports and the action",
        description="Drive from room A to the door, then run the door_traverser task with the finder, the beta "
                    "estimator and the pinger until the robot goes through or aborts. Uncertainty levels: "
                    + ", ".join(f"{k} = {v:g} m" for k, v in UNCERTAINTY.items()) + ", or a number of metres.")
    parser.add_argument("--beta", required=True, type=float, metavar="DEGREES", help="the door's angle")
    parser.add_argument("--uncertainty", required=True, metavar="small|medium|large|METRES",
                        help="positional uncertainty on arrival at the door")
    parser.add_argument("--world", choices=WORLDS, default="model",
                        help="the rule-based model world (default) or the pybullet world")
    parser.add_argument("--seed", type=seed, default=0, help="seed of the world's noise")
    parser.add_argument("--log", metavar="FILE", help="write every event as a JSON line to FILE")
    parser.add_argument("--snapshot", metavar="FILE.png",
                        help="with --world sim: draw the scene from above at the end of the task")
    parser.add_argument("--camera", metavar="FILE.png",
                        help="with --world sim: save the robot's camera view at the end of the task")
    add_grant_rule(parser)
    add_engine(parser)
    parser.add_argument("--json", action="store_true", help="print one JSON document")
    parser.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from sensorplan.planner.control import PlannerConfig, TaskEnd
    from sensorplan.planner.log import EventLog
    from sensorplan.sim.door import door_episode, parse_uncertainty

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

    with contextlib.ExitStack() as stack:
        # Every output is checked, and its temporary file made, before the episode runs.
        files = {flag: stack.enter_context(open_output(flag, value))
                 for flag, value in (("--log", args.log), ("--snapshot", args.snapshot), ("--camera", args.camera))
                 if value}

        def pictures(world, modules) -> None:
            from sensorplan.sim.modules.purposive import SimFinder
            from sensorplan.sim.pictures import camera_image, snapshot

            if "--snapshot" in files:
                finder = next(m for m in modules if isinstance(m, SimFinder))
                snapshot(world, files["--snapshot"], door_map=finder.door_map)
            if "--camera" in files:
                camera_image(world, files["--camera"])

        log = EventLog(files["--log"]) if "--log" in files else EventLog()
        try:
            episode = asyncio.run(door_episode(args.beta, uncertainty, args.world, args.seed, log,
                                               config=PlannerConfig(grant_rule=GrantRule(args.grant_rule),
                                                                   engine=args.engine),
                                               at_end=pictures if (args.snapshot or args.camera) else None))
        finally:
            log.close()
    if args.json:
        print_json(episode.to_json())
        return 0
    out = sys.stdout
    out.write(f"door at beta = {episode.beta:g} deg, positional uncertainty {episode.uncertainty:g} m, "
              f"{episode.world} world\n")
    motion = log.of("motion")
    if motion:
        out.write(f"go-to-door: {motion[0]['distance']:g} m driven, uncertainty now {motion[0]['uncertainty']:.3g} m\n")
    for c in episode.result.cycles:
        beliefs = ", ".join(f"P({z})={p:.3g}" for z, p in c.beliefs.items())
        out.write(f"\ncycle {c.index}  t = {c.t:.2f} s  Delta = {c.delta:g}  uncertainty = "
                  f"{c.state.get('uncertainty', float('nan')):.3g} m  engine {c.engine}\n"
                  f"  beliefs: {beliefs}\n")
        rows = [(e.module or "", e.request.model, "+".join(f"{s}={t:g}" for s, t in e.request.times.items()),
                 *((f"{e.cost:g}", f"{e.evsi:.4g}", f"{e.ratio:.4g}", ">" if e.ratio > c.delta else "<=")
                   if e.ratio is not None and e.cost is not None and e.evsi is not None else ("", "", "", "")),
                 ("yes" if e.granted else f"no ({e.reason})") + (" (running)" if e.running else ""))
                for e in c.evaluations]
        if rows:
            table = format_table(("module", "model", "sensors", "cost", "EVSI", "ratio", "", "granted"), rows,
                                 right=(3, 4, 5))
            out.write("".join(f"  {line}\n" for line in table.splitlines()))
        else:
            out.write("  no requests\n")
        for r in c.reports:
            after = ", ".join(f"P({z})={p:.3g}" for z, p in r.beliefs.items())
            change = f"; state {r.changes}" if r.changes else ""
            out.write(f"  -> {r.module} reports {r.report}{change}: {after}\n")
    out.write(f"\n{LEGEND}")
    result = episode.result
    eu = ", ".join(f"EU({a})={v:.4g}" for a, v in result.action_values.items())
    why = {TaskEnd.A0: "acting now beats every request", TaskEnd.TIME_LIMIT: "the task's time limit is up",
           TaskEnd.CYCLE: "the same grants came round again (cycle)"}[result.end]
    out.write(f"\n{why}: {result.actuator_action} ({eu})\n")
    out.write(f"actions: {', '.join(result.actions) or 'none'}; sensing time {result.sensing_time:.2f} s; "
              f"ended in {episode.exit}\n")
    return 0


#: What the cycle tables' columns mean, printed under them.
LEGEND = """\
legend: cost is C(A_i), the seconds asked for through each sensor's cost function (eq. 4.4); EVSI is
the request's value in the semantics asked for (eq. 4.2); ratio = EVSI / cost, and > or <= compares it
with Delta, the minimum rate of return that acting now is scored at in the ratio criterion (eq. 4.3), not
the expected utility of acting now. A request is granted when its ratio beats Delta and its sensors have free
tokens, best ratio first; "running" marks a granted request re-valued at its remaining time (sec. 5.4).
"""
