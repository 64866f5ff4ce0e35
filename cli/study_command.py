"""``sensorplan study``: Monte Carlo episodes on Dask: the door over a grid, or any task in its model world,
over seeds and perturbed models."""

from __future__ import annotations

import argparse
import math
import os
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from sensorplan.descriptions.suggestions import nearest
from sensorplan.sim.facts import check_beta
from sensorplan.sim.study.deadlines import Deadlines
from sensorplan.sim.worlds import WORLDS

from .bag_study import designs as bag_designs, is_bag, report as report_bag
from .common import (add_engine, add_evidence, add_files, add_plugins, add_truth, named_plugins, parse_modules,
                     parse_truth, plugin_files, run_evidence, runs, seed, task_requests, world_state)
from .errors import BadInput
from .run_command import doors
from .lifelong_options import add_lifelong, lifelong_from_args, save_tracking
from .output import format_table, print_json
from .outputs import check_output, check_output_folder, open_output, output_file

if TYPE_CHECKING:
    from sensorplan.sim.study.scheduler import SchedulerAddress, TlsFiles

#: Doors in a corridor of the corridor study unless --doors says (sensorplan.sim.corridor.DOORS).
DEFAULT_DOORS = 5
#: Workers a LocalCluster may have.
MAX_WORKERS = 256


def register(commands: argparse._SubParsersAction) -> None:
    parser = commands.add_parser(
        "study", help="Monte Carlo episodes on Dask: the door over angles and uncertainties, or any task (--task), "
                      "over seeds and perturbed models",
        description="Without --task: run the door scenario over every (beta, uncertainty) cell, RUNS seeds each "
                    "(SEED, SEED+1, ...); prints each cell's right-action rate with its Wilson 95%% interval and "
                    "most frequent sequence. With --task: run that task RUNS times in its model world (as "
                    "'sensorplan run' does, seeds SEED, SEED+1, ...); prints the mean of U - Delta x cost with its "
                    "95%% interval beside lookahead's myopic and optimal values. Either optionally over a Saltelli "
                    "sample of perturbed parameters (with their Sobol' indices), on a Dask LocalCluster or an "
                    "existing cluster. Every episode is a row of a Parquet dataset under DIR, written as it "
                    "finishes; running the same command again resumes.")
    add_files(parser)
    parser.add_argument("--task", metavar="NAME", help="study this task of the files in its model world "
                                                       "(default: the door scenario over --beta and --uncertainty)")
    parser.add_argument("--request", action="append", default=[], metavar="MODEL:SENSOR=SECONDS[+...]",
                        help="with --task: a module's request (default: what its models' 'asks' say); repeat")
    add_truth(parser)
    add_evidence(parser)
    parser.add_argument("--state", action="append", default=[], metavar="KEY=VALUE",
                        help="with --task: a state variable, e.g. uncertainty=0.3; repeat for more")
    add_plugins(parser, world=False)
    parser.add_argument("--world", default="model", metavar="NAME",
                        help=f"the door study's world ({' or '.join(WORLDS)}: the model world or the pybullet one), "
                             "or a task study's world plug-in (default: model, the task's model world)")
    parser.add_argument("--beta", metavar="LIST|START:STOP:STEP",
                        help="door angles in degrees, e.g. 5,45,90 or 0:90:15 (the door study)")
    parser.add_argument("--uncertainty", metavar="LIST",
                        help="positional uncertainties on arrival: small, medium, large or metres, e.g. small,0.3 "
                             "(the door study)")
    parser.add_argument("--runs", type=runs, default=1, metavar="N",
                        help="episodes per cell and sample point (corridors, in the corridor)")
    parser.add_argument("--doors", type=doors, default=None, metavar="N",
                        help=f"with --world corridor: doors in each corridor (default {DEFAULT_DOORS})")
    parser.add_argument("--seed", type=seed, default=0, metavar="S", help="episode k of a cell uses seed S + k")
    parser.add_argument("--perturb", action="append", default=[], metavar="PARAM=LOW:HIGH",
                        help="a parameter varied over [LOW, HIGH], named as 'sensorplan sensitivity' names it: "
                             "'U(go, pos_wrong)=-100:-60', 'pinger_sonars: P(shut | door_closed)=0.2:0.6', "
                             "'cost(vehicle)=0.5:2' (a factor), 'delta=0.01:0.1'; repeat for more")
    parser.add_argument("--samples", type=int, default=None, metavar="K",
                        help="Saltelli base samples with --perturb, a power of two (default 16): K (D + 2) points")
    where = parser.add_mutually_exclusive_group()
    where.add_argument("--workers", type=int, default=None, metavar="N",
                       help=f"processes of a new LocalCluster (default: the CPUs, {os.cpu_count()})")
    where.add_argument("--scheduler", metavar="ADDRESS",
                       help="an existing Dask scheduler, tcp://HOST:PORT, or tls://HOST:PORT with the --tls files")
    cluster = parser.add_argument_group("an existing cluster's TLS files, and every wait's deadline")
    cluster.add_argument("--tls-ca", metavar="FILE", help="the certificate authority a tls:// scheduler is checked by")
    cluster.add_argument("--tls-cert", metavar="FILE", help="this client's certificate for a tls:// scheduler")
    cluster.add_argument("--tls-key", metavar="FILE", help="this client's private key for a tls:// scheduler")
    defaults = Deadlines()
    cluster.add_argument("--connect-timeout", type=_seconds, default=defaults.connect, metavar="SECONDS",
                         help=f"connecting to --scheduler and its handshake (default {defaults.connect:g})")
    cluster.add_argument("--join-timeout", type=_seconds, default=defaults.join, metavar="SECONDS",
                         help=f"a worker joining a --scheduler that has none (default {defaults.join:g})")
    cluster.add_argument("--batch-timeout", type=_seconds, default=defaults.batch, metavar="SECONDS",
                         help=f"the longest wait with no batch of episodes coming back (default {defaults.batch:g})")
    add_engine(parser)
    add_lifelong(parser, study=True)
    parser.add_argument("--planners", type=_planners, default=None, metavar="LIST",
                        help="compare planners on the same episodes, each in its own folder DIR/NAME. With --task: "
                             "fixed (the files' tables), learning (learns while it works, with --forget, "
                             "--prior-strength and --bins), oracle (knows the worn tables, with --wear); e.g. "
                             "fixed,learning,oracle. In the door study, the bag of tricks (ch. 8, files default: "
                             "the door_bag set): paper (the three modules), bag (all six), without-NAME (one "
                             "removed), rules (the hand rules); bag-of-tricks names them all")
    parser.add_argument("--last", type=runs, default=None, metavar="N",
                        help="with --task: also sum up the last N episodes of each sample point (a robot that "
                             "learns, or whose sensors wear, is judged by how it ends)")
    parser.add_argument("-o", "--output", required=True, metavar="DIR", help="the Parquet dataset's folder")
    parser.add_argument("--repair", action="store_true",
                        help="move the folder's chunks that are not this study's rows (empty, cut short, another "
                             "schema) aside to DIR/_bad and run their episodes again")
    parser.add_argument("--plot", type=output_file, metavar="FILE.png", help="draw the right-action heatmap (and the Sobol' indices)")
    parser.add_argument("--json", action="store_true", help="print the summary as one JSON document")
    parser.set_defaults(run=run)


def _numbers(text: str, flag: str, parse=float) -> list[float]:
    """``A,B,C`` or ``START:STOP:STEP``."""
    from sensorplan.planner.sweeps import frange

    if ":" in text:
        try:
            start, stop, step = (float(p) for p in text.split(":"))
            return frange(start, stop, step)
        except ValueError as exc:
            raise BadInput(f"{flag} {text[:80]!r}: expected START:STOP:STEP or a comma-separated list ({exc})") from None
    out = []
    for part in text.split(","):
        try:
            out.append(parse(part.strip()))
        except ValueError as exc:
            raise BadInput(f"{flag} {part.strip()[:80]!r}: {exc}") from None
    if len(set(out)) != len(out):
        raise BadInput(f"{flag} {text[:80]!r}: a value is given twice")
    return out


#: The planners ``--planners`` compares.
PLANNERS = ("fixed", "learning", "oracle")


def _planners(text: str) -> tuple[str, ...]:
    from sensorplan.sim.bag.configurations import ALL, NAMES

    from .bag_study import expand

    known = (*PLANNERS, *NAMES, ALL)
    names = tuple(n.strip() for n in text.split(","))
    for name in names:
        if name not in known:
            close = nearest(name, known)
            raise argparse.ArgumentTypeError(
                f"{name[:40]!r} is not a planner" + (f"; did you mean {close}?" if close else "")
                + f" (a task's: {', '.join(PLANNERS)}; the door's bag of tricks: {ALL} or some of {', '.join(NAMES)})")
    names = expand(names)
    if 0 < sum(n in PLANNERS for n in names) < len(names):
        raise argparse.ArgumentTypeError(f"{text[:80]!r}: a task's planners ({', '.join(PLANNERS)}) and the bag's "
                                         "are compared in studies of their own")
    if len(set(names)) != len(names):
        raise argparse.ArgumentTypeError(f"{text[:80]!r}: a planner is named twice")
    return names


def _seconds(text: str) -> float:
    """A deadline's seconds, in (0, 86400]."""
    try:
        seconds = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text[:40]!r} is not a number of seconds") from None
    if not (math.isfinite(seconds) and 0 < seconds <= 86400):
        raise argparse.ArgumentTypeError(f"{text[:40]!r}: give more than 0 and at most 86400 seconds")
    return seconds


def _finite(text: str) -> float:
    value = float(text)
    if not math.isfinite(value):
        raise ValueError("not a finite number")
    return value


def _perturbation(text: str) -> tuple[str, float, float]:
    name, sep, span = text.rpartition("=")
    low, colon, high = span.partition(":")
    try:
        lo, hi = _finite(low), _finite(high)
    except ValueError:
        lo = hi = math.nan
    if not sep or not name.strip() or not colon or not math.isfinite(lo):
        raise BadInput(f"--perturb {text[:80]!r}: expected PARAM=LOW:HIGH, e.g. --perturb 'U(go, pos_wrong)=-100:-60'")
    if not lo < hi:
        raise BadInput(f"--perturb {text[:80]!r}: LOW must be below HIGH")
    return name.strip(), lo, hi


def _perturbations(args: argparse.Namespace, descriptions, task: str, state) -> tuple[tuple, int]:
    """``--perturb`` and ``--samples``, checked against ``task`` in ``state``: the perturbations and K."""
    from sensorplan.planner.perturb import check_settings
    from sensorplan.sim.study.design import MAX_SAMPLES, Perturbation

    given = [_perturbation(t) for t in args.perturb]
    if args.samples is not None and not given:
        raise BadInput("--samples: the Saltelli samples are of perturbed parameters; add --perturb PARAM=LOW:HIGH")
    samples = 16 if args.samples is None else args.samples
    if given and not (2 <= samples <= MAX_SAMPLES and samples & (samples - 1) == 0):
        raise BadInput(f"--samples {samples}: Sobol' sampling wants a power of two from 2 to {MAX_SAMPLES}, "
                       f"e.g. {2 ** max(1, round(math.log2(max(samples, 2))))}")
    names = check_settings(descriptions, task, state, [g[0] for g in given], [(g[1], g[2]) for g in given])
    if len(set(names)) != len(names):
        raise BadInput("--perturb: a parameter is named twice")
    return tuple(Perturbation(n, lo, hi) for n, (_, lo, hi) in zip(names, given)), samples if given else 0


def _check_size(design) -> None:
    from sensorplan.sim.study.design import MAX_EPISODES

    if design.size() > MAX_EPISODES:
        raise BadInput(f"the study has {design.size()} episodes; at most {MAX_EPISODES} (fewer cells, runs or "
                       "--samples)")


def _door_design(args: argparse.Namespace, descriptions):
    from sensorplan.descriptions.compile import State
    from sensorplan.sim.door import model_world_state, parse_uncertainty
    from sensorplan.sim.bag.configurations import NAMES as BAG_NAMES
    from sensorplan.sim.bag.facts import TASK as BAG_TASK
    from sensorplan.sim.facts import TASK
    from sensorplan.sim.study.design import StudyDesign

    if args.world == "corridor":
        return _corridor_design(args)
    if args.doors is not None:
        raise BadInput(f"--doors: is the corridor's; add --world corridor (the door study's --world {args.world} "
                       "has one door)")
    if args.world not in WORLDS:
        close = nearest(args.world, (*WORLDS, "corridor"))
        raise BadInput(f"--world {args.world[:80]!r}: the door study's worlds are {', '.join(WORLDS)} and corridor"
                       + (f"; did you mean {close}?" if close else "") + " (world plug-ins are for --task)")
    for flag, given in (("--truth", args.truth), ("--request", args.request), ("--state", args.state),
                        ("--module", args.module), ("--plugin", args.plugin), ("--learn", args.learn),
                        ("--wear", args.wear), ("--oracle", args.oracle), ("--last", args.last),
                        ("--forget", args.forget), ("--prior-strength", args.prior_strength), ("--bins", args.bins),
                        ("--learn-state", args.learn_state)):
        if given:
            raise BadInput(f"{flag}: is for a study of a task (--task NAME); the door study's inputs are --beta "
                           "and --uncertainty")
    missing = [flag for flag, value in (("--beta", args.beta), ("--uncertainty", args.uncertainty)) if value is None]
    if missing:
        raise BadInput(f"the door study needs {' and '.join(missing)} (e.g. --beta 5,90 --uncertainty small), or "
                       "give --task NAME to study a task of your files")
    if args.planners and not is_bag(args.planners):
        raise BadInput(f"--planners {','.join(args.planners)}: are a task's planners (with --task NAME); the door "
                       f"study compares the bag's: {', '.join(BAG_NAMES)}")
    descriptions.task(BAG_TASK if args.planners else TASK)
    betas = _numbers(args.beta, "--beta", _finite)
    for beta in betas:
        try:
            check_beta(beta)
        except ValueError as exc:
            raise BadInput(f"--beta {args.beta[:80]!r}: {exc}") from None

    def uncertainty(text: str) -> float:
        try:
            return parse_uncertainty(text)
        except ValueError as exc:
            raise ValueError(str(exc).split(": ", 1)[-1]) from None

    uncertainties = _numbers(args.uncertainty, "--uncertainty", uncertainty)
    if not all(0.0 <= u <= 100.0 for u in uncertainties):
        raise BadInput(f"--uncertainty {args.uncertainty[:80]!r}: expected 0 to 100 metres")
    perturbations, samples = _perturbations(args, descriptions, TASK, State(model_world_state(uncertainties[0])))
    design = StudyDesign(args.world, tuple(betas), tuple(uncertainties), args.runs, args.seed, perturbations, samples)
    _check_size(design)
    if args.planners:
        return bag_designs(design, args.planners, args.world)
    return design


def _corridor_design(args: argparse.Namespace):
    """The corridor study: ``--runs`` corridors of ``--doors`` doors, the bag's task, once per ``--planners``
    configuration (none given: the full bag)."""
    from sensorplan.sim.study.corridor_study import CorridorStudy

    for flag, given in (("--beta", args.beta), ("--uncertainty", args.uncertainty), ("--truth", args.truth),
                        ("--perturb", args.perturb), ("--state", args.state), ("--request", args.request),
                        ("--module", args.module), ("--learn", args.learn), ("--wear", args.wear),
                        ("--last", args.last)):
        if given:
            raise BadInput(f"{flag}: the corridor draws its doors and their angles from the seed; its study takes "
                           "--doors, --runs, --seed and --planners")
    if args.planners and not is_bag(args.planners):
        raise BadInput(f"--planners {','.join(args.planners)}: the corridor study compares the bag's planners")
    design = CorridorStudy(args.doors or DEFAULT_DOORS, args.runs, args.seed)
    _check_size(design)
    return bag_designs(design, args.planners or ("bag",), "sim")


def _task_design(args: argparse.Namespace, descriptions):
    from sensorplan.descriptions.compile import State
    from sensorplan.sim.study.task_study import TaskStudy

    for flag, value in (("--beta", args.beta), ("--uncertainty", args.uncertainty)):
        if value is not None:
            raise BadInput(f"{flag}: is the door study's; a study of task {args.task!r} takes --truth, --state "
                           "and --request")
    if args.world == "sim":
        raise BadInput("--world sim: the pybullet world is the door's; a study of a task runs in its model world "
                       "or a world plug-in")
    if is_bag(args.planners):
        raise BadInput(f"--planners {','.join(args.planners)}: are the door's bag of tricks, compared in the door "
                       "study (--beta and --uncertainty, no --task)")
    task = descriptions.task(args.task)
    chosen = parse_modules(args.module, task)
    named_plugins(args, chosen)  # checked here; the workers load them again
    state = world_state(args, descriptions, task, "a study")
    truth = parse_truth(args.truth, descriptions, task)
    evidence = run_evidence(args, descriptions, task, state)
    requests = task_requests(args, descriptions, task)
    perturbations, samples = _perturbations(args, descriptions, args.task, State(state))
    planners = args.planners or ()
    if planners:
        for flag, given in (("--learn", args.learn), ("--oracle", args.oracle)):
            if given:
                raise BadInput(f"{flag}: --planners names the planners to compare; drop {flag}")
        if "oracle" in planners and not args.wear:
            raise BadInput("--planners: the oracle knows the worn tables; add --wear MODEL:RATE")
    learns = args.learn or "learning" in planners
    checked = argparse.Namespace(**{**vars(args), "learn": learns}) if planners else args
    lifelong = lifelong_from_args(checked, descriptions, args.task, state, study=True)  # bins, models, wear
    learning = None
    if learns:
        from sensorplan.learning.online import STRENGTH
        from sensorplan.sim.study.task_study import Learning

        for flag, given in (("--scheduler", args.scheduler), ("--workers", args.workers)):
            if given is not None:
                raise BadInput(f"{flag}: a learning study's episodes each learn from the ones before, so they run "
                               "in order in this process; drop the flag")
        learning = Learning(args.prior_strength or STRENGTH, 1.0 if args.forget is None else args.forget,
                            tuple(args.bins))
    if args.last is not None and args.last > args.runs:
        raise BadInput(f"--last {args.last}: more than the {args.runs} episodes of each point (--runs)")
    design = TaskStudy(args.task, tuple(requests), tuple(truth.items()), tuple(state.items()), args.runs,
                       args.seed, perturbations, samples, args.world, tuple(chosen.items()), plugin_files(args),
                       tuple((f.name, f.variables[0], tuple(f.likelihood.tolist())) for f in evidence),
                       learning, lifelong.wear, lifelong.oracle)
    _check_size(design)
    if planners:
        from dataclasses import replace

        arms = {"fixed": replace(design, learning=None), "learning": design, "oracle": replace(design, learning=None,
                                                                                               oracle=True)}
        return {name: arms[name] for name in planners}
    return design


def _check_where(args: argparse.Namespace) -> None:
    if args.workers is not None and not 1 <= args.workers <= MAX_WORKERS:
        raise BadInput(f"--workers {args.workers}: give 1 to {MAX_WORKERS} processes")
    args.address, args.tls = _scheduler(args)
    check_output_folder("-o", args.output)
    if args.plot:
        if Path(args.plot).suffix.lower() != ".png":
            raise BadInput(f"--plot {args.plot}: the plot is a PNG; give a file name ending in .png")
        check_output("--plot", args.plot)


def _scheduler(args: argparse.Namespace) -> tuple[SchedulerAddress | None, TlsFiles | None]:
    """``--scheduler`` parsed, and the TLS files it needs: all three for tls://, none for tcp://."""
    from sensorplan.sim.study.scheduler import BadAddress, TlsFiles, parse_address

    tls_flags = {"--tls-ca": args.tls_ca, "--tls-cert": args.tls_cert, "--tls-key": args.tls_key}
    given = [flag for flag, value in tls_flags.items() if value is not None]
    if args.scheduler is None:
        if given:
            raise BadInput(f"{given[0]}: the TLS files are for a tls:// --scheduler")
        return None, None
    try:
        address = parse_address(args.scheduler)
    except BadAddress as exc:
        raise BadInput(f"--scheduler {args.scheduler[:80]!r}: {exc}") from None
    if address.scheme == "tcp":
        if given:
            raise BadInput(f"{given[0]}: the TLS files are for a tls:// scheduler; --scheduler {address.url} is tcp://")
        return address, None
    missing = [flag for flag in tls_flags if flag not in given]
    if missing:
        raise BadInput(f"--scheduler {address.url}: a tls:// scheduler needs {', '.join(missing)}")
    for flag, value in tls_flags.items():
        if not Path(value).is_file():
            raise BadInput(f"{flag} {value[:120]}: no such file")
    return address, TlsFiles(args.tls_ca, args.tls_cert, args.tls_key)


def run(args: argparse.Namespace) -> int:
    _check_where(args)
    from sensorplan.sim.study.episodes import Files

    # read once: what is checked here is what the workers run; the bag's planners default to the bag's set
    files = Files.of(args.files, args.trust,
                     "door_bag" if is_bag(args.planners) or args.world == "corridor" else "door")
    descriptions = files.load()
    design = _task_design(args, descriptions) if args.task is not None else _door_design(args, descriptions)
    if isinstance(design, dict):
        check_output_folder("-o", args.output)
        Path(args.output).mkdir(exist_ok=True)
        results = {}
        for name, arm in design.items():
            if args.task is not None:
                _check_task(descriptions, arm, args.engine)
            results[name] = _run(args, arm, files, str(Path(args.output) / name))
        if args.task is None:
            return report_bag(args, results)
        if "learning" in results:
            _save_learned(args, results["learning"], descriptions, files)
        return _report_planners(args, results, descriptions)
    if args.task is not None:
        _check_task(descriptions, design, args.engine)
    result = _run(args, design, files, args.output)
    if args.task is not None:
        _save_learned(args, result, descriptions, files)
        return _report_task(args, result, descriptions)
    return _report(args, result)


def _save_learned(args: argparse.Namespace, result, descriptions, files) -> None:
    """``--learn-state``: what the learning study's last robot learned, written when the study has ended."""
    if args.learn_state is not None and result.design.learning is not None:
        save_tracking(args, result.design.learned(descriptions, args.engine, result.rows, files.digest))


def _run(args: argparse.Namespace, design, files, output: str):
    """One study run into the folder ``output``, each failure said in terms of the flags."""
    from sensorplan.sim.plugin_api import PluginFailed
    from sensorplan.sim.study.deadlines import ClusterTimeout
    from sensorplan.sim.study.runner import (ClusterUnreachable, FolderFull, FolderRefused, StudyInterrupted,
                                             run_study)

    try:
        result = run_study(design, files, output, args.workers or os.cpu_count() or 1, args.address,
                           args.engine, repair=args.repair, tls=args.tls,
                           deadlines=Deadlines(args.connect_timeout, args.join_timeout, args.batch_timeout))
    except StudyInterrupted as stopped:
        print(f"\nstopped: {stopped.kept} of {stopped.total} episodes are kept in {output}; run the same "
              "command again to resume", file=sys.stderr)
        raise
    except FolderRefused as exc:
        raise BadInput(f"-o {output}: {exc}") from None
    except FolderFull as exc:
        raise BadInput(f"-o {output}: {exc}; the episodes written before stay, run again to resume") from None
    except ClusterTimeout as exc:
        raise BadInput(f"--scheduler {args.address.url}: {exc}" if args.address
                       else f"the local cluster: {exc}; the episodes written before stay") from None
    except ClusterUnreachable as exc:
        raise BadInput(f"--scheduler {args.address.url}: cannot reach the cluster ({exc})" if args.address
                       else f"the local cluster failed: {exc}") from None
    except PluginFailed as exc:
        raise BadInput(f"{exc}; the episodes written before stay") from None
    for path in result.moved:
        print(f"moved aside: {path} (not a chunk of this study's rows); its episodes ran again", file=sys.stderr)
    return result


def _check_task(descriptions, design, engine: str) -> None:
    """One episode run here first: the task's start, its requests, the truth and the plug-ins are checked
    before a cluster starts."""
    from sensorplan.sim.plugin_api import ImpossibleTruth, PluginFailed

    try:
        design.rows([next(design.episodes())], descriptions, engine)
    except ImpossibleTruth as exc:
        raise BadInput(f"--truth: {exc}") from None
    except PluginFailed as exc:
        raise BadInput(str(exc)) from None


def _report_task(args: argparse.Namespace, result, descriptions) -> int:
    from sensorplan.influence.limits import TooLarge
    from sensorplan.sim.study.summary import sobol_indices
    from sensorplan.sim.study.task_study import TASK_OUTPUTS, lookahead_values, net_values, summarise

    design, rows = result.design, result.rows
    lookahead, why_not = None, ""
    if design.truth:
        why_not = "the truth is fixed (--truth), and lookahead values a plan over the task's priors"
    elif design.wear or design.learning:
        why_not = ("the sensors wear (--wear), and lookahead values the files' tables" if design.wear else
                   "the planner learns its tables (--learn), and lookahead values the files'")
    else:
        try:
            lookahead = lookahead_values(descriptions, design, args.engine)
        except TooLarge as exc:
            why_not = f"too large to solve ({exc})"
    summary = summarise(rows, lookahead)
    last = None
    if args.last is not None:
        last = summarise(_last(rows, design, args.last))
    indices = sobol_indices(rows, design, TASK_OUTPUTS) if design.perturbations else []
    if args.plot:
        from sensorplan.sim.study.plots import draw_task

        with open_output("--plot", args.plot) as temporary:
            draw_task(net_values(rows), summary, design.task, str(temporary), indices)
    if args.json:
        print_json({"dir": str(args.output), "world": design.world, "task": design.task,
                    "requests": [r.label() for r in design.requests], "truth": dict(design.truth),
                    "episodes": len(result.episodes), "ran": result.ran, "kept_before": result.kept_before,
                    "parameters": list(design.names), "samples": design.samples, "summary": summary.to_json(),
                    **({"last": {"episodes": args.last, "summary": last.to_json()}} if last is not None else {}),
                    **({"learning": design.learning.to_json()} if design.learning else {}),
                    **({"wear": {w.model: w.rate for w in design.wear}, "oracle": design.oracle}
                       if design.wear else {}),
                    "lookahead_not_compared": why_not or None,
                    "sobol": {i.output: i.to_json() for i in indices} or None})
        return 0
    from sensorplan.descriptions.variables import qualified

    out = sys.stdout
    truth = ", ".join(qualified(v, s) for v, s in design.truth)
    where = "its model world" if design.world == "model" else f"the world {design.world}"
    out.write(f"study: task {design.task} in {where}, {len(result.episodes)} episodes ({result.ran} run now, "
              f"{result.kept_before} kept before) in {args.output}\n")
    out.write(f"requests: {', '.join(r.label() for r in design.requests) or 'none'}; truth: "
              + (f"{truth}, the rest drawn from the task's network" if truth else "drawn from the task's network")
              + "\n")
    if design.learning or design.wear:
        worn = ", ".join(f"{w.model} by {w.rate:g} per episode" for w in design.wear)
        out.write((f"learning while working: forget {design.learning.forget:g}, prior strength "
                   f"{design.learning.strength:g}" if design.learning else
                   "planning with the worn tables as they truly are (oracle)" if design.oracle else
                   "planning with the files' tables")
                  + (f"; sensors wearing: {worn}" if worn else "") + "\n")
    shown = [("all", summary)] + ([(f"last {args.last}", last)] if last is not None else [])
    table = []
    for label, s in shown:
        rate = f"{s.right / s.episodes:.3f}" if s.episodes else "nan"
        table.append(((label,) if last is not None else ()) + (
            str(s.episodes), f"{s.mean:.6g}", f"[{s.low:.6g}, {s.high:.6g}]", f"{s.sd:.4g}", f"{s.utility:.6g}",
            f"{s.sensing_cost:.4g}", str(s.right), rate, f"[{s.right_low:.3f}, {s.right_high:.3f}]",
            f"{s.sequence.replace(',', ', ') or 'none'}  ({s.sequence_count}/{s.episodes})", s.actuator_action,
            f"{s.sensing_time:.2f}"))
    lead = 1 if last is not None else 0
    out.write(format_table(
        (("of",) if last is not None else ()) + (
            "episodes", "mean U - Delta x cost", "95% interval", "sd", "mean U", "mean cost", "right", "rate",
            "Wilson 95%", "most frequent sequence", "action", "sensing s"),
        table, right=tuple(lead + k for k in (0, 1, 3, 4, 5, 6, 7, 11))))
    s = summary
    if lookahead is not None:
        where = "inside" if s.myopic_inside else "outside"
        out.write(f"lookahead from the task's start (horizon {lookahead.horizon}): myopic {lookahead.myopic:.6g} "
                  f"({where} the 95% interval), optimal {lookahead.optimal:.6g}\n")
    else:
        out.write(f"lookahead: not compared: {why_not}\n")
    out.write("U - Delta x cost: the utility the action realised under the truth, less Delta times the sensing "
              "cost (the\nobjective 'sensorplan lookahead' values a plan by); right: the action pays what the "
              "clairvoyant's does;\nthe interval is the normal one of the mean, Wilson's for the rate\n")
    if design.perturbations:
        out.write("the parameters perturb the planner's model, not the world: the truth, the reports and the "
                  "score are the task's as written\n")
        _write_indices(out, design, indices)
    if args.plot:
        out.write(f"plot in {args.plot}\n")
    return 0


def _last(rows, design, last: int):
    """The rows of each sample point's last ``last`` episodes (by seed)."""
    import pyarrow.compute as pc

    return rows.filter(pc.greater_equal(rows.column("seed"), design.seed + design.runs - last))


def _report_planners(args: argparse.Namespace, results, descriptions) -> int:
    """Each planner's episodes summed up, all and the last ``--last``, one row each; ``--plot`` draws each one's
    right-action rate over the episodes."""
    from sensorplan.sim.study.task_study import summarise

    summaries = {}
    for name, result in results.items():
        rows = result.rows.sort_by("seed")
        tail = _last(rows, result.design, args.last) if args.last is not None else None
        summaries[name] = (rows, summarise(rows), summarise(tail) if tail is not None else None)
    design = next(iter(results.values())).design
    if args.plot:
        from sensorplan.sim.study.plots import draw_over_episodes

        with open_output("--plot", args.plot) as temporary:
            draw_over_episodes({n: rows.column("right").to_pylist() for n, (rows, _, _) in summaries.items()},
                               design, str(temporary))
    if args.json:
        print_json({"dir": str(args.output), "world": design.world, "task": design.task,
                    "requests": [r.label() for r in design.requests], "truth": dict(design.truth),
                    "wear": {w.model: w.rate for w in design.wear},
                    "learning": results["learning"].design.learning.to_json() if "learning" in results else None,
                    "planners": [{"planner": name, "dir": str(Path(args.output) / name),
                                  "episodes": len(results[name].episodes), "ran": results[name].ran,
                                  "kept_before": results[name].kept_before, "summary": whole.to_json(),
                                  "last": None if last is None else {"episodes": args.last,
                                                                     "summary": last.to_json()}}
                                 for name, (_, whole, last) in summaries.items()]})
        return 0
    out = sys.stdout
    worn = ", ".join(f"{w.model} by {w.rate:g} per episode" for w in design.wear) or "none"
    out.write(f"study: task {design.task}, {len(summaries)} planners on the same {design.size()} episodes each, in "
              f"{args.output}/NAME; sensors wearing: {worn}\n")
    table = []
    for name, (rows, whole, last) in summaries.items():
        for label, s in (("all", whole), *((((f"last {args.last}", last),) if last is not None else ()))):
            rate = f"{s.right / s.episodes:.3f}" if s.episodes else "nan"
            table.append((name, label, str(s.episodes), f"{s.mean:.6g}", f"[{s.low:.6g}, {s.high:.6g}]", str(s.right),
                          rate, f"[{s.right_low:.3f}, {s.right_high:.3f}]",
                          f"{s.sequence.replace(',', ', ') or 'none'}  ({s.sequence_count}/{s.episodes})",
                          f"{s.sensing_time:.2f}"))
    out.write(format_table(("planner", "of", "episodes", "mean U - Delta x cost", "95% interval", "right", "rate",
                            "Wilson 95%", "most frequent sequence", "sensing s"), table, right=(2, 3, 5, 6, 9)))
    out.write("fixed: plans with the files' tables; learning: learns them while it works, from its reports and "
              "outcomes, never the truth;\noracle: plans with the worn tables as they truly are. The planners see "
              "the same truths episode by episode\n")
    if args.plot:
        out.write(f"plot in {args.plot}\n")
    return 0


def _write_indices(out, design, indices) -> None:
    from sensorplan.sim.study.design import sample_size

    out.write(f"\nSobol' indices over {sample_size(design.perturbations, design.samples)} Saltelli points "
              f"(K = {design.samples}), +- SALib's 95% confidence\n")
    rows_out = []
    for k, name in enumerate(design.names):
        rows_out.append((name, *(f"{i.first[k]:.3f} +- {i.first_conf[k]:.3f}" for i in indices),
                         *(f"{i.total[k]:.3f} +- {i.total_conf[k]:.3f}" for i in indices)))
    out.write(format_table(("parameter", *(f"S1 {i.output}" for i in indices),
                            *(f"ST {i.output}" for i in indices)), rows_out))


def _report(args: argparse.Namespace, result) -> int:
    from sensorplan.sim.study.summary import cells, sobol_indices

    design, ran = result.design, result.ran
    summary = cells(result.rows, design)
    indices = sobol_indices(result.rows, design) if design.perturbations else []
    episodes = result.episodes
    if args.plot:
        from sensorplan.sim.study.plots import draw

        with open_output("--plot", args.plot) as temporary:
            draw(summary, design, str(temporary), indices)
    if args.json:
        print_json({"dir": str(args.output), "world": design.world, "episodes": len(episodes), "ran": ran,
                    "kept_before": result.kept_before,
                    "parameters": list(design.names), "samples": design.samples,
                    "cells": [c.to_json() for c in summary],
                    "sobol": {i.output: i.to_json() for i in indices} or None})
        return 0
    out = sys.stdout
    out.write(f"study: {design.world} world, {len(episodes)} episodes ({ran} run now, {len(episodes) - ran} kept "
              f"before) in {args.output}\n")
    table = [(f"{c.beta:g}", f"{c.uncertainty:g}", str(c.episodes), f"{c.right}", f"{c.rate:.3f}",
              f"[{c.low:.3f}, {c.high:.3f}]", f"{c.sequence.replace(',', ', ') or 'none'}  "
              f"({c.sequence_count}/{c.episodes})", c.actuator_action, f"{c.sensing_time:.2f}")
             for c in summary]
    out.write(format_table(("beta", "uncertainty", "episodes", "right", "rate", "Wilson 95%", "most frequent sequence",
                            "action", "sensing s"), table, right=(0, 1, 2, 3, 4, 8)))
    out.write("right: the actuator action was go if and only if beta >= 60; the interval is Wilson's score "
              "interval; the\nsequence is of the modules granted, in order, as in Table 7.2\n")
    if indices:
        _write_indices(out, design, indices)
    if args.plot:
        out.write(f"plot in {args.plot}\n")
    return 0
