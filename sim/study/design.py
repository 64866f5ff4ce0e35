"""Which episodes a study has, and the key that names each one whatever runs it.

A study crosses door angles, uncertainties and ``runs`` seeds: episode k of a cell
uses seed S + k.  With perturbed parameters, every point of a Saltelli sample (K
base samples, K (D + 2) points for D parameters, SALib's Sobol' sequence) runs the
whole grid with the same seeds, so that the points differ only in the parameters.
An episode's key is a hash of everything that decides its row: the world, the
description files, beta, the uncertainty, the seed and the parameters' values.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from sensorplan.planner.perturb import Setting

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
    >>> len(d.episodes()), [e.seed for e in d.episodes()][:3]
    (6, [10, 11, 12])
    >>> p = StudyDesign("model", (5.0,), (0.05,), 1, 0, (Perturbation("delta", 0.01, 0.1),), samples=4)
    >>> len(p.points()), len(p.episodes())
    (12, 12)
    """

    world: str
    betas: tuple[float, ...]
    uncertainties: tuple[float, ...]
    runs: int
    seed: int
    perturbations: tuple[Perturbation, ...] = ()
    samples: int = 0

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(p.name for p in self.perturbations)

    def salib_problem(self) -> dict:
        """The parameters as SALib describes a problem."""
        return {"num_vars": len(self.perturbations), "names": list(self.names),
                "bounds": [[p.low, p.high] for p in self.perturbations]}

    def sample(self) -> np.ndarray:
        """The Saltelli sample (SALib's Sobol' sampler, no second-order terms), one row per point."""
        if not self.perturbations:
            return np.zeros((1, 0))
        from SALib.sample import sobol

        return sobol.sample(self.salib_problem(), self.samples, calc_second_order=False, seed=self.seed)

    def points(self) -> list[tuple[Setting, ...]]:
        """The settings of every sample point, in the sample's order (one empty point without perturbations)."""
        return [tuple(Setting(n, float(v)) for n, v in zip(self.names, row)) for row in self.sample()]

    def size(self) -> int:
        """How many episodes the study has, without making them."""
        points = self.samples * (len(self.perturbations) + 2) if self.perturbations else 1
        return points * len(self.betas) * len(self.uncertainties) * self.runs

    def episodes(self) -> list[EpisodeSpec]:
        """Every episode, point by point, cell by cell, run by run."""
        return [EpisodeSpec(b, u, self.seed + k, point)
                for point in self.points() for b in self.betas for u in self.uncertainties
                for k in range(self.runs)]


def episode_key(world: str, files_digest: str, beta: float, uncertainty: float, seed: int,
                values: Sequence[float]) -> str:
    """The hash that names an episode: its world, its files and its inputs (floats to the last bit).

    >>> episode_key("model", "x", 5.0, 0.05, 3, ()) == episode_key("model", "x", 5.0, 0.05, 3, ())
    True
    """
    text = json.dumps([world, files_digest, float(beta).hex(), float(uncertainty).hex(), int(seed),
                       [float(v).hex() for v in values]])
    return hashlib.sha256(text.encode()).hexdigest()


def spec_key(spec: EpisodeSpec, world: str, files_digest: str) -> str:
    """:func:`episode_key` of a spec."""
    return episode_key(world, files_digest, spec.beta, spec.uncertainty, spec.seed, [s.value for s in spec.settings])
