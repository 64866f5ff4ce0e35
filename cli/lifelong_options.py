"""The options of a robot that learns while it works and has sensors that wear (``run``, ``door``, ``study``).

``--learn`` plans with tables learned from the episodes so far and updates them
after each (sec. 9.2); ``--forget``, ``--prior-strength`` and ``--bins`` say how;
``--learn-state FILE`` keeps them between runs, written whole and renamed into
place.  ``--wear MODEL:RATE`` wears a model's sensors, ``--age`` says how long they
have worn, and ``--oracle`` plans with the worn tables as they truly are.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

from .errors import BadInput
from .outputs import check_output, emit, output_file

if TYPE_CHECKING:
    from sensorplan.descriptions.loader import Descriptions
    from sensorplan.learning.bins import Bins
    from sensorplan.sim.lifelong import Lifelong
    from sensorplan.sim.wear import Wear

#: The oldest a robot may be said to be (``--age``).
MAX_AGE = 10**9


def _number(text: str, ok, expected: str) -> float:
    """A number that ``ok`` accepts; anything else an ``ArgumentTypeError`` saying ``expected``."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text[:40]!r} is not a number") from None
    if not (math.isfinite(value) and ok(value)):
        raise argparse.ArgumentTypeError(f"{text[:40]!r}: {expected}")
    return value


def strength(text: str) -> float:
    """An equivalent sample size > 0 (``--prior-strength``)."""
    return _number(text, lambda v: v > 0, "give an equivalent sample size > 0")


def bins(text: str) -> "Bins":
    """``VAR=E1,E2,...`` (``--bins``)."""
    from sensorplan.learning.bins import Bins

    try:
        return Bins.parse(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def forget(text: str) -> float:
    """LAMBDA in (0, 1] (``--forget``)."""
    return _number(text, lambda v: 0.0 < v <= 1.0,
                   "give a number in (0, 1] (1 forgets nothing; 0.98 weighs about the last 50 reports)")


def wear(text: str) -> "Wear":
    """``MODEL:RATE`` (``--wear``)."""
    from sensorplan.sim.wear import Wear

    try:
        return Wear.parse(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def age(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text[:40]!r} is not a whole number of episodes") from None
    if not 0 <= value <= MAX_AGE:
        raise argparse.ArgumentTypeError(f"{value}: give 0 to {MAX_AGE} episodes")
    return value


def add_lifelong(parser: argparse.ArgumentParser, study: bool = False) -> None:
    """``--learn``, ``--forget``, ``--prior-strength``, ``--bins``, ``--wear``, ``--oracle``; for one run
    also ``--learn-state`` and ``--age``."""
    group = parser.add_argument_group("learning while working, and sensors that wear (sec. 9.2)")
    group.add_argument("--learn", action="store_true",
                       help="plan with tables learned from the episodes so far, and update them after each from "
                            "what the robot saw (its reports and the outcome, never the truth)")
    group.add_argument("--forget", type=forget, default=None, metavar="LAMBDA",
                       help="with --learn: fade the counts by LAMBDA per report, in (0, 1] (default 1: forget "
                            "nothing)")
    group.add_argument("--prior-strength", type=strength, default=None, metavar="K",
                       help="with --learn: the files' tables count as K reports to start with (default 10)")
    group.add_argument("--bins", type=bins, action="append", default=[], metavar="VAR=EDGES",
                       help="with --learn: a table per bin of a state variable the tables read, e.g. "
                            "uncertainty=0.2,0.6; repeat for more")
    group.add_argument("--learn-state", type=output_file, metavar="FILE",
                       help="with --learn: write what the robot learned to FILE when the study ends (its last "
                            "sample point's robot), for 'run --learn-state' to go on from" if study else
                            "with --learn: start from the counts in FILE (if it exists) and write them back after "
                            "the run")
    group.add_argument("--wear", type=wear, action="append", default=[], metavar="MODEL:RATE",
                       help="the model's sensors wear: after e episodes a share min(1, RATE x e) of its reports "
                            "carry no information; repeat for more")
    if not study:
        group.add_argument("--age", type=age, default=None, metavar="EPISODES",
                           help="with --wear: the episodes the sensors have worn for (default: the --learn-state "
                                "file's, else 0)")
    group.add_argument("--oracle", action="store_true",
                       help="with --wear: plan with the worn tables as they truly are")


def _check_flags(args: argparse.Namespace) -> None:
    if not args.learn:
        for flag, given in (("--forget", args.forget is not None), ("--prior-strength", args.prior_strength is not None),
                            ("--bins", bool(args.bins)),
                            ("--learn-state", getattr(args, "learn_state", None) is not None)):
            if given:
                raise BadInput(f"{flag}: is for learning while working; add --learn")
    if args.oracle and not args.wear:
        raise BadInput("--oracle: the oracle knows the worn tables; add --wear MODEL:RATE")
    if args.oracle and args.learn:
        raise BadInput("--oracle: an oracle knows the true tables, it does not learn them; drop --learn or --oracle")
    if getattr(args, "age", None) is not None and not args.wear:
        raise BadInput("--age: the age wears the sensors; add --wear MODEL:RATE")


def lifelong_from_args(args: argparse.Namespace, descriptions: "Descriptions", task: str,
                       state: dict[str, float], study: bool = False) -> "Lifelong":
    """The robot the options describe: its learning (for a run, from ``--learn-state`` when that file exists;
    a study's robots start from the files' tables, and the file is only written), its worn models and its
    age; ``state`` is the run's state (the starting tables are read in it)."""
    from sensorplan.learning.learner import LearnError
    from sensorplan.learning.online import start
    from sensorplan.sim.lifelong import Lifelong
    from sensorplan.sim.wear import check_wear

    _check_flags(args)
    try:
        check_wear(descriptions, task, args.wear)
    except ValueError as exc:
        raise BadInput(f"--wear: {exc}") from None
    tracking = None
    if args.learn:
        try:
            tracking = start(descriptions, task, state, args.prior_strength or 10.0,
                             1.0 if args.forget is None else args.forget, args.bins)
            path = getattr(args, "learn_state", None)
            if path is not None:
                check_output("--learn-state", path)
                if Path(path).exists() and not study:
                    tracking = _read(path, descriptions, task, tracking, args)
        except LearnError as exc:
            raise BadInput(str(exc)) from None
    given_age = getattr(args, "age", None)
    age = given_age if given_age is not None else tracking.episodes if tracking is not None else 0
    return Lifelong(tracking, tuple(args.wear), age, args.oracle)


def _read(path: str, descriptions: "Descriptions", task: str, fresh, args: argparse.Namespace):
    from dataclasses import replace

    from sensorplan.learning.learner import LearnError
    from sensorplan.learning.tracking_file import read_tracking

    found = read_tracking(path, descriptions, task, [m.shape for m in fresh.models], args.bins)
    if args.prior_strength is not None and args.prior_strength != found.strength:
        raise LearnError(f"--prior-strength {args.prior_strength:g}: {path} was started with "
                         f"{found.strength:g}; the starting tables count once, so drop the flag or start another "
                         "--learn-state")
    return replace(found, forget=found.forget if args.forget is None else args.forget)


def learned_after(descriptions: "Descriptions", args: argparse.Namespace, lifelong: "Lifelong", run,
                  evidence: Sequence = ()) -> "Lifelong":
    """The robot after ``run`` (begun with ``evidence`` known), and ``--learn-state``'s file written with what
    it learned, whole then renamed into place."""
    from sensorplan.descriptions.compile import TaskCompiler
    from sensorplan.learning.learner import LearnError

    if lifelong.tracking is None:
        return lifelong
    try:
        after = lifelong.after(TaskCompiler(descriptions, run.task), run, evidence)
    except LearnError as exc:
        raise BadInput(str(exc)) from None
    if after.tracking is not None:
        save_tracking(args, after.tracking)
    return after


def save_tracking(args: argparse.Namespace, tracking) -> None:
    """``--learn-state``'s file written with ``tracking``, whole then renamed into place (nothing when not
    asked)."""
    path = getattr(args, "learn_state", None)
    if path is not None:
        from sensorplan.learning.tracking_file import tracking_text

        emit(tracking_text(tracking), path, "--learn-state")


def learning_json(lifelong: "Lifelong") -> dict | None:
    """What was learned after the run, for ``--json``: each model's table and how many episodes it is from."""
    if lifelong.tracking is None:
        return None
    t = lifelong.tracking
    return {"episodes": t.episodes, "forget": t.forget, "prior_strength": t.strength,
            "models": [{**m.axes(), "table": m.table.values.tolist()} for m in t.models]}


def write_learning(out, lifelong: "Lifelong", saved: Sequence[str] = ()) -> None:
    """A line on what was learned, for the text output."""
    if lifelong.tracking is None:
        return
    t = lifelong.tracking
    where = f"; kept in {saved[0]}" if saved else ""
    out.write(f"learned: {', '.join(m.shape.model for m in t.models)} from {t.episodes} episode"
              f"{'s' if t.episodes != 1 else ''} (forget {t.forget:g}, prior strength {t.strength:g}){where}\n")
