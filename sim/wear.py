"""Sensors that wear (sec. 9.2): a module's reports drift toward uninformative as the episodes go by.

``--wear MODEL:RATE`` wears the sensors of MODEL's requests: at age e (the episodes
the robot has run before this one) a fraction w = min(1, RATE * e) of its reports
carry no information, each replaced by one of the model's reports drawn uniformly.
Its true table is then (1 - w) P(x | z) + w / |X|, in any world: the model world's
drawn reports and the pybullet world's sensed ones wear alike, since the wear is
the world's, applied to what a module reports, and the module never knows it.

The draws are the episode's own (:func:`wear_rng`), apart from the world's, so
that runs with and without wear, or with other planners, see the same truths.
:func:`oracle` is what a planner that knows the true current tables plans with.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from sensorplan.planner.modules import Grant, Link, PurposiveModule

if TYPE_CHECKING:
    from sensorplan.descriptions.loader import Descriptions
    from sensorplan.descriptions.model import Request
    from sensorplan.planner.grants import Decision

#: The largest wear rate per episode (a sensor worn out in one episode).
MAX_RATE = 1.0


@dataclass(frozen=True)
class Wear:
    """A model whose sensors wear by ``rate`` per episode, linearly, to uninformative.

    Examples
    --------
    >>> w = Wear.parse("thermo:0.002")
    >>> w.model, w.fraction(0), w.fraction(250), w.fraction(1000)
    ('thermo', 0.0, 0.5, 1.0)
    """

    model: str
    rate: float

    def __post_init__(self) -> None:
        if not (math.isfinite(self.rate) and 0.0 <= self.rate <= MAX_RATE):
            raise ValueError(f"{self.model}: the rate {self.rate!r} is not from 0 to {MAX_RATE:g} per episode")

    @classmethod
    def parse(cls, text: str) -> "Wear":
        """``MODEL:RATE``; a ``ValueError`` says what is wrong."""
        model, sep, rate = text.rpartition(":")
        model = model.strip()
        if not sep or not model:
            raise ValueError(f"{text[:80]!r} is not MODEL:RATE (e.g. thermo:0.001)")
        try:
            value = float(rate)
        except ValueError:
            raise ValueError(f"{model}: {rate.strip()[:40]!r} is not a number") from None
        return cls(model, value)

    def fraction(self, age: int) -> float:
        """w at ``age`` episodes: the share of reports that carry no information."""
        return min(1.0, self.rate * age)


def check_wear(descriptions: "Descriptions", task: str, wear: Sequence[Wear]) -> None:
    """Each worn model is one of the task's, named once; a ``ValueError`` names the one that is not."""
    from sensorplan.descriptions.suggestions import Suggestions

    of_task = [m.name for m in descriptions.models_for(descriptions.task(task))]
    seen: set[str] = set()
    for w in wear:
        if w.model not in of_task:
            raise ValueError(f"task {task} has no model {w.model!r}{Suggestions(of_task).hint(w.model)}")
        if w.model in seen:
            raise ValueError(f"model {w.model} is worn twice")
        seen.add(w.model)


def wear_rng(seed: int) -> np.random.Generator:
    """The episode's wear draws, apart from its world's."""
    return np.random.default_rng([seed, 0x57EA2])


class _WornLink:
    """A module's line through which a worn model's report arrives worn: what the module posts otherwise."""

    __slots__ = ("_link", "_reports", "_fraction", "_rng")

    def __init__(self, link: Link, reports: Mapping[str, tuple[str, ...]], fraction: Mapping[str, float],
                 rng: np.random.Generator) -> None:
        self._link, self._reports, self._fraction, self._rng = link, reports, fraction, rng

    @property
    def module(self) -> str:
        return self._link.module

    @property
    def token(self) -> object:
        return self._link.token

    @property
    def open(self) -> bool:
        return self._link.open

    def now(self) -> float:
        return self._link.now()

    def request(self, request: "Request", delay: float = 0.0) -> None:
        self._link.request(request, delay)

    def report(self, grant: Grant, report: str, delay: float, changes: Mapping[str, float] | None = None) -> None:
        model = grant.request.model
        w = self._fraction.get(model, 0.0)
        if w > 0.0 and self._rng.random() < w:
            reports = self._reports[model]
            report = reports[int(self._rng.integers(len(reports)))]
        self._link.report(grant, report, delay, changes)


class WornModule:
    """A module whose worn models' reports arrive worn; everything else is the module's own."""

    def __init__(self, module: PurposiveModule, reports: Mapping[str, tuple[str, ...]],
                 fraction: Mapping[str, float], rng: np.random.Generator) -> None:
        self._module, self._reports, self._fraction, self._rng = module, reports, fraction, rng

    @property
    def name(self) -> str:
        return self._module.name

    def _line(self, link: Link) -> Link:
        return _WornLink(link, self._reports, self._fraction, self._rng)  # type: ignore[return-value]

    def start(self, link: Link) -> None:
        self._module.start(link)

    def granted(self, grant: Grant, link: Link) -> None:
        self._module.granted(grant, self._line(link))

    def rejected(self, request: "Request", decision: "Decision", link: Link) -> None:
        self._module.rejected(request, decision, link)

    def preempted(self, grant: Grant, link: Link) -> None:
        self._module.preempted(grant, link)

    def updated(self, link: Link) -> None:
        self._module.updated(link)

    def stop(self, link: Link) -> None:
        self._module.stop(link)


def worn(modules: Sequence[PurposiveModule], descriptions: "Descriptions", wear: Sequence[Wear], age: int,
         rng: np.random.Generator) -> list[PurposiveModule]:
    """``modules`` with the worn models' reports worn at ``age`` (the modules as they are when nothing is)."""
    fraction = {w.model: w.fraction(age) for w in wear if w.fraction(age) > 0.0}
    if not fraction:
        return list(modules)
    reports = {m: descriptions.models[m].report_names() for m in fraction}
    return [WornModule(m, reports, fraction, rng) for m in modules]


def oracle(descriptions: "Descriptions", wear: Sequence[Wear], age: int) -> "Descriptions":
    """What a planner that knows the true current tables plans with: each worn model's table
    (1 - w) P(x | z) + w / |X| at ``age``, in every state (the files' expressions, mixed).

    Examples
    --------
    >>> from sensorplan.descriptions import load_library
    >>> d = oracle(load_library("factory"), [Wear("thermo", 0.001)], 500)
    >>> d.models["thermo"].probs[("runs_hot", "machine_ok")].evaluate({})   # 0.5 * 0.1 + 0.5 / 2
    0.3
    """
    from sensorplan.descriptions.replaced import with_tables

    tables = {}
    for w in wear:
        f = w.fraction(age)
        if f <= 0.0:
            continue
        model = descriptions.models[w.model]
        n = len(model.reports)
        tables[w.model] = {key: f"{1.0 - f!r} * ({e.source}) + {f / n!r}" for key, e in model.probs.items()}
    return with_tables(descriptions, tables) if tables else descriptions
