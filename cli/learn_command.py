"""``sensorplan learn``: a task's module models learned from its runs (sec. 9.1-9.2)."""

from __future__ import annotations

import argparse
import contextlib
import sys
from pathlib import Path

from .common import add_files, load_files
from .lifelong_options import bins, strength
from .errors import BadInput
from .output import format_table, print_json
from .outputs import open_output, output_file

METHODS = ("mle", "bayes", "em")


def register(commands: argparse._SubParsersAction) -> None:
    parser = commands.add_parser(
        "learn", help="learn a task's module models P(report | world state, state bins) from its runs",
        description="Count each model's reports per true world state (and per bin of the state variables given "
                    "--bins) in a task study's rows or in 'sensorplan run --log' logs, and estimate each table with "
                    "pgmpy: maximum likelihood (mle), a Dirichlet prior centred on the current table (bayes), or "
                    "EM when the truth is hidden (em: only the reports, and what the outcome revealed: the action "
                    "and the utility it realised). Prints each entry with its 95%% credible interval and count, "
                    "and optionally writes the module description file with the learned tables.")
    add_files(parser)
    parser.add_argument("--task", required=True, metavar="NAME", help="the task whose models to learn")
    parser.add_argument("--from", dest="sources", required=True, nargs="+", metavar="DIR|LOG",
                        help="a task study's folder, or logs written by 'sensorplan run --log'")
    parser.add_argument("--method", choices=METHODS, default="mle",
                        help="mle (the default), bayes (a Dirichlet prior on the current table) or em (the truth "
                             "hidden)")
    parser.add_argument("--prior-strength", type=strength, default=None, metavar="K",
                        help="bayes: the prior's equivalent sample size (default 10)")
    parser.add_argument("--bins", type=bins, action="append", default=[], metavar="VAR=EDGES",
                        help="learn a table per bin of a state variable, e.g. uncertainty=0.2,0.6; repeat for more")
    parser.add_argument("--model", action="append", default=[], metavar="NAME",
                        help="learn this model (default: every model of the task that reported); repeat")
    parser.add_argument("-o", "--output", type=output_file, metavar="FILE.desc",
                        help="write the module description file with the learned tables")
    parser.add_argument("--json", action="store_true", help="print one JSON document")
    parser.set_defaults(run=run)


def _runs(sources: list[str]):
    from sensorplan.learning.logs import log_runs
    from sensorplan.sim.study.runs import study_runs
    from sensorplan.sim.study.store import StudyMismatch

    if any(not s.strip() for s in sources):
        raise BadInput("--from '': give a task study's folder, or logs written by 'sensorplan run --log'")
    folders = [s for s in sources if Path(s).is_dir()]
    if folders and len(sources) > 1:
        raise BadInput(f"--from: give one study folder, or logs; not {folders[0]} with other paths")
    try:
        return study_runs(folders[0]) if folders else log_runs(sources)
    except StudyMismatch as exc:
        raise BadInput(f"--from: {exc}") from None


def run(args: argparse.Namespace) -> int:
    from sensorplan.learning.learner import PRIOR_STRENGTH, LearnError, learn

    if args.prior_strength is not None and args.method != "bayes":
        raise BadInput(f"--prior-strength: only --method bayes has a prior (not --method {args.method})")
    names = [b.variable for b in args.bins]
    if len(set(names)) != len(names):
        raise BadInput(f"--bins: {next(n for n in names if names.count(n) > 1)} is binned twice; give its edges once")
    from sensorplan.learning.bins import check_bins

    try:
        check_bins(args.bins)
    except ValueError as exc:
        raise BadInput(f"--bins: {exc}") from None
    descriptions = load_files(args)
    descriptions.task(args.task)
    with contextlib.ExitStack() as stack:
        temporary = stack.enter_context(open_output("-o", args.output)) if args.output else None
        try:
            runs = _runs(args.sources)
            learned = learn(descriptions, args.task, runs, args.method, args.prior_strength or PRIOR_STRENGTH,
                            args.bins, args.model)
            written = None
            if temporary is not None:
                from sensorplan.learning.written import module_file

                written = module_file(descriptions, learned)
                temporary.write_text(written[1], encoding="utf-8")
        except LearnError as exc:
            raise BadInput(str(exc)) from None
    doc = _document(learned, args)
    if args.json:
        print_json(doc)
        return 0
    _write(doc)
    return 0


def _document(learned, args) -> dict:
    import itertools

    models = []
    for m in learned.models:
        e, s = m.estimate, m.shape
        entries = []
        for z in itertools.product(*(range(len(states)) for states in s.states)):
            for combo in itertools.product(*(range(b.count) for b in m.bins)):
                cell = (*z, *combo)
                for x, report in enumerate(s.reports):
                    at = (x, *cell)
                    entries.append({
                        "report": report, "states": {v: states[k] for v, states, k in zip(s.variables, s.states, z)},
                        "bins": {b.variable: b.label(k) for b, k in zip(m.bins, combo)},
                        "p": float(e.table[at]), "ci_95": [float(e.low[at]), float(e.high[at])],
                        "count": float(e.counts[at]), "cell_count": float(e.counts[(slice(None), *cell)].sum()),
                        "prior": float(m.prior[at]), "empty": bool(e.empty[cell]), "smoothed": bool(e.smoothed[cell])})
        models.append({"model": s.model, "reports": list(s.reports), "variables": list(s.variables),
                       "bins": [b.to_json() for b in m.bins],
                       "report_count": m.reports, "entries": entries})
    notes = []
    empty = sum(int(m.estimate.empty.sum()) for m in learned.models)
    smoothed = sum(int(m.estimate.smoothed.sum()) for m in learned.models)
    if empty:
        notes.append(f"{empty} cell(s) had no data and keep the prior table (the files' current one)")
    if smoothed:
        notes.append(f"{smoothed} cell(s) would give a report probability 0 and are smoothed to (n + 1/2) / (N + |X|/2)")
    if learned.method.value == "mle":
        notes.append("the intervals are those of a uniform prior")
    if learned.perfect:
        one = len(learned.perfect) == 1
        notes.append(f"{', '.join(learned.perfect)} observe{'s' if one else ''} a variable perfectly "
                     f"(observes {{ ... }}) and {'is' if one else 'are'} not learned")
    if learned.unmatched:
        notes.append(f"{learned.unmatched} runs' utility matched no world state; their outcome was not used")
    if learned.iterations is not None and not learned.converged:
        notes.append(f"EM did not converge in {learned.iterations} iterations")
    return {"task": learned.task, "method": learned.method.value,
            "prior_strength": learned.strength if learned.method.value == "bayes" else None, "runs": learned.runs,
            "models": models, "em": None if learned.iterations is None else {
                "iterations": learned.iterations, "converged": learned.converged, "unmatched": learned.unmatched},
            "notes": notes, "output": args.output}


def _write(doc: dict) -> None:
    out = sys.stdout
    out.write(f"task {doc['task']}: {len(doc['models'])} models learned by {doc['method']} from {doc['runs']} runs\n")
    for m in doc["models"]:
        out.write(f"\n{m['model']}: P(report | {', '.join(m['variables'])}"
                  + ("".join(f", {b['variable']} bin" for b in m["bins"])) + f") from {m['report_count']} reports\n")
        rows = []
        for e in m["entries"]:
            given = ", ".join(e["states"].values()) + "".join(f", {v}" for v in e["bins"].values())
            rows.append((e["report"], given, "-" if e["empty"] else f"{e['p']:.4f}",
                         "-" if e["empty"] else f"[{e['ci_95'][0]:.3f}, {e['ci_95'][1]:.3f}]",
                         f"{e['count']:g}/{e['cell_count']:g}", f"{e['prior']:.4g}"))
        out.write(format_table(("report", "given", "learned", "95% interval", "count", "current"), rows,
                               right=(2, 4, 5)))
    if doc["em"]:
        em = doc["em"]
        out.write(f"\nEM: {em['iterations']} iterations, {'converged' if em['converged'] else 'not converged'}\n")
    for note in doc["notes"]:
        out.write(f"note: {note}\n")
    if doc["output"]:
        out.write(f"written to {doc['output']}\n")
