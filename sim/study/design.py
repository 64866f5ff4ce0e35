"""Which episodes a study has, the key that names each one whatever runs it, and the row each gives.

A study is a :class:`Design`: the door study here (:class:`StudyDesign`), and a
study of any task in its model world (:mod:`.task_study`).  Everything else (the
store, the cluster, the runner) sees a study only through that protocol.

The door study crosses door angles, uncertainties and ``runs`` seeds: episode k of a cell
uses seed S + k.  With perturbed parameters, every point of a Saltelli sample (K
base samples, K (D + 2) points for D parameters, SALib's Sobol' sequence) runs the
whole grid with the same seeds, so that the points differ only in the parameters.
An episode's key is a hash of everything that decides its row: the world, the
description files, beta, the uncertainty, the seed and the parameters' values.
"""

from __future__ import annotations

import asyncio
import functools
import hashlib
import json
import time
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np

from sensorplan.descriptions.variables import qualified
from sensorplan.learning.samples import report_records
from sensorplan.planner.control import PlannerConfig
from sensorplan.planner.perturb import Setting

from ..door import door_episode
from ..facts import TASK, door_closed

if TYPE_CHECKING:
    from sensorplan.descriptions.loader import Descriptions

    from ..task_episode import PlannerFactory

#: Episodes one study may have, so that a typo in a range cannot ask for years of work.
MAX_EPISODES = 1_000_000
#: Base samples of a Saltelli design at most (K); a power of two, as Sobol' sequences want.
MAX_SAMPLES = 2**14


@dataclass(frozen=True)
class Perturbation:
    """A parameter of the task varied over [low, high] (named as ``sensorplan sensitivity`` names it)."""

    name: str
    low: float
    high: float


#: A row's column: its name and its kind (``float``, ``int``, ``str`` or ``bool``).
Column = tuple[str, str]


class Design(Protocol):
    """What the store, the cluster and the runner need of a study.

    A design is plain data (it goes to the workers as it is); ``rows`` is the work
    a worker does with it.
    """

    world: str
    seed: int
    perturbations: tuple[Perturbation, ...]
    samples: int

    @property
    def names(self) -> tuple[str, ...]:
        """The perturbed parameters, in order: one float column each, after :meth:`columns`."""

    #: Episodes a worker is given at a time.
    batch_size: int
    #: The columns :meth:`row_key` reads.
    key_columns: tuple[str, ...]

    def size(self) -> int:
        """How many episodes the study has, without making them."""

    def episodes(self) -> Iterator[Any]:
        """Every episode, in order, made as they are taken (a study at its limit has a million)."""

    def columns(self) -> tuple[Column, ...]:
        """The columns every row has, in order, before the perturbed parameters."""

    def meta(self, files_digest: str) -> dict[str, Any]:
        """What the study is, as the folder records it: a folder holds rows of one study only."""

    def key(self, spec: Any, files_digest: str) -> str:
        """The hash that names an episode, from what decides its row."""

    def row_key(self, row: Mapping[str, Any], files_digest: str) -> str:
        """:meth:`key` of the episode a row came from, read from the row."""

    def rows(self, specs: Sequence[Any], descriptions: "Descriptions", engine: str) -> list[dict[str, Any]]:
        """Run ``specs``, valued by ``engine``: one row each, in order."""


def salib_problem(perturbations: Sequence[Perturbation]) -> dict:
    """The parameters as SALib describes a problem."""
    return {"num_vars": len(perturbations), "names": [p.name for p in perturbations],
            "bounds": [[p.low, p.high] for p in perturbations]}


def saltelli_sample(perturbations: Sequence[Perturbation], samples: int, seed: int) -> np.ndarray:
    """The Saltelli sample (SALib's Sobol' sampler, no second-order terms), one row per point."""
    if not perturbations:
        return np.zeros((1, 0))
    from SALib.sample import sobol

    return sobol.sample(salib_problem(perturbations), samples, calc_second_order=False, seed=seed)


def sample_points(perturbations: Sequence[Perturbation], samples: int, seed: int) -> list[tuple[Setting, ...]]:
    """The settings of every sample point, in the sample's order (one empty point without perturbations)."""
    names = [p.name for p in perturbations]
    return [tuple(Setting(n, float(v)) for n, v in zip(names, row))
            for row in saltelli_sample(perturbations, samples, seed)]


def sample_size(perturbations: Sequence[Perturbation], samples: int) -> int:
    """How many sample points: K (D + 2) for D parameters, one without."""
    return samples * (len(perturbations) + 2) if perturbations else 1


#: The columns of a door study's rows, in order, before one column per perturbed parameter.
COLUMNS: tuple[Column, ...] = (
    ("beta", "float"), ("uncertainty", "float"), ("seed", "int"), ("actions", "str"), ("actuator_action", "str"),
    ("right", "bool"), ("sensing_time", "float"), ("wall_time", "float"), ("final_error", "float"),
    ("truth", "str"), ("utility", "float"), ("reports", "reports"))


@dataclass(frozen=True)
class EpisodeSpec:
    """One episode: a door at ``beta`` degrees, ``uncertainty`` metres on arrival, a seed, the settings."""

    beta: float
    uncertainty: float
    seed: int
    settings: tuple[Setting, ...] = ()


@dataclass(frozen=True)
class StudyDesign:
    """A study's grid, its runs and seed, and the parameters it perturbs with K Saltelli base samples.

    Examples
    --------
    >>> d = StudyDesign("model", (5.0, 90.0), (0.05,), runs=3, seed=10)
    >>> len(list(d.episodes())), [e.seed for e in d.episodes()][:3]
    (6, [10, 11, 12])
    >>> p = StudyDesign("model", (5.0,), (0.05,), 1, 0, (Perturbation("delta", 0.01, 0.1),), samples=4)
    >>> len(p.points()), len(list(p.episodes()))
    (12, 12)
    """

    world: str
    betas: tuple[float, ...]
    uncertainties: tuple[float, ...]
    runs: int
    seed: int
    perturbations: tuple[Perturbation, ...] = ()
    samples: int = 0
    #: The door task of the files, its modules cut down to these (empty: all of them), and whether the hand
    #: rules plan in place of the sensor planner (ch. 8's comparison, :mod:`sensorplan.sim.bag.configurations`).
    task: str = TASK
    modules: tuple[str, ...] = ()
    rules: bool = False

    key_columns = ("beta", "uncertainty", "seed")

    @property
    def variant(self) -> str:
        """What the task, modules and planner are when they are not the paper's door study's ('' when they are):
        part of every key and of the folder's record, so that two planners' rows never mix."""
        if (self.task, self.modules, self.rules) == (TASK, (), False):
            return ""
        return json.dumps([self.task, list(self.modules), "rules" if self.rules else "planner"])

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(p.name for p in self.perturbations)

    @property
    def batch_size(self) -> int:
        """A pybullet episode is long, so its batches are small: a worker killed loses little."""
        return 4 if self.world == "sim" else 32

    def salib_problem(self) -> dict:
        """The parameters as SALib describes a problem."""
        return salib_problem(self.perturbations)

    def sample(self) -> np.ndarray:
        """The Saltelli sample (SALib's Sobol' sampler, no second-order terms), one row per point."""
        return saltelli_sample(self.perturbations, self.samples, self.seed)

    def points(self) -> list[tuple[Setting, ...]]:
        """The settings of every sample point, in the sample's order (one empty point without perturbations)."""
        return sample_points(self.perturbations, self.samples, self.seed)

    def size(self) -> int:
        """How many episodes the study has, without making them."""
        return sample_size(self.perturbations, self.samples) * len(self.betas) * len(self.uncertainties) * self.runs

    def episodes(self) -> Iterator[EpisodeSpec]:
        """Every episode, point by point, cell by cell, run by run."""
        return (EpisodeSpec(b, u, self.seed + k, point)
                for point in self.points() for b in self.betas for u in self.uncertainties
                for k in range(self.runs))

    def columns(self) -> tuple[Column, ...]:
        return COLUMNS

    def meta(self, files_digest: str) -> dict[str, Any]:
        variant = {"variant": self.variant} if self.variant else {}
        return {"world": self.world, "files": files_digest, "parameters": list(self.names), **variant}

    def key(self, spec: EpisodeSpec, files_digest: str) -> str:
        return spec_key(spec, self.world + self.variant, files_digest)

    def row_key(self, row: Mapping[str, Any], files_digest: str) -> str:
        return episode_key(self.world + self.variant, files_digest, row["beta"], row["uncertainty"], row["seed"],
                           [row[n] for n in self.names])

    def rows(self, specs: Sequence[EpisodeSpec], descriptions: "Descriptions", engine: str) -> list[dict[str, Any]]:
        planner = None
        if self.modules:
            from sensorplan.descriptions.replaced import with_modules

            descriptions = with_modules(descriptions, self.task, self.modules)
        if self.rules:
            from ..bag.rules import RulePlanner

            planner = RulePlanner
        return [run_episode(spec, self.world, descriptions, engine, self.task, planner) for spec in specs]


def run_episode(spec: EpisodeSpec, world: str, descriptions: "Descriptions", engine: str = "auto", task: str = TASK,
                planner: "PlannerFactory | None" = None) -> dict:
    """The row of one door episode (see :data:`COLUMNS`), its settings' values under their names."""
    started = time.perf_counter()
    episode = asyncio.run(door_episode(spec.beta, spec.uncertainty, world, spec.seed, descriptions=descriptions,
                                       config=PlannerConfig(settings=spec.settings, engine=engine), shared=True,
                                       task=task, planner=planner))
    result = episode.result
    row = {
        "beta": spec.beta, "uncertainty": spec.uncertainty, "seed": spec.seed,
        "actions": ",".join(result.actions), "actuator_action": result.actuator_action,
        "right": result.actuator_action == ("abort" if door_closed(spec.beta) else "go"),
        "sensing_time": float(result.sensing_time), "wall_time": time.perf_counter() - started,
        "final_error": float(episode.final_error),
        "truth": ",".join(qualified(v, z) for v, z in episode.run.truth.states.items()),
        "utility": episode.run.utility, "reports": report_records(result),
    }
    row.update({s.name: s.value for s in spec.settings})
    return row


def episode_key(world: str, files_digest: str, beta: float, uncertainty: float, seed: int,
                values: Sequence[float]) -> str:
    """The hash that names an episode: its world, its files and its inputs (floats to the last bit).

    >>> episode_key("model", "x", 5.0, 0.05, 3, ()) == episode_key("model", "x", 5.0, 0.05, 3, ())
    True
    """
    text = (f'[{quoted(world)}, {quoted(files_digest)}, "{float(beta).hex()}", "{float(uncertainty).hex()}", '
            f'{int(seed)}, {hex_list(values)}]')
    return hashlib.sha256(text.encode()).hexdigest()


@functools.lru_cache(maxsize=64)
def quoted(text: str) -> str:
    """``text`` as a JSON string, made once: keys are hashed from JSON text (:func:`episode_key`)."""
    return json.dumps(text)


def hex_list(values: Sequence[float]) -> str:
    """The JSON text of the floats' exact hex forms, as ``json.dumps`` writes the list (a key's text is
    built directly: a million episodes' keys in a second or two, not seven)."""
    return "[" + ", ".join(f'"{float(v).hex()}"' for v in values) + "]"


def spec_key(spec: EpisodeSpec, world: str, files_digest: str) -> str:
    """:func:`episode_key` of a spec."""
    return episode_key(world, files_digest, spec.beta, spec.uncertainty, spec.seed, [s.value for s in spec.settings])
