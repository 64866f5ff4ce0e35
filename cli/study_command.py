"""``sensorplan study``: Monte Carlo door episodes over a grid and perturbed models, on Dask."""

from __future__ import annotations

import argparse
import math
import os
import re
import sys
from pathlib import Path

from sensorplan.sim.facts import check_beta
from sensorplan.sim.worlds import WORLDS

from .common import add_engine, add_files, load_files, runs, seed
from .errors import BadInput
from .output import format_table, print_json
from .outputs import check_output, check_output_folder, open_output

#: Workers a LocalCluster may have.
MAX_WORKERS = 256


def register(commands: argparse._SubParsersAction) -> None:
    parser = commands.add_parser(
        "study", help="Monte Carlo door episodes over angles, uncertainties and perturbed models, on Dask",
        description="Run the door scenario over every (beta, uncertainty) cell, RUNS seeds each (SEED, SEED+1, "
                    "...), optionally over a Saltelli sample of perturbed parameters, on a Dask LocalCluster or an "
                    "existing cluster. Every episode is a row of a Parquet dataset under DIR, written as it "
                    "finishes; running the same command again resumes. Prints each cell's right-action rate with "
                    "its Wilson 95%% interval and most frequent sequence, and the Sobol' indices of the perturbed "
                    "parameters.")
    add_files(parser)
    parser.add_argument("--world", choices=WORLDS, default="model")
    parser.add_argument("--beta", required=True, metavar="LIST|START:STOP:STEP",
                        help="door angles in degrees, e.g. 5,45,90 or 0:90:15")
    parser.add_argument("--uncertainty", required=True, metavar="LIST",
                        help="positional uncertainties on arrival: small, medium, large or metres, e.g. small,0.3")
    parser.add_argument("--runs", type=runs, default=1, metavar="N", help="episodes per cell and sample point")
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
    where.add_argument("--scheduler", metavar="ADDRESS", help="an existing Dask scheduler, e.g. tcp://10.0.0.5:8786")
    add_engine(parser)
    parser.add_argument("-o", "--output", required=True, metavar="DIR", help="the Parquet dataset's folder")
    parser.add_argument("--plot", metavar="FILE.png", help="draw the right-action heatmap (and the Sobol' indices)")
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


def _design(args: argparse.Namespace, descriptions):
    from sensorplan.descriptions.compile import State
    from sensorplan.planner.perturb import check_settings
    from sensorplan.sim.door import model_world_state, parse_uncertainty
    from sensorplan.sim.facts import TASK
    from sensorplan.sim.study.design import MAX_EPISODES, MAX_SAMPLES, Perturbation, StudyDesign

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
    given = [_perturbation(t) for t in args.perturb]
    if args.samples is not None and not given:
        raise BadInput("--samples: the Saltelli samples are of perturbed parameters; add --perturb PARAM=LOW:HIGH")
    samples = 16 if args.samples is None else args.samples
    if given and not (2 <= samples <= MAX_SAMPLES and samples & (samples - 1) == 0):
        raise BadInput(f"--samples {samples}: Sobol' sampling wants a power of two from 2 to {MAX_SAMPLES}, "
                       f"e.g. {2 ** max(1, round(math.log2(max(samples, 2))))}")
    state = State(model_world_state(uncertainties[0]))
    names = check_settings(descriptions, TASK, state, [g[0] for g in given], [(g[1], g[2]) for g in given])
    if len(set(names)) != len(names):
        raise BadInput("--perturb: a parameter is named twice")
    design = StudyDesign(args.world, tuple(betas), tuple(uncertainties), args.runs, args.seed,
                         tuple(Perturbation(n, lo, hi) for n, (_, lo, hi) in zip(names, given)),
                         samples if given else 0)
    if design.size() > MAX_EPISODES:
        raise BadInput(f"the study has {design.size()} episodes; at most {MAX_EPISODES} (fewer cells, runs or "
                       "--samples)")
    return design


def _check_where(args: argparse.Namespace) -> None:
    if args.workers is not None and not 1 <= args.workers <= MAX_WORKERS:
        raise BadInput(f"--workers {args.workers}: give 1 to {MAX_WORKERS} processes")
    if args.scheduler is not None and not re.fullmatch(r"[a-z]+://[^\s/]+:\d{1,5}", args.scheduler):
        raise BadInput(f"--scheduler {args.scheduler[:80]!r}: expected an address such as tcp://HOST:PORT")
    check_output_folder("-o", args.output)
    if args.plot:
        if Path(args.plot).suffix.lower() != ".png":
            raise BadInput(f"--plot {args.plot}: the plot is a PNG; give a file name ending in .png")
        check_output("--plot", args.plot)


def run(args: argparse.Namespace) -> int:
    _check_where(args)
    descriptions = load_files(args)
    from sensorplan.sim.facts import TASK

    descriptions.task(TASK)
    design = _design(args, descriptions)
    from sensorplan.sim.study.episodes import Files, WorkerFiles
    from sensorplan.sim.study.runner import (ClusterUnreachable, FolderFull, FolderRefused, StudyInterrupted,
                                             run_study)

    try:
        result = run_study(design, Files.of(args.files, args.trust), args.output, args.workers or os.cpu_count() or 1,
                           args.scheduler, args.engine)
    except StudyInterrupted as stopped:
        print(f"\nstopped: {stopped.kept} of {stopped.total} episodes are kept in {args.output}; run the same "
              "command again to resume", file=sys.stderr)
        raise
    except FolderRefused as exc:
        raise BadInput(f"-o {args.output}: {exc}") from None
    except WorkerFiles as exc:
        raise BadInput(str(exc)) from None
    except FolderFull as exc:
        raise BadInput(f"-o {args.output}: {exc}; the episodes written before stay, run again to resume") from None
    except ClusterUnreachable as exc:
        raise BadInput(f"--scheduler {args.scheduler}: cannot reach the cluster ({exc})" if args.scheduler
                       else f"the local cluster failed: {exc}") from None
    return _report(args, result)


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
        out.write(f"\nSobol' indices over {len(design.sample())} Saltelli points (K = {design.samples}), "
                  "+- SALib's 95% confidence\n")
        rows_out = []
        for k, name in enumerate(design.names):
            rows_out.append((name, *(f"{i.first[k]:.3f} +- {i.first_conf[k]:.3f}" for i in indices),
                             *(f"{i.total[k]:.3f} +- {i.total_conf[k]:.3f}" for i in indices)))
        out.write(format_table(("parameter", *(f"S1 {i.output}" for i in indices),
                                *(f"ST {i.output}" for i in indices)), rows_out))
    if args.plot:
        out.write(f"plot in {args.plot}\n")
    return 0
