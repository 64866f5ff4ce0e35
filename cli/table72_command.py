"""``sensorplan table72``: the nine experiment types of Table 7.2 beside the paper's rows."""

from __future__ import annotations

import argparse
import sys

from sensorplan.planner.grant_rules import GrantRule
from sensorplan.sim.worlds import WORLDS

from .common import add_engine, add_grant_rule, runs, seed
from .output import format_table, print_json


def register(commands: argparse._SubParsersAction) -> None:
    parser = commands.add_parser(
        "table72", help="reproduce Table 7.2: the nine door experiments beside the paper's rows",
        description="Run the nine experiment types of Table 7.2 (beta 5, 45, 90 degrees; small, medium, large "
                    "uncertainty) and show the modules granted and the actuator action beside the paper's.")
    parser.add_argument("--world", choices=WORLDS, default="model")
    parser.add_argument("--runs", type=runs, default=1, metavar="N", help="runs per row (seeds SEED, SEED+1, ...)")
    parser.add_argument("--seed", type=seed, default=0)
    add_grant_rule(parser)
    add_engine(parser)
    parser.add_argument("--json", action="store_true", help="print one JSON document")
    parser.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from sensorplan.descriptions.compile import State, compile_task
    from sensorplan.descriptions.loader import load_library
    from sensorplan.influence import engines
    from sensorplan.planner.control import PlannerConfig
    from sensorplan.sim.door import table72

    rows = table72(args.world, args.runs, args.seed,
                   config=PlannerConfig(grant_rule=GrantRule(args.grant_rule), engine=args.engine))
    used = engines.choose(args.engine, compile_task(load_library("door"), "door_traverser",
                                                    State({"uncertainty": 0.18, "heading_uncertainty": 2.0})).problem).engine
    if args.json:
        doc = {"world": args.world, "runs": args.runs, "seed": args.seed, "engine": used.name, "rows": []}
        for r in rows:
            sequence, action = r.most_frequent
            doc["rows"].append({
                "type": r.type, "beta": r.beta, "uncertainty": r.uncertainty,
                "paper": {"actions": list(r.paper_actions), "actuator_action": r.paper_action},
                "actions": list(sequence), "actuator_action": action,
                "sequences": {",".join(s): n for s, n in r.sequences.items()},
                "actuator_actions": dict(r.actuator_actions),
                "match": r.match,
                "paper_sequence_fraction": r.paper_sequence_runs / r.runs,
                "right_action": r.right_action,
                "right_action_fraction": r.right_action_runs / r.runs,
            })
        doc["matches"] = sum(r.match for r in rows)
        doc["right_actions"] = sum(r.right_action_runs for r in rows)
        print_json(doc)
        return 0
    table = []
    for r in rows:
        sequence, action = r.most_frequent
        counts = "" if args.runs == 1 else f"  ({r.sequences[sequence]}/{args.runs})"
        table.append((r.type, f"{r.beta:g}", r.uncertainty, ", ".join(r.paper_actions), r.paper_action,
                      ", ".join(sequence) + counts, action, "yes" if r.match else "NO",
                      f"{r.paper_sequence_runs}/{r.runs}", f"{r.right_action_runs}/{r.runs}"))
    sys.stdout.write(format_table(("type", "beta", "uncertainty", "paper: actions", "action", "ours: actions",
                                   "action", "match", "paper's sequence", "right action"), table,
                                  right=(0, 1, 8, 9)))
    total = sum(r.runs for r in rows)
    sys.stdout.write(f"{sum(r.match for r in rows)} of {len(rows)} rows match ({args.world} world, {used.name} engine); the "
                     f"paper's "
                     f"sequence in {sum(r.paper_sequence_runs for r in rows)} of {total} runs, the right actuator "
                     f"action (go if and only if beta >= 60) in {sum(r.right_action_runs for r in rows)}\n")
    return 0
