"""Learning while the robot works (sec. 9.2): Dirichlet counts updated after every episode, with forgetting.

Each tracked model holds Dirichlet pseudo-counts per cell (the states of the
variables it testifies about, and a bin of each binned state variable), started
at K times the files' table (equivalent sample size K, ``--prior-strength``).  The
planner plans with their posterior means.  After an episode the robot knows what
it saw (:class:`Observed`): its reports, each in the state it was granted in, and
the outcome, the action and the utility it realised, which leaves only the world
states z with U(a, z) equal to it (it passed the door: the door was open).  It
never knows the truth.  The update is the fractional one of sequential learning
(Spiegelhalter and Lauritzen, 1990): the episode's posterior over the task's world
variables under the tables held now gives each report's expected counts.

Forgetting (``--forget LAMBDA``) fades a cell's counts by LAMBDA^w before they are
added, w being how much of the episode's evidence fell in the cell (1 for a report
whose cell is certain), so that a cell the episode says nothing of keeps its
counts; the counts then weigh about 1 / (1 - LAMBDA) of the latest reports, and the
tables follow a sensor that wears.  LAMBDA = 1 forgets nothing.

The world variables are taken to stay as they are through an episode, as the
model of one planning task does (sec. 4.4).  A cell with data in which a report's
count has faded below half a report is smoothed as :mod:`.estimate` smooths a zero
(Jeffreys), since that report would otherwise become all but impossible evidence.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any

import numpy as np

from sensorplan.descriptions.compile import State, TaskCompiler
from sensorplan.influence.sensing import Finding

from .bins import Bins, check_bins
from .learner import LearnError, ModelShape, _shapes, current_table, did_you_mean
from .tables import ModelTable

if TYPE_CHECKING:
    from sensorplan.descriptions.loader import Descriptions
    from sensorplan.planner.control import TaskResult

#: The default equivalent sample size of the starting tables (``--prior-strength``).
STRENGTH = 10.0


@dataclass(frozen=True)
class Observed:
    """What one episode showed the robot: each report as (model, report, state variables at its grant), in
    order, the actuator action taken and the utility it realised."""

    reports: tuple[tuple[str, str, Mapping[str, float]], ...]
    action: str
    utility: float

    @classmethod
    def of(cls, result: "TaskResult", utility: float) -> "Observed":
        """What a run of the planner showed: its reports as a study's row keeps them."""
        from .samples import report_records

        return cls.of_row({"reports": report_records(result), "actuator_action": result.actuator_action,
                           "utility": utility})

    @classmethod
    def of_row(cls, row: Mapping[str, Any]) -> "Observed":
        """What a study's row says the episode showed (its ``reports``, ``actuator_action`` and ``utility``)."""
        return cls(tuple((r["model"], r["report"], dict(r["state"])) for r in row["reports"] or ()),
                   str(row["actuator_action"]), float(row["utility"]))


@dataclass(frozen=True)
class Tracked:
    """One model's pseudo-counts ``counts[x, z..., bins...]``, and ``seen[z..., bins...]``: how much of
    them came from episodes (faded as they are; 0 where a cell holds the starting table only)."""

    shape: ModelShape
    bins: tuple[Bins, ...]
    counts: np.ndarray
    seen: np.ndarray

    def axes(self) -> dict:
        """The table's axes as JSON: the model, its reports, the variables and their states, the bins."""
        return {"model": self.shape.model, "reports": list(self.shape.reports), "variables": list(self.shape.variables),
                "states": [list(s) for s in self.shape.states], "bins": [b.to_json() for b in self.bins]}

    @property
    def table(self) -> ModelTable:
        """The posterior mean; a cell with data where a report has less than half a report's count is
        smoothed (Jeffreys)."""
        total = self.counts.sum(axis=0)
        values = self.counts / total[None]
        smoothed = np.any(self.counts < 0.5, axis=0) & (self.seen > 0)
        if np.any(smoothed):
            jeffreys = (self.counts + 0.5) / (total + 0.5 * self.counts.shape[0])[None]
            values = np.where(smoothed[None], jeffreys, values)
        return ModelTable(self.shape, self.bins, values)


@dataclass(frozen=True)
class Tracking:
    """What the robot has learned so far of a task's models, from ``episodes`` episodes."""

    task: str
    #: The description files' digest the counts are of.
    files: str
    strength: float
    forget: float
    episodes: int
    models: tuple[Tracked, ...]

    def tables(self) -> tuple[ModelTable, ...]:
        """Every tracked model's table, as the planner is given it."""
        return tuple(m.table for m in self.models)

    def believed(self, descriptions: "Descriptions") -> "Descriptions":
        """``descriptions`` with the tracked tables in place of the files'."""
        from .tables import with_learned

        return with_learned(descriptions, self.tables())


def check_forget(forget: float) -> float:
    """LAMBDA in (0, 1]; anything else is a :class:`LearnError`."""
    if not (isinstance(forget, (int, float)) and 0.0 < forget <= 1.0):
        raise LearnError(f"--forget: {forget!r} is not in (0, 1] (1 forgets nothing; 0.98 weighs about the last "
                         "50 reports)")
    return float(forget)


def _reads(descriptions: "Descriptions", model: str) -> tuple[frozenset[str], bool]:
    """The state variables a model's table reads, and whether it reads beliefs (``prob``)."""
    names = frozenset().union(*(e.names for e in descriptions.models[model].probs.values()))
    return frozenset(n for n in names if n not in descriptions.functions and n != "prob"), "prob" in names


def start(descriptions: "Descriptions", task: str, state: Mapping[str, float], strength: float = STRENGTH,
          forget: float = 1.0, bins: Sequence[Bins] = ()) -> Tracking:
    """Tracking of every model of ``task`` (not a perfect observation) from the files' tables, read in
    ``state`` with each binned variable at its bin's middle.

    A table that reads a state variable without bins is a :class:`LearnError`: one
    learned table would stand for all its values.

    Examples
    --------
    >>> from sensorplan.descriptions import load_library
    >>> t = start(load_library("factory"), "inspect_machine", {}, strength=10.0, forget=0.98)
    >>> [m.shape.model for m in t.models], t.models[0].counts[:, 0].tolist()
    (['thermo', 'vibration', 'inspector'], [1.0, 9.0])
    """
    if not strength > 0:
        raise LearnError(f"--prior-strength: {strength:g} is not > 0")
    check_forget(forget)
    try:
        check_bins(bins)
    except ValueError as exc:
        raise LearnError(f"--bins: {exc}") from None
    binned = {b.variable for b in bins}
    if len(binned) != len(bins):
        raise LearnError("--bins: a state variable is binned twice")
    known = sorted(descriptions.state_variables(descriptions.task(task)))
    for b in bins:
        if b.variable not in known:
            raise LearnError(f"--bins: task {task} has no state variable {b.variable!r} (state variables: "
                             f"{', '.join(known) or 'none'}){did_you_mean(b.variable, known)}")
    names = [m.name for m in descriptions.models_for(descriptions.task(task)) if m.observes is None]
    if not names:
        raise LearnError(f"--learn: task {task} has no model to learn (a perfect observation is not learned)")
    for name in names:
        reads, beliefs = _reads(descriptions, name)
        if beliefs:
            raise LearnError(f"--learn: model {name}'s table reads the beliefs (prob); a learned table cannot")
        unbinned = sorted(reads - binned)
        if unbinned:
            raise LearnError(f"--learn: model {name}'s table reads the state variable{'s' if len(unbinned) > 1 else ''}"
                             f" {', '.join(unbinned)}; bin {'them' if len(unbinned) > 1 else 'it'} "
                             f"({' '.join(f'--bins {v}=EDGES' for v in unbinned)}), so that a table is learned "
                             "per bin")
    compiler = TaskCompiler(descriptions, task)
    models = []
    for shape in _shapes(compiler, descriptions, names):
        cells = (len(shape.reports), *(len(s) for s in shape.states), *(b.count for b in bins))
        prior = np.zeros(cells)
        for combo in itertools.product(*(range(b.count) for b in bins)):
            at = {**state, **{b.variable: b.middle(k) for b, k in zip(bins, combo)}}
            cell: tuple[Any, ...] = (Ellipsis, *combo)
            prior[cell] = current_table(compiler, descriptions, shape, at)
        models.append(Tracked(shape, tuple(bins), strength * prior, np.zeros(cells[1:])))
    return Tracking(task, descriptions.digest, float(strength), float(forget), 0, tuple(models))


def observed(tracking: Tracking, compiler: TaskCompiler, seen: Observed, evidence: Sequence[Finding] = ()) -> Tracking:
    """``tracking`` after one more episode that showed ``seen``, begun with ``evidence`` known.

    ``compiler`` is the files' (the task's prior and utilities, read in the state of
    the first grant: the state the task began in); the tables are the tracked ones.
    Reports of models not tracked are passed over.

    Examples
    --------
    A machine that ran hot, was run, and paid -200: it was broken.

    >>> from sensorplan.descriptions import load_library
    >>> d = load_library("factory")
    >>> t = start(d, "inspect_machine", {})
    >>> after = observed(t, TaskCompiler(d, "inspect_machine"), Observed((("thermo", "runs_hot", {}),), "run", -200.0))
    >>> after.episodes, (after.models[0].counts - t.models[0].counts).round(6).tolist()
    (1, [[0.0, 0.0, 1.0], [0.0, 0.0, 0.0]])
    """
    from .em import model_counts, type_probabilities, utilities_over, world_joint

    if not seen.reports:
        return replace(tracking, episodes=tracking.episodes + 1)
    names, cards, joint, problem = world_joint(compiler, State(dict(seen.reports[0][2]), {}, tuple(evidence)),
                                               "--learn")
    with np.errstate(divide="ignore"):
        log_post = np.log(joint.reshape(-1))
    index = {m.shape.model: k for k, m in enumerate(tracking.models)}
    types: dict[int, np.ndarray] = {}  # each tracked model's P(x | z_m, b) over the joint, by report type
    cells: list[tuple[int, int]] = []  # (model index, report type) per tracked report
    for model, report, state in seen.reports:
        if model not in index:
            continue  # an untracked model's report: its table is the files', read at its grant's state
        k = index[model]
        m = tracking.models[k]
        if report not in m.shape.reports:
            raise LearnError(f"model {model} reported {report!r}, which it does not have")
        combo = [int(b.index(np.array([state.get(b.variable, math.nan)]))[0]) for b in m.bins]
        row = m.shape.reports.index(report) * math.prod(b.count for b in m.bins) + (
            int(np.ravel_multi_index(combo, [b.count for b in m.bins])) if m.bins else 0)
        if k not in types:
            types[k] = type_probabilities(m.shape, m.table.values, names, cards)
        with np.errstate(divide="ignore"):
            log_post = log_post + np.log(types[k][row])
        cells.append((k, row))
    if seen.action in problem.actions and math.isfinite(seen.utility):
        u = utilities_over(problem, names, cards)[problem.actions.index(seen.action)]
        match = np.abs(u - seen.utility) <= 1e-9 * max(1.0, abs(seen.utility))
        if np.any(match & np.isfinite(log_post)):
            log_post = np.where(match, log_post, -np.inf)
    top = np.max(log_post)
    if not cells or not np.isfinite(top):
        return replace(tracking, episodes=tracking.episodes + 1)
    post = np.exp(log_post - top)
    post = post / post.sum()
    expected = [np.zeros((len(types[k]) if k in types else 0, post.size)) for k in range(len(tracking.models))]
    for k, row in cells:
        expected[k][row] += post
    counts = [model_counts(m.shape, e, names, cards, m.bins, math.prod(b.count for b in m.bins))
              if len(e) else np.zeros_like(m.counts) for m, e in zip(tracking.models, expected)]
    weight = [n.sum(axis=0) for n in counts]
    models = tuple(replace(m, counts=m.counts * tracking.forget ** w[None] + n,
                           seen=m.seen * tracking.forget ** w + w)
                   for m, n, w in zip(tracking.models, counts, weight))
    return replace(tracking, episodes=tracking.episodes + 1, models=models)
