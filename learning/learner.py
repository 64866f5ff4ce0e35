"""Learning a task's module models from its runs (sec. 9.1-9.2): counts, EM, and the tables they give.

Each model's reports are counted per cell (the true states of the variables it
testifies about, and the bin of each binned state variable) in columns, with
pyarrow and numpy, however many runs there are; :mod:`.estimate` turns the counts
into tables with pgmpy's estimators.  When the truth is hidden (a robot's log),
``em`` alternates: each run's posterior over the task's world variables, given every
report it took and what its outcome revealed (the action and the utility it
realised: only the states where U(a, z) is that utility remain), gives expected
counts; the counts give the tables; until the tables stop moving.  The prior over
the world variables is learned with them, from the task's prior.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from sensorplan.descriptions.compile import State, TaskCompiler
from sensorplan.descriptions.model import Request
from sensorplan.descriptions.suggestions import Suggestions
from sensorplan.descriptions.variables import own_name

from .bins import Bins, check_bins
from .estimate import Estimate, Method, estimate
from .samples import Runs
from .tables import ModelTable

if TYPE_CHECKING:
    from sensorplan.descriptions.loader import Descriptions

#: The default equivalent sample size of ``bayes``'s prior (``--prior-strength``).
PRIOR_STRENGTH = 10.0
#: EM stops when no table entry moves by more than this in an iteration, or after :data:`EM_ITERATIONS`.
EM_TOLERANCE = 1e-9
EM_ITERATIONS = 1000
#: The joint of the world variables EM keeps each run's posterior over, at most (entries).
EM_JOINT_LIMIT = 1 << 16


class LearnError(ValueError):
    """Runs that cannot be learned from as asked: another task's, other files', unknown names."""


def did_you_mean(name: str, known: Sequence[str]) -> str:
    """``"; did you mean NAME?"`` for the nearest of ``known``, or ``""``."""
    return Suggestions(known).hint(name)


@dataclass(frozen=True)
class ModelShape:
    """A model's table's axes: its reports, then each variable it testifies about with its states (the
    task's names)."""

    model: str
    reports: tuple[str, ...]
    variables: tuple[str, ...]
    states: tuple[tuple[str, ...], ...]


@dataclass(frozen=True)
class LearnedModel:
    """One model learned: its table per cell, and the prior table it started from."""

    shape: ModelShape
    bins: tuple[Bins, ...]
    estimate: Estimate
    prior: np.ndarray
    #: How many reports of the model the runs hold.
    reports: int

    @property
    def table(self) -> ModelTable:
        """The learned table, as the planner is given it."""
        return ModelTable(self.shape, self.bins, self.estimate.table)


@dataclass(frozen=True)
class Learned:
    """What ``sensorplan learn`` learned: each model's table, from how many runs, and how."""

    task: str
    method: Method
    strength: float
    runs: int
    models: tuple[LearnedModel, ...]
    #: EM's iterations and whether it converged (None for mle and bayes).
    iterations: int | None = None
    converged: bool = True
    #: Runs whose outcome matched no state of the world (EM did not use their outcome).
    unmatched: int = 0
    #: The perfect observations (``observes { VAR }``) that reported in the runs and were not learned.
    perfect: tuple[str, ...] = ()


def _shapes(compiler: TaskCompiler, descriptions: "Descriptions", names: Sequence[str]) -> list[ModelShape]:
    grouping = compiler.grouping
    out = []
    for name in names:
        variables = grouping.testifies[name]
        out.append(ModelShape(name, descriptions.models[name].report_names(), tuple(v.name for v in variables),
                              tuple(v.states for v in variables)))
    return out


def probe_request(descriptions: "Descriptions", model: str) -> Request:
    """A request of ``model`` to read its table with: its default, or one second of the first sensor (a
    table does not depend on the seconds asked)."""
    found = descriptions.models[model].default_request()
    return found if found is not None else Request(model, {next(iter(descriptions.sensors)): 1.0})


def current_table(compiler: TaskCompiler, descriptions: "Descriptions", shape: ModelShape,
                  state: Mapping[str, float]) -> np.ndarray:
    """The model's table P(x | z_1, ..., z_k) as the files give it in ``state``."""
    compiled = compiler.compile(State(dict(state)), [probe_request(descriptions, shape.model)])
    return compiled.problem.sensing[0].likelihood


def learned_models(descriptions: "Descriptions", task: str, runs: Runs, wanted: Sequence[str] = ()) -> list[str]:
    """The models to learn: ``wanted``, or every model of the task that reported in ``runs`` (a perfect
    observation, ``observes { VAR }``, is not learned).  Unknown names are a :class:`LearnError`."""
    of_task = [m.name for m in descriptions.models_for(descriptions.task(task))]
    seen = _reported(runs)
    for name in seen:
        if name not in of_task:
            raise LearnError(f"{runs.source}: the runs have reports of model {name!r}, which task {task} of these "
                             f"files does not have{did_you_mean(name, of_task)}")
    for name in wanted:
        if name not in of_task:
            raise LearnError(f"--model: task {task} has no model {name!r}{did_you_mean(name, of_task)}")
        if descriptions.models[name].observes is not None:
            raise LearnError(f"--model: {name} is a perfect observation (observes {{ ... }}); it is not learned")
    chosen = list(dict.fromkeys(wanted)) or [m for m in of_task if m in seen and descriptions.models[m].observes is None]
    if not chosen:
        perfect = [m for m in seen if descriptions.models[m].observes is not None]
        also = (f" (the runs' reports are of {', '.join(perfect)}, which observe{'s' if len(perfect) == 1 else ''} "
                "a variable perfectly and is not learned)" if perfect else "")
        raise LearnError(f"{runs.source}: no report of a model of task {task} to learn from{also}")
    return chosen


def _reported(runs: Runs) -> list[str]:
    """The models that reported in ``runs``, in the order first seen."""
    import pyarrow.compute as pc

    return [str(m) for m in pc.unique(runs.reports.column("model")).to_pylist()] if runs.reports.num_rows else []


def check_runs(descriptions: "Descriptions", task: str, runs: Runs) -> None:
    """Runs of another task, or made with other description files, are a :class:`LearnError`."""
    if runs.task != task:
        raise LearnError(f"{runs.source}: these are runs of task {runs.task}, not {task}")
    if runs.files and runs.files != descriptions.digest:
        raise LearnError(f"{runs.source}: these runs were made with other description files than those given "
                         f"(digest {runs.files[:12]}, the files' {descriptions.digest[:12]}); give the files they "
                         "were made with")


@dataclass(frozen=True)
class _Coded:
    """One model's reports as numbers: run, report, each variable's true state (-1: hidden), each bin, and the
    state variables' values."""

    run: np.ndarray
    report: np.ndarray
    truth: np.ndarray          # (reports, variables)
    bins: np.ndarray           # (reports, binned variables)
    state: dict[str, np.ndarray]


def _coded(runs: Runs, shape: ModelShape, bins: Sequence[Bins], state_names: Sequence[str]) -> _Coded:
    import pyarrow as pa
    import pyarrow.compute as pc

    table = runs.reports.filter(pc.equal(runs.reports.column("model"), shape.model))
    run = table.column("run").to_numpy()
    report = pc.index_in(table.column("report"), value_set=pa.array(shape.reports))
    if report.null_count:
        bad = table.column("report").filter(pc.is_null(report))[0].as_py()
        raise LearnError(f"{runs.source}: model {shape.model} reported {bad!r}, which it does not have (reports: "
                         f"{', '.join(shape.reports)}){did_you_mean(str(bad), shape.reports)}")
    truth_of = runs.outcomes.column("truth").take(pa.array(run))
    truth = np.full((len(run), len(shape.variables)), -1, dtype=np.int64)
    for k, (variable, states) in enumerate(zip(shape.variables, shape.states)):
        told = pc.map_lookup(truth_of, pa.scalar(variable), "first")
        own = pa.array([own_name(variable, s) for s in states])
        index = pc.index_in(told, value_set=own)
        unknown = pc.and_(pc.is_valid(told), pc.is_null(index))
        if pc.any(unknown).as_py():
            bad = told.filter(unknown)[0].as_py()
            raise LearnError(f"{runs.source}: a run's truth says {variable} = {bad!r}, which is not a state of "
                             f"{variable} ({', '.join(own.to_pylist())}){did_you_mean(str(bad), own.to_pylist())}")
        truth[:, k] = pc.fill_null(index, -1).to_numpy(zero_copy_only=False)
    state = {}
    for name in state_names:
        values = pc.map_lookup(table.column("state"), pa.scalar(name), "first")
        state[name] = pc.fill_null(pc.cast(values, pa.float64()), math.nan).to_numpy(zero_copy_only=False)
    binned = np.zeros((len(run), len(bins)), dtype=np.int64)
    for k, b in enumerate(bins):
        values = state.get(b.variable)
        if values is None or np.any(np.isnan(values)):
            raise LearnError(f"--bins: the reports of {shape.model} do not all say the state variable "
                             f"{b.variable} (state variables: {', '.join(state_names) or 'none'})"
                             f"{did_you_mean(b.variable, state_names)}")
        binned[:, k] = b.index(values)
    return _Coded(run, report.to_numpy(zero_copy_only=False), truth, binned, state)


def _cells(shape: ModelShape, bins: Sequence[Bins]) -> tuple[int, ...]:
    return (len(shape.reports), *(len(s) for s in shape.states), *(b.count for b in bins))


def _priors(compiler: TaskCompiler, descriptions: "Descriptions", shape: ModelShape, bins: Sequence[Bins],
            coded: _Coded) -> np.ndarray:
    """The current table in each bin cell, read at the mean state of the model's reports there (a bin without
    any at its middle, the other state variables at their mean over all the model's reports)."""
    cells = _cells(shape, bins)
    prior = np.zeros(cells)
    overall = {n: float(np.nanmean(v)) for n, v in coded.state.items() if len(v) and not np.all(np.isnan(v))}
    for combo in itertools.product(*(range(b.count) for b in bins)):
        inside = np.all(coded.bins == np.array(combo, dtype=np.int64), axis=1) if bins else np.ones(len(coded.run), bool)
        state = dict(overall)
        if np.any(inside):
            state.update({n: float(np.nanmean(v[inside])) for n, v in coded.state.items()
                          if not np.all(np.isnan(v[inside]))})
        else:
            state.update({b.variable: b.middle(k) for b, k in zip(bins, combo)})
        at: tuple[Any, ...] = (Ellipsis, *combo)
        prior[at] = current_table(compiler, descriptions, shape, state)
    return prior


def learn(descriptions: "Descriptions", task: str, runs: Runs, method: Method | str = Method.MLE,
          strength: float = PRIOR_STRENGTH, bins: Sequence[Bins] = (), models: Sequence[str] = (),
          outcome: bool = True, start: Mapping[str, np.ndarray] | None = None) -> Learned:
    """Each model's table P(x | z, bins) learned from ``runs`` of ``task`` by ``method``.

    ``strength`` is ``bayes``'s equivalent sample size K; ``bins`` the state
    variables' bins; ``models`` the models to learn (all that reported, by
    default).  For ``em``, ``outcome=False`` uses the reports alone, and ``start``
    gives a model's starting table (by default, the files' current one).

    Examples
    --------
    Ten runs of the lottery in which Mr Perfect said "good" whenever the mood was good:

    >>> from sensorplan.descriptions import load_library
    >>> from sensorplan.learning.samples import Runs, reports_table, runs_table
    >>> d = load_library("lottery")
    >>> outcomes = runs_table([{"run": k, "actuator_action": "L2", "utility": 106.0, "truth": {"mood": "mood_good"}}
    ...                        for k in range(10)])
    >>> reports = reports_table([{"run": k, "model": "perfect", "report": "says_good", "state": {}} for k in range(10)])
    >>> learned = learn(d, "lottery", Runs("lottery", d.digest, "example", reports, outcomes))
    >>> m = learned.models[0]
    >>> m.shape.reports, m.shape.states, m.estimate.counts.tolist()
    (('says_good', 'says_bad'), (('mood_good', 'mood_bad'),), [[10.0, 0.0], [0.0, 0.0]])
    >>> m.estimate.table.round(3).tolist(), m.estimate.smoothed.tolist(), m.estimate.empty.tolist()
    ([[0.955, 0.0], [0.045, 1.0]], [True, False], [False, True])
    """
    method = Method(method)
    try:
        check_bins(bins)
    except ValueError as exc:
        raise LearnError(f"--bins: {exc}") from None
    if method is Method.BAYES and not strength > 0:
        raise LearnError(f"--prior-strength: {strength:g} is not > 0")
    check_runs(descriptions, task, runs)
    names = learned_models(descriptions, task, runs, models)
    compiler = TaskCompiler(descriptions, task)
    shapes = _shapes(compiler, descriptions, names)
    state_names = sorted(descriptions.state_variables(descriptions.task(task)))
    coded = [_coded(runs, s, bins, state_names) for s in shapes]
    priors = [_priors(compiler, descriptions, s, bins, c) for s, c in zip(shapes, coded)]
    if method is Method.EM:
        from .em import expected_counts

        starts = [np.asarray(start[s.model], float) if start and s.model in start else p for s, p in zip(shapes, priors)]
        fit = expected_counts(compiler, runs, shapes, coded, bins, starts, outcome)
        counts, iterations, converged, unmatched = fit.counts, fit.iterations, fit.converged, fit.unmatched
    else:
        for s, c in zip(shapes, coded):
            hidden = np.any(c.truth < 0, axis=1)
            if np.any(hidden):
                variable = s.variables[int(np.argmax(np.any(c.truth < 0, axis=0)))]
                raise LearnError(f"{runs.source}: the runs do not say the truth of {variable}, which {s.model} "
                                 f"testifies about (a robot's log); learn with --method em")
        counts = []
        for s, c in zip(shapes, coded):
            n = np.zeros(_cells(s, bins))
            np.add.at(n, (c.report, *c.truth.T, *c.bins.T), 1.0)
            counts.append(n)
        iterations, converged, unmatched = None, True, 0
    out = tuple(LearnedModel(s, tuple(bins), estimate(n, p, method, strength), p, len(c.run))
                for s, c, n, p in zip(shapes, coded, counts, priors))
    perfect = tuple(m for m in _reported(runs) if m in descriptions.models and m not in names
                    and descriptions.models[m].observes is not None)
    return Learned(task, method, float(strength), runs.count, out, iterations, converged, unmatched, perfect)
