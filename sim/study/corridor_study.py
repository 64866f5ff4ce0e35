"""A study of the corridor world: corridors of doors over seeds, each door scored by itself (ch. 8).

Episode k is one corridor of ``doors`` doors with seed S + k: the doors' states,
angles and legs, and the robot's true poses, are drawn with it.  A row is a whole
corridor: how many doors it got right (go if and only if the door was open, as in
the door study) and the sensing time, with each door's detail (the uncertainty on
arrival, the door's state, the modules granted, the action) as a JSON list.  Like
the door study it runs the bag's task cut to a configuration's modules, planned by
the sensor planner or the hand rules (:mod:`sensorplan.sim.bag.configurations`).

The summary counts doors, not corridors: the right-action rate over every door
with Wilson's interval, the mean sensing time per door, how often each module is
granted, and the same per band of the uncertainty on arrival.
"""

from __future__ import annotations

import asyncio
import hashlib
import json
import math
import time
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from sensorplan.planner.control import PlannerConfig
from sensorplan.planner.log import EventLog

from ..bag.facts import TASK
from .design import Column, Perturbation, StudyDesign
from .summary import Cell, cells, rows_table

if TYPE_CHECKING:
    from sensorplan.descriptions.loader import Descriptions

#: The columns of a corridor study's rows.
CORRIDOR_COLUMNS: tuple[Column, ...] = (
    ("seed", "int"), ("doors", "int"), ("right", "int"), ("sensing_time", "float"), ("wall_time", "float"),
    ("detail", "str"))
#: The bands of the uncertainty on arrival the summary is given by (upper edges, metres).
BANDS = (0.1, 0.2, 0.4, math.inf)


@dataclass(frozen=True)
class CorridorSpec:
    """One corridor: its seed."""

    seed: int


@dataclass(frozen=True)
class CorridorStudy:
    """``runs`` corridors of ``doors`` doors from seed ``seed``, the bag's task cut to ``modules`` (empty: all),
    planned by the hand rules when ``rules``.

    Examples
    --------
    >>> study = CorridorStudy(doors=3, runs=2, seed=7)
    >>> [s.seed for s in study.episodes()], study.size()
    ([7, 8], 2)
    """

    doors: int
    runs: int
    seed: int
    task: str = TASK
    modules: tuple[str, ...] = ()
    rules: bool = False
    world = "corridor"
    perturbations: tuple[Perturbation, ...] = ()
    samples: int = 0
    key_columns = ("seed",)
    #: A corridor is several pybullet door episodes long.
    batch_size = 2

    @property
    def names(self) -> tuple[str, ...]:
        return ()

    def size(self) -> int:
        return self.runs

    def episodes(self) -> Iterator[CorridorSpec]:
        return (CorridorSpec(self.seed + k) for k in range(self.runs))

    def columns(self) -> tuple[Column, ...]:
        return CORRIDOR_COLUMNS

    def meta(self, files_digest: str) -> dict[str, Any]:
        return {"world": self.world, "doors": self.doors, "task": self.task, "modules": list(self.modules),
                "planner": "rules" if self.rules else "planner", "files": files_digest, "parameters": []}

    def key(self, spec: CorridorSpec, files_digest: str) -> str:
        return self._key(files_digest, spec.seed)

    def row_key(self, row: Mapping[str, Any], files_digest: str) -> str:
        return self._key(files_digest, row["seed"])

    def _key(self, files_digest: str, seed: int) -> str:
        text = json.dumps([self.meta(files_digest), int(seed)], sort_keys=True)
        return hashlib.sha256(text.encode()).hexdigest()

    def rows(self, specs: Sequence[CorridorSpec], descriptions: "Descriptions", engine: str) -> list[dict]:
        from ..corridor import open_corridor
        from ..task_episode import task_episode

        planner = None
        if self.modules:
            from sensorplan.descriptions.replaced import with_modules

            descriptions = with_modules(descriptions, self.task, self.modules)
        if self.rules:
            from ..bag.rules import RulePlanner

            planner = RulePlanner
        out = []
        for spec in specs:
            started = time.perf_counter()
            log = EventLog()
            run = asyncio.run(task_episode(descriptions, self.task, (), {}, None, spec.seed,
                                           PlannerConfig(engine=engine), log, world=open_corridor,
                                           options={"doors": self.doors}, planner=planner))
            arrivals = [m["uncertainty"] for m in log.of("motion")]
            plans = run.plans or (run,)
            detail = []
            for plan, uncertainty in zip(plans, arrivals):
                door = next(s for s in plan.truth.states.values() if s in ("door_open", "door_closed"))
                right = plan.result.actuator_action == ("abort" if door == "door_closed" else "go")
                detail.append({"uncertainty": uncertainty, "door": door, "actions": list(plan.result.actions),
                               "actuator_action": plan.result.actuator_action, "right": right,
                               "sensing_time": plan.result.sensing_time})
            out.append({"seed": spec.seed, "doors": len(detail), "right": sum(d["right"] for d in detail),
                        "sensing_time": float(sum(d["sensing_time"] for d in detail)),
                        "wall_time": time.perf_counter() - started, "detail": json.dumps(detail)})
        return out


@dataclass(frozen=True)
class Band:
    """The doors of a study that arrived with an uncertainty in (low, high], counted as a door study counts a
    cell (:class:`~.summary.Cell`: right actions with Wilson's interval, the mean sensing time, the module
    granted first most often and each module's share of the doors)."""

    low: float
    high: float
    cell: Cell

    def label(self) -> str:
        """The band as a table shows it: ``<= 0.1 m``, ``0.1-0.2 m``, ``> 0.4 m`` or ``all``."""
        if math.isinf(self.low):
            return "all" if math.isinf(self.high) else f"<= {self.high:g} m"
        return f"> {self.low:g} m" if math.isinf(self.high) else f"{self.low:g}-{self.high:g} m"

    def to_json(self) -> dict[str, Any]:
        c = self.cell
        return {"uncertainty_above": None if math.isinf(self.low) else self.low,
                "uncertainty_up_to": None if math.isinf(self.high) else self.high,
                "doors": c.episodes, "right": c.right, "right_rate": c.rate if c.episodes else None,
                "wilson_95": [c.low, c.high], "mean_sensing_time": c.sensing_time if c.episodes else None,
                "first_module": c.first or None, "modules_chosen": dict(c.chosen)}


def door_rows(rows: Any) -> "list[dict[str, Any]]":
    """Every door of the corridors' rows, one row each (its corridor's seed with it, its actions joined as a
    door study's row joins them)."""
    table = rows_table(rows)
    out = []
    for seed, detail in zip(table.column("seed").to_pylist(), table.column("detail").to_pylist()):
        for k, door in enumerate(json.loads(detail)):
            out.append({**door, "seed": seed, "door_number": k + 1, "actions": ",".join(door["actions"])})
    return out


def bands(rows: Any, edges: Sequence[float] = BANDS) -> list[Band]:
    """The doors by the band of their uncertainty on arrival, then all of them as the last band: each band a
    cell of a one-column grid, summed up as the door study's cells are (:func:`~.summary.cells`)."""
    ranges = [*zip((-math.inf, *edges[:-1]), edges), (-math.inf, math.inf)]
    grid = StudyDesign("corridor", (0.0,), tuple(float(k) for k in range(len(ranges))), 1, 0)
    placed = [{"beta": 0.0, "uncertainty": float(k), "right": bool(d["right"]), "actions": d["actions"],
               "actuator_action": d["actuator_action"], "sensing_time": float(d["sensing_time"])}
              for d in door_rows(rows) for k, (low, high) in enumerate(ranges) if low < d["uncertainty"] <= high]
    return [Band(low, high, cell) for (low, high), cell in zip(ranges, cells(placed, grid))]
