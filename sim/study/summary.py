"""A study's rows summed up: per door cell the right-action rate with its Wilson interval and the most
frequent sequence (Table 7.2's style), and with perturbed parameters their Sobol' indices (SALib)."""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from types import MappingProxyType

import numpy as np

from .design import Design, StudyDesign, salib_problem, saltelli_sample

#: The normal quantile of a two-sided 95 % interval.
Z95 = 1.959963984540054


def wilson(successes: int, n: int, z: float = Z95) -> tuple[float, float]:
    """The Wilson score interval of a binomial proportion (95 % by default).

    >>> [round(x, 4) for x in wilson(9, 10)]
    [0.5958, 0.9821]
    >>> wilson(0, 0)
    (0.0, 1.0)
    """
    if n == 0:
        return 0.0, 1.0
    p = successes / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    # At p = 0 or 1 the bound is exactly 0 or 1; round-off must not move it inside the rate.
    return (0.0 if successes == 0 else max(0.0, centre - half)), (1.0 if successes == n else min(1.0, centre + half))


@dataclass(frozen=True)
class Cell:
    """One (beta, uncertainty) cell of a study: its episodes, right actions, and most frequent sequence."""

    beta: float
    uncertainty: float
    episodes: int
    right: int
    low: float
    high: float
    sequence: str
    sequence_count: int
    actuator_action: str
    sensing_time: float

    @property
    def rate(self) -> float:
        return self.right / self.episodes if self.episodes else math.nan

    def to_json(self) -> dict:
        return {"beta": self.beta, "uncertainty": self.uncertainty, "episodes": self.episodes, "right": self.right,
                "right_rate": self.rate, "wilson_95": [self.low, self.high], "sequence": self.sequence.split(",")
                if self.sequence else [], "sequence_frequency": self.sequence_count / self.episodes
                if self.episodes else math.nan, "actuator_action": self.actuator_action,
                "mean_sensing_time": self.sensing_time}


def cells(rows: Sequence[dict], design: StudyDesign) -> list[Cell]:
    """Every cell of the design, in its order, from the rows that belong to it."""
    by_cell: dict[tuple[float, float], list[dict]] = {}
    for r in rows:
        by_cell.setdefault((r["beta"], r["uncertainty"]), []).append(r)
    out = []
    for b in design.betas:
        for u in design.uncertainties:
            mine = by_cell.get((b, u), [])
            right = sum(bool(r["right"]) for r in mine)
            sequences = Counter(r["actions"] for r in mine)
            actions = Counter(r["actuator_action"] for r in mine)
            # The most frequent, ties to the first in sorted order, so the summary does not depend on row order.
            sequence, count = min(sequences.items(), key=lambda kv: (-kv[1], kv[0]), default=("", 0))
            action = min(actions.items(), key=lambda kv: (-kv[1], kv[0]), default=("", 0))[0]
            low, high = wilson(right, len(mine))
            time_mean = float(np.mean([r["sensing_time"] for r in mine])) if mine else math.nan
            out.append(Cell(b, u, len(mine), right, low, high, sequence, count, action, time_mean))
    return out


@dataclass(frozen=True)
class Indices:
    """Sobol' first- and total-order indices of one output, with SALib's 95 % confidence half-widths."""

    output: str
    names: tuple[str, ...]
    first: tuple[float, ...]
    first_conf: tuple[float, ...]
    total: tuple[float, ...]
    total_conf: tuple[float, ...]

    def to_json(self) -> dict:
        return {n: {"S1": s1, "S1_conf": c1, "ST": st, "ST_conf": ct}
                for n, s1, c1, st, ct in zip(self.names, self.first, self.first_conf, self.total, self.total_conf)}


#: What the door study's Sobol' indices are of: each sample point's mean of these, over its episodes.
DOOR_OUTPUTS: Mapping[str, Callable[[Mapping], float]] = MappingProxyType({
    "right_rate": lambda row: float(bool(row["right"])),
    "sensing_time": lambda row: float(row["sensing_time"]),
})


def point_outputs(rows: Sequence[dict], design: Design,
                  outputs: Mapping[str, Callable[[Mapping], float]] = DOOR_OUTPUTS) -> dict[str, np.ndarray]:
    """Each output's mean over the episodes of every sample point, in the sample's order."""
    names = design.names
    by_point: dict[tuple[float, ...], list[dict]] = {}
    for r in rows:
        by_point.setdefault(tuple(float(r[n]) for n in names), []).append(r)
    means: dict[str, list[float]] = {name: [] for name in outputs}
    for row in saltelli_sample(design.perturbations, design.samples, design.seed):
        mine = by_point.get(tuple(float(v) for v in row), [])
        if not mine:
            raise ValueError("the study is not finished: a sample point has no episodes yet")
        for name, value in outputs.items():
            means[name].append(float(np.mean([value(r) for r in mine])))
    return {name: np.array(values, dtype=float) for name, values in means.items()}


def sobol_indices(rows: Sequence[dict], design: Design,
                  outputs: Mapping[str, Callable[[Mapping], float]] = DOOR_OUTPUTS) -> list[Indices]:
    """Sobol' indices of each output's point means (SALib, Saltelli's estimators)."""
    from SALib.analyze import sobol

    out = []
    for name, y in point_outputs(rows, design, outputs).items():
        if np.allclose(y, y[0]):
            zeros = tuple(0.0 for _ in design.names)
            out.append(Indices(name, design.names, zeros, zeros, zeros, zeros))
            continue
        s = sobol.analyze(salib_problem(design.perturbations), y, calc_second_order=False, seed=design.seed,
                          print_to_console=False)
        out.append(Indices(name, design.names, *(tuple(float(v) for v in s[k])
                                                 for k in ("S1", "S1_conf", "ST", "ST_conf"))))
    return out
