"""A study of any task in its model world: runs of ``sensorplan run`` over seeds and perturbed models.

Episode k uses seed S + k: the truth (given variables as given, the rest drawn
from the task's network) and every report are drawn with it.  With perturbed
parameters every point of the Saltelli sample runs the same seeds.  A setting
changes the planner's model of the task (what it believes and prefers), never the
world: the truth, the reports and the score are the task's as written, so that the
study says what a planner with a mistaken number loses.

Each row is scored against the truth: the utility the action realised,
U(a, z_true), the sensing cost, Delta, and the clairvoyant's utility.  The summary
is the mean of U - Delta * cost with its 95 % interval, the objective that
``sensorplan lookahead`` values a plan by, beside that command's myopic and
optimal values for the same task (sec. 4.5).
"""

from __future__ import annotations

import asyncio
import functools
import hashlib
import json
import math
import time
from collections.abc import Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from types import MappingProxyType
from typing import TYPE_CHECKING, Any

import numpy as np

from sensorplan.descriptions.compile import TaskCompiler
from sensorplan.descriptions.model import Request
from sensorplan.descriptions.variables import qualified
from sensorplan.learning.bins import Bins
from sensorplan.learning.online import STRENGTH
from sensorplan.learning.samples import report_records
from sensorplan.influence.sensing import Finding
from sensorplan.planner.control import PlannerConfig
from sensorplan.planner.log import EventLog
from sensorplan.planner.memo import DecisionMemo
from sensorplan.planner.perturb import Setting

from ..lifelong import Lifelong
from ..plugins import Plugins
from ..task_episode import task_episode
from ..wear import Wear
from .design import Column, Perturbation, hex_list, sample_points, sample_size
from .summary import Z95, column_floats, most_frequent, rows_table, wilson

if TYPE_CHECKING:
    from sensorplan.descriptions.loader import Descriptions
    from sensorplan.learning.online import Tracking


@dataclass(frozen=True)
class Learning:
    """How a learning study's robot learns (``--learn``): the starting tables' weight, the forgetting, and
    the bins of the state variables its tables read."""

    strength: float = STRENGTH
    forget: float = 1.0
    bins: tuple[Bins, ...] = ()

    def to_json(self) -> dict:
        return {"prior_strength": self.strength, "forget": self.forget, "bins": [b.to_json() for b in self.bins]}

#: The columns of a task study's rows, in order, before one column per perturbed parameter.
TASK_COLUMNS: tuple[Column, ...] = (
    ("seed", "int"), ("truth", "str"), ("actions", "str"), ("actuator_action", "str"), ("utility", "float"),
    ("sensing_cost", "float"), ("delta", "float"), ("clairvoyant_utility", "float"), ("right", "bool"),
    ("sensing_time", "float"), ("wall_time", "float"), ("reports", "reports"))


@dataclass(frozen=True)
class TaskEpisodeSpec:
    """One episode of a task study: its seed and the perturbed parameters' values."""

    seed: int
    settings: tuple[Setting, ...] = ()


@dataclass(frozen=True)
class TaskStudy:
    """A study of ``task`` in its model world: ``runs`` seeds from ``seed``, at every sample point.

    ``requests`` are the modules' requests, ``truth`` the world variables fixed
    (the rest are drawn), ``state`` the state variables.  The folder of a study
    holds rows of this task, these requests, this truth and this state only.

    Examples
    --------
    >>> from sensorplan.descriptions import load_library
    >>> d = load_library("lottery")
    >>> study = TaskStudy("lottery", (d.models["perfect"].default_request(),), runs=3, seed=10)
    >>> [e.seed for e in study.episodes()], study.size()
    ([10, 11, 12], 3)
    >>> [(r["truth"], r["actuator_action"], r["utility"]) for r in study.rows(list(study.episodes())[:2], d, "auto")]
    [('mood=mood_bad', 'L1', 50.0), ('mood=mood_good', 'L2', 106.0)]
    """

    task: str
    requests: tuple[Request, ...]
    truth: tuple[tuple[str, str], ...] = ()
    state: tuple[tuple[str, float], ...] = ()
    runs: int = 1
    seed: int = 0
    perturbations: tuple[Perturbation, ...] = ()
    samples: int = 0
    #: The world plug-in the episodes run in, the module plug-ins standing for some of the task's
    #: modules (module, plug-in), and the ``--plugin`` files that declare them (the workers import them).
    world: str = "model"
    modules: tuple[tuple[str, str], ...] = ()
    plugins: tuple[str, ...] = ()
    #: What is known before each episode starts: (name, variable, P(e | each state)) of each hard or virtual
    #: evidence; the truth is drawn given it and the planner starts from it.
    evidence: tuple[tuple[str, str, tuple[float, ...]], ...] = ()
    #: Learning while working (``--learn``): the episodes of each sample point are then one robot's, in order,
    #: each planned with what the ones before taught it (:meth:`chain`).
    learning: Learning | None = None
    #: Worn models (``--wear``): episode k of a point wears them at age k.
    wear: tuple[Wear, ...] = ()
    #: Plan with the worn tables as they truly are (``--oracle``).
    oracle: bool = False

    key_columns = ("seed",)
    #: Episodes of a task's model world take half a millisecond or so: a batch is about half a second, long
    #: enough that Dask's round trip per batch costs a few per cent (a 256 batch cost about 8).
    batch_size = 1024

    def __post_init__(self) -> None:
        object.__setattr__(self, "requests", tuple(self.requests))
        object.__setattr__(self, "truth", tuple(dict(self.truth).items()))
        object.__setattr__(self, "state", tuple((k, float(v)) for k, v in dict(self.state).items()))
        object.__setattr__(self, "modules", tuple(dict(self.modules).items()))
        object.__setattr__(self, "plugins", tuple(self.plugins))
        object.__setattr__(self, "evidence", tuple((n, v, tuple(float(p) for p in lik)) for n, v, lik in self.evidence))
        object.__setattr__(self, "wear", tuple(self.wear))
        if self.oracle and self.learning is not None:
            raise ValueError("an oracle knows the true tables; it does not learn them")

    @property
    def sequential(self) -> bool:
        """Whether each episode depends on the ones before (a learning robot's): they run in order, in one
        process (:meth:`chain`), not as independent batches."""
        return self.learning is not None

    def age(self, spec: TaskEpisodeSpec) -> int:
        """The robot's age at ``spec``: the episodes of its sample point before it."""
        return spec.seed - self.seed

    def findings(self) -> tuple[Finding, ...]:
        """The evidence as findings."""
        return tuple(Finding(n, (v,), np.array(lik)) for n, v, lik in self.evidence)

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(p.name for p in self.perturbations)

    def size(self) -> int:
        return sample_size(self.perturbations, self.samples) * self.runs

    def episodes(self) -> Iterator[TaskEpisodeSpec]:
        """Every episode, point by point, run by run, made as they are taken."""
        return (TaskEpisodeSpec(self.seed + k, point)
                for point in sample_points(self.perturbations, self.samples, self.seed) for k in range(self.runs))

    def columns(self) -> tuple[Column, ...]:
        return TASK_COLUMNS

    def meta(self, files_digest: str) -> dict[str, Any]:
        meta: dict[str, Any] = {"world": self.world, "task": self.task, "requests": [r.label() for r in self.requests],
                                "truth": dict(self.truth), "state": dict(self.state), "files": files_digest,
                                "parameters": list(self.names)}
        if self.modules or self.plugins:
            meta.update(modules=dict(self.modules), plugins=list(self.plugins))
        if self.evidence:  # a study without evidence keeps the identity it had before evidence was a field
            meta["evidence"] = [{"name": n, "variable": v, "likelihood": list(lik)} for n, v, lik in self.evidence]
        if self.learning is not None:
            meta["learning"] = self.learning.to_json()
        if self.wear:
            meta["wear"] = {w.model: w.rate for w in self.wear}
        if self.oracle:
            meta["oracle"] = True
        return meta

    def key(self, spec: TaskEpisodeSpec, files_digest: str) -> str:
        return self._key(files_digest, spec.seed, [s.value for s in spec.settings])

    def row_key(self, row: Mapping[str, Any], files_digest: str) -> str:
        return self._key(files_digest, row["seed"], [row[n] for n in self.names])

    def _key(self, files_digest: str, seed: int, values: Sequence[float]) -> str:
        text = f"[{_identity(self, files_digest)}, {int(seed)}, {hex_list(values)}]"
        return hashlib.sha256(text.encode()).hexdigest()

    def rows(self, specs: Sequence[TaskEpisodeSpec], descriptions: "Descriptions", engine: str) -> list[dict]:
        """Run ``specs`` one after another on one event loop, with one compiler and one memo: the tables
        and decisions the episodes share are made once.  A learning study's episodes are :meth:`chain`'s."""
        if self.sequential:
            return list(self.chain(descriptions, engine, {}, "", specs))
        shared, evidence = _shared(descriptions, self, engine), self.findings()

        async def run_all() -> list[dict]:
            return [await self._episode(descriptions, engine, spec, Lifelong(None, self.wear, self.age(spec),
                                                                             self.oracle), shared, evidence)
                    for spec in specs]

        return asyncio.run(run_all())

    async def _episode(self, descriptions: "Descriptions", engine: str, spec: TaskEpisodeSpec, lifelong: Lifelong,
                       shared: tuple, evidence: tuple[Finding, ...]) -> dict:
        """The row of one episode, with this process's compiler, memo and plug-ins (``shared``)."""
        compiler, memo, world, modules = shared
        started = time.perf_counter()
        run = await task_episode(descriptions, self.task, self.requests, dict(self.state), dict(self.truth),
                                 spec.seed, PlannerConfig(settings=spec.settings, engine=engine), EventLog(keep=False),
                                 compiler=compiler, memo=memo, world=world, modules=modules,
                                 evidence=evidence, lifelong=lifelong)
        row = {"seed": spec.seed, "truth": ",".join(qualified(v, s) for v, s in run.truth.states.items()),
               "actions": ",".join(run.result.actions), "actuator_action": run.result.actuator_action,
               "utility": run.utility, "sensing_cost": run.sensing_cost, "delta": run.delta,
               "clairvoyant_utility": run.clairvoyant_utility, "right": run.right,
               "sensing_time": float(run.result.sensing_time), "wall_time": time.perf_counter() - started,
               "reports": report_records(run.result)}
        row.update({s.name: s.value for s in spec.settings})
        return row

    def _lived(self, descriptions: "Descriptions", engine: str, kept: Mapping[str, Mapping[str, Any]],
               files_digest: str, specs: Iterable[TaskEpisodeSpec]) -> Iterator[tuple[dict | None, "Tracking"]]:
        """A learning study's robots, episode by episode in order (each sample point one robot from the files'
        tables): an episode whose row is ``kept`` (by its key) is learned from again as its row says, the
        others run.  Yields the row of each that ran (None for a kept one) and what the robot knows after it."""
        from sensorplan.learning.online import Observed, observed, start

        if self.learning is None:
            raise ValueError("the study does not learn")
        setup = self.learning
        shared, evidence = _shared(descriptions, self, engine), self.findings()
        fresh = start(descriptions, self.task, dict(self.state), setup.strength, setup.forget, setup.bins)
        tracking = fresh
        loop = asyncio.new_event_loop()
        try:
            for spec in specs:
                if self.age(spec) == 0:
                    tracking = fresh
                row = kept.get(self.key(spec, files_digest)) if kept else None
                ran = None
                if row is None:
                    lifelong = Lifelong(tracking, self.wear, self.age(spec))
                    row = ran = loop.run_until_complete(self._episode(descriptions, engine, spec, lifelong, shared,
                                                                      evidence))
                tracking = observed(tracking, shared[0], Observed.of_row(row), evidence)
                yield ran, tracking
        finally:
            loop.close()

    def chain(self, descriptions: "Descriptions", engine: str, kept: Mapping[str, Mapping[str, Any]],
              files_digest: str, specs: Sequence[TaskEpisodeSpec] | None = None) -> Iterator[dict]:
        """A learning study's episodes in order (:meth:`_lived`), the kept ones learned from again as their
        rows say; yields the rows of those that ran.  ``specs`` (default: every episode) must start a point's
        chain."""
        for ran, _ in self._lived(descriptions, engine, kept, files_digest,
                                  specs if specs is not None else self.episodes()):
            if ran is not None:
                yield ran

    def learned(self, descriptions: "Descriptions", engine: str, rows: Any, files_digest: str) -> "Tracking":
        """What the last sample point's robot has learned by the end of ``rows`` (a learning study's, every
        episode of that point kept): its chain learned again from the rows, in order."""
        last = sample_points(self.perturbations, self.samples, self.seed)[-1]
        kept = {self.row_key(r, files_digest): r for r in rows_table(rows).to_pylist()}
        specs = [TaskEpisodeSpec(self.seed + k, last) for k in range(self.runs)]
        tracking = None
        for _, tracking in self._lived(descriptions, engine, kept, files_digest, specs):
            pass
        if tracking is None:
            raise ValueError("the study has no episodes")
        return tracking


#: Compiled problems a worker's compiler keeps: a task's episodes revisit a few states and reports.
KEEP = 512

#: What a worker keeps for a study's batches: its compiler, memo and plug-ins' factories, by the
#: descriptions (the worker's own, loaded once), task, engine and plug-ins.
_SHARED: dict[tuple, tuple] = {}


def _shared(descriptions: "Descriptions", study: TaskStudy, engine: str) -> tuple:
    """The compiler, memo, world factory and module factories this process keeps for ``study``: a worker's
    batches share them (finding the plug-ins alone takes longer than a batch's first episodes)."""
    key = (id(descriptions), study.task, engine, study.world, study.modules, study.plugins)
    found = _SHARED.get(key)
    if found is None or found[0] is not descriptions:
        if len(_SHARED) >= 4:
            _SHARED.pop(next(iter(_SHARED)))
        plugins = Plugins.find(study.plugins)
        found = _SHARED[key] = (descriptions, TaskCompiler(descriptions, study.task, engine, keep=KEEP),
                                DecisionMemo(),
                                plugins.world_factory(study.world), plugins.module_factories(dict(study.modules)))
    return found[1:]


@functools.lru_cache(maxsize=16)
def _identity(study: TaskStudy, files_digest: str) -> str:
    """What the study is, as the JSON text of a string, made once for all its episodes' keys."""
    return json.dumps(json.dumps(study.meta(files_digest), sort_keys=True))


def net_value(row: Mapping[str, Any]) -> float:
    """U - Delta * cost of one episode: what the action realised, less the sensing at the task's rate."""
    return float(row["utility"]) - float(row["delta"]) * float(row["sensing_cost"])


def net_values(rows: Any) -> np.ndarray:
    """U - Delta * cost of every episode of ``rows`` (a table, or a sequence of rows), in columns."""
    table = rows_table(rows)
    if table.num_rows == 0:
        return np.zeros(0)
    utility, delta, cost = (np.asarray(table.column(c).to_numpy(zero_copy_only=False), dtype=float)
                            for c in ("utility", "delta", "sensing_cost"))
    return utility - delta * cost


#: What a task study's Sobol' indices are of (each sample point's mean over its episodes).
TASK_OUTPUTS = MappingProxyType({"net_value": net_values, "right_rate": column_floats("right")})


@dataclass(frozen=True)
class Lookahead:
    """``sensorplan lookahead``'s values of the same task from its start: the planner's myopic rule's plan
    and the optimal plan, each E[U(final action)] - Delta * E[total cost] (sec. 4.5)."""

    horizon: int
    myopic: float
    optimal: float


@dataclass(frozen=True)
class TaskSummary:
    """A task study's episodes summed up: the mean of U - Delta * cost with its 95 % interval, and more."""

    episodes: int
    mean: float
    sd: float
    low: float
    high: float
    utility: float
    sensing_cost: float
    right: int
    right_low: float
    right_high: float
    sequence: str
    sequence_count: int
    actuator_action: str
    sensing_time: float
    lookahead: Lookahead | None = None

    @property
    def myopic_inside(self) -> bool | None:
        """Whether lookahead's myopic value is inside the interval (None: no lookahead to compare with)."""
        return None if self.lookahead is None else self.low <= self.lookahead.myopic <= self.high

    def to_json(self) -> dict[str, Any]:
        return {"episodes": self.episodes, "mean_net_value": self.mean, "sd": self.sd,
                "ci_95": [self.low, self.high], "mean_utility": self.utility,
                "mean_sensing_cost": self.sensing_cost, "right": self.right,
                "right_rate": self.right / self.episodes if self.episodes else math.nan,
                "wilson_95": [self.right_low, self.right_high],
                "sequence": self.sequence.split(",") if self.sequence else [],
                "sequence_frequency": self.sequence_count / self.episodes if self.episodes else math.nan,
                "actuator_action": self.actuator_action, "mean_sensing_time": self.sensing_time,
                "lookahead": None if self.lookahead is None else {
                    "horizon": self.lookahead.horizon, "myopic": self.lookahead.myopic,
                    "optimal": self.lookahead.optimal, "myopic_inside": self.myopic_inside}}


def mean_interval(values: Sequence[float] | np.ndarray, z: float = Z95) -> tuple[float, float, float, float]:
    """The mean, the sample standard deviation and the normal 95 % interval of the mean.

    >>> [round(x, 4) for x in mean_interval([1.0, 2.0, 3.0, 4.0])]
    [2.5, 1.291, 1.2348, 3.7652]
    >>> mean_interval([5.0])
    (5.0, nan, -inf, inf)
    """
    n = len(values)
    if n == 0:
        return math.nan, math.nan, -math.inf, math.inf
    mean = float(np.mean(values))
    if n == 1:
        return mean, math.nan, -math.inf, math.inf
    sd = float(np.std(values, ddof=1))
    half = z * sd / math.sqrt(n)
    return mean, sd, mean - half, mean + half


def summarise(rows: Any, lookahead: Lookahead | None = None) -> TaskSummary:
    """The rows of a task study (a table, or a sequence of rows) summed up in columns; the most frequent
    sequence and action tie to the first in sorted order."""
    table = rows_table(rows)
    net = net_values(table)
    mean, sd, low, high = mean_interval(net)
    n = table.num_rows
    right = int(column_floats("right")(table).sum()) if n else 0
    right_low, right_high = wilson(right, n)
    sequence, count = most_frequent(table, [], "actions").get((), ("", 0))
    action = most_frequent(table, [], "actuator_action").get((), ("", 0))[0]

    def average(name: str) -> float:
        return float(np.mean(column_floats(name)(table))) if n else math.nan

    return TaskSummary(n, mean, sd, low, high, average("utility"), average("sensing_cost"), right,
                       right_low, right_high, sequence, count, action, average("sensing_time"), lookahead)


def lookahead_values(descriptions: "Descriptions", study: TaskStudy, engine: str = "auto") -> Lookahead:
    """Lookahead's myopic and optimal values of the study's task from its start (given its evidence), over all
    its requests.

    The planner's rule is valued in the task's semantics, each request once, one at
    a time: the planner's mean must agree with the myopic value when its requests
    run one at a time (one token), and the optimal value bounds every plan.
    Raises :class:`~sensorplan.influence.limits.TooLarge` when the plan has too many beliefs.
    """
    from sensorplan.descriptions.compile import State
    from sensorplan.influence.lookahead import myopic_plan, optimal_plan

    compiled = TaskCompiler(descriptions, study.task, engine).compile(State(dict(study.state), {}, study.findings()),
                                                                      study.requests)
    problem = compiled.problem
    horizon = len(problem.sensing)
    return Lookahead(horizon, myopic_plan(problem, horizon, engine, problem.semantics).value,
                     optimal_plan(problem, horizon, engine).value)
