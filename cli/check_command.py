"""``sensorplan check``: parse and validate description files."""

from __future__ import annotations

import argparse
import sys

from sensorplan.descriptions.errors import DescriptionError

from .errors import FLAGS
from .output import print_json


def register(commands: argparse._SubParsersAction) -> None:
    parser = commands.add_parser(
        "check", help="parse and validate description files",
        description="Parse and validate sensor, task and module description files together; print what "
                    "they describe, or every problem as FILE:LINE:COL: message (exit status 2).")
    parser.add_argument("files", nargs="+", metavar="FILE", help="description files, checked as one set")
    parser.add_argument("--trust", action="store_true", help="run the Python code in these files")
    parser.add_argument("--json", action="store_true", help="print one JSON document")
    parser.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from sensorplan.descriptions.loader import load

    try:
        d = load(args.files, trust=args.trust)
    except DescriptionError as exc:
        if args.json:
            print_json({"ok": False, "problems": [
                {"where": where, "message": message}
                for where, message in (p.parts(FLAGS) for p in exc.problems)]})
            return 2
        raise
    notes = []
    if not d.tasks and d.models:
        notes.append("no task file given: world states of the models were not checked against any task")
    if d.tasks and not d.models:
        notes.append("no module file given: the tasks' modules were not checked against models")
    if args.json:
        print_json({
            "ok": True,
            "files": [f.path for f in d.files],
            "sensors": [{"name": s.name, "tokens": s.tokens, "cost": s.cost.source} for s in d.sensors.values()],
            "tasks": [{"name": t.name, "modules": list(t.module_names()), "actuator_actions": list(t.action_names()),
                       "world_states": list(t.state_names()), "cost_rule": t.cost_rule.value,
                       "extends": t.extends.text if t.extends is not None else None,
                       "variables": {v.name: list(v.states) for v in d.variables(t).variables}}
                      for t in d.tasks.values()],
            "models": [{"name": m.name, "reports": list(m.report_names()), "world_states": list(m.state_names())}
                       for m in d.models.values()],
            "notes": notes,
        })
        return 0
    for f in d.files:
        parts = [f"{len(f.sensors)} sensor{'s' * (len(f.sensors) != 1)}" if f.sensors else "",
                 f"{len(f.tasks)} task{'s' * (len(f.tasks) != 1)}" if f.tasks else "",
                 f"{len(f.models)} model{'s' * (len(f.models) != 1)}" if f.models else ""]
        print(f"{f.path}: ok ({', '.join(p for p in parts if p)})")
    for t in d.tasks.values():
        groups = "; ".join(f"{v.name} = {{{', '.join(v.labels)}}}" for v in d.variables(t).variables)
        based = f" (extends {t.extends.text})" if t.extends is not None else ""
        print(f"task {t.name}{based}: variables {groups}; cost rule {t.cost_rule.value}")
    for note in notes:
        print(f"note: {note}", file=sys.stderr)
    return 0
