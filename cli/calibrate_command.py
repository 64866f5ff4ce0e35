"""``sensorplan calibrate``: estimate a module's model in the pybullet world (sec. 9.1-9.2)."""

from __future__ import annotations

import argparse
import contextlib
import sys

from sensorplan.sim.facts import MODULES as DOOR_MODULES

from .common import runs, seed
from .output import format_table, print_json
from .outputs import open_output, output_file

#: The modules that can be calibrated (sensorplan.sim.calibrate.SPECS); pybullet is
#: imported only when one is.
MODULES = tuple(sorted(m.name for m in DOOR_MODULES))


def register(commands: argparse._SubParsersAction) -> None:
    parser = commands.add_parser(
        "calibrate", help="estimate a module's P(report | world state, uncertainty) in the pybullet world",
        description="Run a module many times in the pybullet world over door angles and start errors, estimate "
                    "P(report | world state, uncertainty bin) with pgmpy's maximum-likelihood estimator, show it "
                    "beside the shipped model (modules.desc: tables B.1, C.1, D.1, read at each bin's middle), and "
                    "optionally write it as a module description.")
    parser.add_argument("module", choices=MODULES)
    parser.add_argument("--runs", type=runs, default=100, metavar="N", help="runs per uncertainty bin")
    parser.add_argument("--seed", type=seed, default=0)
    parser.add_argument("-o", "--output", type=output_file, metavar="FILE.desc", help="write the calibrated module description")
    parser.add_argument("--json", action="store_true", help="print one JSON document")
    parser.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    with contextlib.ExitStack() as stack:
        # The output is checked, and its temporary file made, before the long calibration.
        temporary = stack.enter_context(open_output("-o", args.output)) if args.output else None
        from sensorplan.sim.calibrate import calibrate, description

        cal = calibrate(args.module, args.runs, args.seed)
        if temporary is not None:
            temporary.write_text(description(cal), encoding="utf-8")
    first = cal.spec.reports[0]
    edges = [f"<= {b:g} m" for b in cal.spec.bins]
    if args.json:
        print_json({"module": args.module, "model": cal.spec.model, "report": first, "runs": args.runs,
                    "rows": [{"bin": edges[b], "state": z, "samples": n, "p": p, "paper": q}
                             for b, z, n, p, q in cal.rows()],
                    "angles": [{"beta": beta, "samples": n, "p": p} for beta, n, p in cal.angle_rows()]})
        return 0
    rows = [(edges[b], z, n, "-" if p is None else f"{p:.3f}", "-" if q is None else f"{q:.3g}",
             "" if p is None or q is None else f"{p - q:+.3f}") for b, z, n, p, q in cal.rows()]
    sys.stdout.write(f"{cal.spec.model}: P({first} | world state, uncertainty) from {len(cal.samples)} runs\n")
    sys.stdout.write(format_table(("uncertainty", "world state", "runs", "sim", "shipped", "sim - shipped"), rows,
                                  right=(2, 3, 4, 5)))
    if cal.at_angles:
        state = cal.spec.states[0]
        sys.stdout.write(f"\nP({first} | {state}) at the closed doors of Table 7.2, uncertainty {edges[0]}:\n")
        sys.stdout.write(format_table(("beta (deg)", "runs", "sim", "shipped"),
                                      [(beta, n, "-" if p is None else f"{p:.3f}",
                                        f"{cal.shipped[(state, 0)]:.3g}") for beta, n, p in cal.angle_rows()],
                                      right=(1, 2, 3)))
    if args.output:
        sys.stdout.write(f"written to {args.output}\n")
    return 0
