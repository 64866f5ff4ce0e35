"""A study's rows summed up: per door cell the right-action rate with its Wilson interval and the most
frequent sequence (Table 7.2's style), and with perturbed parameters their Sobol' indices (SALib).

The rows are a pyarrow table, grouped and counted in columns (a study at its limit
has a million rows); a list of rows is taken as one at the boundary.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import TYPE_CHECKING, Any

import numpy as np

from .design import Design, StudyDesign, salib_problem, saltelli_sample

if TYPE_CHECKING:
    import pyarrow as pa

#: Rows as a summary takes them: a pyarrow table, or (at the boundary) a sequence of rows.
Rows = Any


def rows_table(rows: Rows) -> "pa.Table":
    """``rows`` as a pyarrow table (a table as it is; a sequence of row mappings made one)."""
    import pyarrow as pa

    if isinstance(rows, pa.Table):
        return rows
    return pa.Table.from_pylist(list(rows))


def most_frequent(table: "pa.Table", keys: Sequence[str], column: str) -> dict[tuple, tuple[str, int]]:
    """For each combination of ``keys``, the most frequent value of ``column`` and its count; ties go to the
    first in sorted order, so that a summary does not depend on the rows' order.

    >>> import pyarrow as pa
    >>> t = pa.table({"cell": [1, 1, 1, 2], "actions": ["b", "a", "b", "c"]})
    >>> most_frequent(t, ["cell"], "actions")
    {(1,): ('b', 2), (2,): ('c', 1)}
    """
    if table.num_rows == 0:
        return {}
    counts = table.group_by([*keys, column], use_threads=False).aggregate([([], "count_all")])
    out: dict[tuple, tuple[str, int]] = {}
    for row in counts.to_pylist():  # one per distinct (cell, value): few
        key, value, n = tuple(row[k] for k in keys), row[column], row["count_all"]
        best = out.get(key)
        if best is None or (-n, value) < (-best[1], best[0]):
            out[key] = (value, n)
    return out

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
    #: The module granted first most often ('' when none was), and how many episodes granted it first.
    first: str = ""
    first_count: int = 0
    #: Each module granted in the cell: the share of its episodes that granted it.
    chosen: Mapping[str, float] = field(default_factory=dict)

    @property
    def rate(self) -> float:
        return self.right / self.episodes if self.episodes else math.nan

    def to_json(self) -> dict:
        return {"beta": self.beta, "uncertainty": self.uncertainty, "episodes": self.episodes, "right": self.right,
                "right_rate": self.rate, "wilson_95": [self.low, self.high], "sequence": self.sequence.split(",")
                if self.sequence else [], "sequence_frequency": self.sequence_count / self.episodes
                if self.episodes else math.nan, "actuator_action": self.actuator_action,
                "mean_sensing_time": self.sensing_time, "first_module": self.first or None,
                "first_module_frequency": self.first_count / self.episodes if self.episodes else math.nan,
                "modules_chosen": dict(self.chosen)}


def cells(rows: Rows, design: StudyDesign) -> list[Cell]:
    """Every cell of the design, in its order, from the rows that belong to it (grouped in columns)."""
    import pyarrow.compute as pc

    table = rows_table(rows)
    keys = ["beta", "uncertainty"]
    found: dict[tuple, dict] = {}
    sequences: dict[tuple, tuple[str, int]] = {}
    actions: dict[tuple, tuple[str, int]] = {}
    firsts: dict[tuple, tuple[str, int]] = {}
    chosen: dict[tuple, dict[str, float]] = {}
    if table.num_rows:
        split = pc.split_pattern(table.column("actions"), ",")
        modules = sorted(m for m in pc.unique(pc.list_flatten(split)).to_pylist() if m)
        table = table.append_column("_right", pc.cast(table.column("right"), "int64"))
        table = table.append_column("_first", pc.list_element(split, 0))
        for k, m in enumerate(modules):  # granted in the episode: a whole name of its comma-joined actions
            granted = pc.match_substring_regex(table.column("actions"), f"(^|,){re.escape(m)}(,|$)")
            table = table.append_column(f"_m{k}", pc.cast(granted, "int64"))
        grouped = table.group_by(keys, use_threads=False).aggregate(
            [("_right", "sum"), ([], "count_all"), ("sensing_time", "mean"),
             *((f"_m{k}", "mean") for k in range(len(modules)))])
        found = {(r["beta"], r["uncertainty"]): r for r in grouped.to_pylist()}
        chosen = {cell: {m: float(r[f"_m{k}_mean"]) for k, m in enumerate(modules) if r[f"_m{k}_mean"]}
                  for cell, r in found.items()}
        sequences = most_frequent(table, keys, "actions")
        actions = most_frequent(table, keys, "actuator_action")
        firsts = most_frequent(table, keys, "_first")
    out = []
    for b in design.betas:
        for u in design.uncertainties:
            row = found.get((b, u))
            n, right = (int(row["count_all"]), int(row["_right_sum"])) if row else (0, 0)
            sequence, count = sequences.get((b, u), ("", 0))
            first, first_count = firsts.get((b, u), ("", 0))
            low, high = wilson(right, n)
            out.append(Cell(b, u, n, right, low, high, sequence, count, actions.get((b, u), ("", 0))[0],
                            float(row["sensing_time_mean"]) if row else math.nan, first, first_count if first else 0,
                            MappingProxyType(chosen.get((b, u), {}))))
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


def column_floats(name: str) -> Callable[["pa.Table"], np.ndarray]:
    """The column ``name`` of a table of rows, as floats (a bool as 0 or 1)."""
    def values(table: "pa.Table") -> np.ndarray:
        return np.asarray(table.column(name).to_numpy(zero_copy_only=False), dtype=float)

    return values


#: What the door study's Sobol' indices are of: each sample point's mean of these, over its episodes.
DOOR_OUTPUTS: Mapping[str, Callable[["pa.Table"], np.ndarray]] = MappingProxyType({
    "right_rate": column_floats("right"),
    "sensing_time": column_floats("sensing_time"),
})


def point_outputs(rows: Rows, design: Design,
                  outputs: Mapping[str, Callable[["pa.Table"], np.ndarray]] = DOOR_OUTPUTS) -> dict[str, np.ndarray]:
    """Each output's mean over the episodes of every sample point, in the sample's order (grouped in columns)."""
    import pyarrow as pa

    table = rows_table(rows)
    names = list(design.names)
    columns = {f"_{k}": pa.array(f(table), pa.float64()) for k, f in enumerate(outputs.values())}
    means = pa.table({**{n: pa.array(np.asarray(table.column(n).to_numpy(zero_copy_only=False), dtype=float))
                         for n in names}, **columns}).group_by(names, use_threads=False).aggregate(
        [(c, "mean") for c in columns]).to_pylist() if table.num_rows else []
    by_point = {tuple(float(r[n]) for n in names): r for r in means}
    out: dict[str, list[float]] = {name: [] for name in outputs}
    for point in saltelli_sample(design.perturbations, design.samples, design.seed):
        found = by_point.get(tuple(float(v) for v in point))
        if found is None:
            raise ValueError("the study is not finished: a sample point has no episodes yet")
        for k, name in enumerate(outputs):
            out[name].append(float(found[f"_{k}_mean"]))
    return {name: np.array(values, dtype=float) for name, values in out.items()}


def sobol_indices(rows: Rows, design: Design,
                  outputs: Mapping[str, Callable[["pa.Table"], np.ndarray]] = DOOR_OUTPUTS) -> list[Indices]:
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
