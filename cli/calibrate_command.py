"""``sensorplan calibrate``: estimate a module's model in the pybullet world (sec. 9.1-9.2)."""

from __future__ import annotations

import argparse
import contextlib
import sys

from sensorplan.sim.bag.facts import BAG
from sensorplan.sim.facts import MODULES as DOOR_MODULES

from .common import runs, seed
from .output import format_table, print_json
from .outputs import open_output, output_file

#: The modules that can be calibrated (sensorplan.sim.calibrate.SPECS); pybullet is
#: imported only when one is.
MODULES = tuple(sorted(m.name for m in (*DOOR_MODULES, *BAG)))


def register(commands: argparse._SubParsersAction) -> None:
    parser = commands.add_parser(
        "calibrate", help="learn a module's P(report | world state, uncertainty) from runs in the pybullet world",
        description="Run a module many times in the pybullet world over door angles and start errors, and learn "
                    "P(report | world state, uncertainty bin) from those runs as 'sensorplan learn' learns any "
                    "task's (pgmpy's maximum-likelihood estimator, each entry with its 95%% interval), beside the "
                    "shipped model (modules.desc: tables B.1, C.1, D.1, read at each bin's middle); optionally "
                    "write the file that holds the module's model (the door library's modules.desc, or the bag's "
                    "bag_modules.desc) with the learned table in place of the model's.")
    parser.add_argument("module", choices=MODULES)
    parser.add_argument("--runs", type=runs, default=100, metavar="N", help="runs per uncertainty bin")
    parser.add_argument("--seed", type=seed, default=0)
    parser.add_argument("-o", "--output", type=output_file, metavar="FILE.desc",
                        help="write the file that holds the module's model with the learned table in place of the "
                             "model's")
    parser.add_argument("--json", action="store_true", help="print one JSON document")
    parser.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    with contextlib.ExitStack() as stack:
        # The output is checked, and its temporary file made, before the long calibration.
        temporary = stack.enter_context(open_output("-o", args.output)) if args.output else None
        from sensorplan.descriptions.loader import load_library
        from sensorplan.learning.written import module_file
        from sensorplan.sim.calibrate import calibrate

        cal = calibrate(args.module, args.runs, args.seed)
        if temporary is not None:
            _, text = module_file(load_library(cal.spec.library), cal.learned)
            temporary.write_text(text, encoding="utf-8")
    first = cal.spec.reports[0]
    edges = [f"<= {b:g} m" for b in cal.spec.bins]
    if args.json:
        print_json({"module": args.module, "model": cal.spec.model, "report": first, "runs": args.runs,
                    "method": cal.learned.method.value,
                    "rows": [{"bin": edges[r.bin], "state": r.state, "samples": r.runs, "p": r.seen,
                              "paper": r.shipped, "ci_95": None if r.interval is None else list(r.interval),
                              "learned": r.learned} for r in cal.rows()],
                    "angles": [{"beta": beta, "samples": n, "p": p} for beta, n, p in cal.angle_rows()]})
        return 0
    rows = [(edges[r.bin], r.state, r.runs, "-" if r.seen is None else f"{r.seen:.3f}",
             "-" if r.interval is None else f"[{r.interval[0]:.3f}, {r.interval[1]:.3f}]",
             "-" if r.shipped is None else f"{r.shipped:.3g}",
             "" if r.seen is None or r.shipped is None else f"{r.seen - r.shipped:+.3f}") for r in cal.rows()]
    sys.stdout.write(f"{cal.spec.model}: P({first} | world state, uncertainty) learned from {len(cal.runs)} runs\n")
    sys.stdout.write(format_table(("uncertainty", "world state", "runs", "sim", "95% interval", "shipped",
                                   "sim - shipped"), rows, right=(2, 3, 5, 6)))
    if cal.at_angles:
        state = cal.spec.states[0]
        sys.stdout.write(f"\nP({first} | {state}) at the closed doors of Table 7.2, uncertainty {edges[0]}:\n")
        sys.stdout.write(format_table(("beta (deg)", "runs", "sim", "shipped"),
                                      [(beta, n, "-" if p is None else f"{p:.3f}",
                                        f"{cal.shipped[(state, 0)]:.3g}") for beta, n, p in cal.angle_rows()],
                                      right=(1, 2, 3)))
    if args.output:
        door = cal.spec.library == "door"
        kept = "the door library's modules.desc" if door else "the bag's bag_modules.desc"
        sys.stdout.write(f"written to {args.output}: {kept} with {cal.spec.model}'s table learned (a report never "
                         "seen smoothed, Jeffreys)" + ("; its code runs with --trust" if door else "") + "\n")
    return 0
