"""The door study of ch. 8's bag of tricks (``study --planners paper,bag,...``): the module sets and the hand
rules on the same episodes, each in DIR/NAME, summed up side by side."""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any, TypeVar

from sensorplan.sim.bag.configurations import ALL, NAMES, configuration
from sensorplan.sim.bag.facts import BAG, TASK

from .errors import BadInput
from .output import format_table, print_json
from .outputs import open_output

if TYPE_CHECKING:
    from sensorplan.sim.study.corridor_study import CorridorStudy
    from sensorplan.sim.study.design import StudyDesign
    from sensorplan.sim.study.summary import Cell

#: The bag's own modules, which only the pybullet world's sensors serve.
BAG_MODULES = frozenset(m.name for m in BAG)


def expand(names: Sequence[str]) -> tuple[str, ...]:
    """``--planners`` with ``bag-of-tricks`` standing for every configuration, in order."""
    out: list[str] = []
    for name in names:
        out.extend(NAMES if name == ALL else (name,))
    return tuple(out)


def is_bag(names: Sequence[str] | None) -> bool:
    """Whether ``--planners`` names the bag's configurations (a door study), not a task's planners."""
    return bool(names) and all(n in NAMES for n in names or ())


Study = TypeVar("Study", "StudyDesign", "CorridorStudy")


def designs(design: Study, names: Sequence[str], world: str) -> dict[str, Study]:
    """The door study ``design`` once per configuration named: the bag's task cut to its modules, planned by
    the sensor planner or the hand rules."""
    out = {}
    for name in names:
        c = configuration(name)
        if world not in ("sim", "corridor") and BAG_MODULES & set(c.modules):
            raise BadInput(f"--planners {name}: the bag's camera, laser scanner and touch probe read the pybullet "
                           f"world's sensors; give --world sim (or plan with paper or rules only)")
        out[name] = replace(design, task=TASK, modules=c.modules, rules=c.rules)
    return out


@dataclass(frozen=True)
class PlannerSummary:
    """One configuration's episodes summed over the cells: right actions with Wilson's interval, the mean
    sensing time, and the share of episodes that granted each module."""

    name: str
    episodes: int
    right: int
    low: float
    high: float
    sensing_time: float
    chosen: Mapping[str, float]

    @classmethod
    def of(cls, name: str, cells: Sequence["Cell"]) -> "PlannerSummary":
        from sensorplan.sim.study.summary import wilson

        n = sum(c.episodes for c in cells)
        right = sum(c.right for c in cells)
        low, high = wilson(right, n)
        time = sum(c.sensing_time * c.episodes for c in cells if c.episodes) / n if n else math.nan
        modules = sorted({m for c in cells for m in c.chosen})
        chosen = {m: sum(c.chosen.get(m, 0.0) * c.episodes for c in cells) / n for m in modules} if n else {}
        return cls(name, n, right, low, high, time, chosen)

    @property
    def rate(self) -> float:
        return self.right / self.episodes if self.episodes else math.nan

    def to_json(self) -> dict[str, Any]:
        return {"planner": self.name, "episodes": self.episodes, "right": self.right, "right_rate": self.rate,
                "wilson_95": [self.low, self.high], "mean_sensing_time": self.sensing_time,
                "modules_chosen": dict(self.chosen)}


def _totals_table(names: tuple[str, str, str], totals: Sequence[PlannerSummary]) -> str:
    """One row per planner: its episodes (or doors), right actions, rate, Wilson's interval, mean sensing time
    and each module's share, most granted first; ``names`` are the count's, the time's and the shares'
    columns."""
    count, time, shares = names
    return format_table(
        ("planner", count, "right", "rate", "Wilson 95%", time, shares),
        [(t.name, str(t.episodes), str(t.right), f"{t.rate:.3f}", f"[{t.low:.3f}, {t.high:.3f}]",
          f"{t.sensing_time:.2f}", ", ".join(f"{m} {s:.2f}" for m, s in sorted(t.chosen.items(), key=lambda i: -i[1])))
         for t in totals], right=(1, 2, 3, 5))


def _first(cell: "Cell") -> str:
    """The module a cell grants first most often, and in how many of its episodes."""
    return f"{cell.first or 'none'} ({cell.first_count}/{cell.episodes})"


def not_as_right(bag: Sequence["Cell"], paper: Sequence["Cell"]) -> list[tuple[float, float]]:
    """The cells where the bag is less right than the paper's three beyond the intervals: its interval lies
    wholly below theirs."""
    return [(b.beta, b.uncertainty) for b, p in zip(bag, paper) if b.high < p.low]


def report(args: argparse.Namespace, results: Mapping[str, Any]) -> int:
    """Each configuration's cells and totals; the bag against the paper's three; ``--plot``: which module the
    paper's three and the bag grant first in each cell."""
    from sensorplan.sim.study.corridor_study import CorridorStudy
    from sensorplan.sim.study.summary import cells

    design = next(iter(results.values())).design
    if isinstance(design, CorridorStudy):
        return report_corridor(args, results)
    by_cell = {name: cells(result.rows, result.design) for name, result in results.items()}
    totals = {name: PlannerSummary.of(name, c) for name, c in by_cell.items()}
    compared: dict[str, Any] | None = None
    if "bag" in by_cell and "paper" in by_cell:
        less = not_as_right(by_cell["bag"], by_cell["paper"])
        compared = {"cells_less_right": [{"beta": b, "uncertainty": u} for b, u in less],
                    "at_least_as_right_in_every_cell": not less,
                    "sensing_time_lower": totals["bag"].sensing_time < totals["paper"].sensing_time}
    shown = "bag" if "bag" in by_cell else next(iter(by_cell))
    if args.plot:
        from sensorplan.sim.study.plots import draw_first_modules

        drawn: list[str] = [n for n in ("paper", "bag") if n in by_cell] or [shown]
        with open_output("--plot", args.plot) as temporary:
            draw_first_modules({n: by_cell[n] for n in drawn}, design, str(temporary))
    if args.json:
        print_json({"dir": str(args.output), "world": design.world, "task": TASK,
                    "planners": [{**totals[name].to_json(), "dir": str(Path(args.output) / name),
                                  "ran": results[name].ran, "kept_before": results[name].kept_before,
                                  "cells": [c.to_json() for c in by_cell[name]]} for name in results],
                    "comparison": compared})
        return 0
    out = sys.stdout
    out.write(f"study: the door with a bag of tricks, {design.world} world, {len(results)} planners on the same "
              f"{design.size()} episodes each, in {args.output}/NAME\n")
    out.write(_totals_table(("episodes", "sensing s", "modules granted (share of episodes)"), list(totals.values())))
    columns = [n for n in ("paper", "bag", "rules") if n in by_cell] or list(by_cell)[:3]
    rows = []
    for k, cell in enumerate(by_cell[columns[0]]):
        rows.append((f"{cell.beta:g}", f"{cell.uncertainty:g}",
                     *(f"{c.rate:.2f} [{c.low:.2f}, {c.high:.2f}] {c.sensing_time:.1f} s"
                       for c in (by_cell[n][k] for n in columns)),
                     _first(by_cell[shown][k])))
    out.write("\nper cell: right-action rate [Wilson 95%] and mean sensing time\n")
    out.write(format_table(("beta", "uncertainty", *columns, f"{shown}: granted first"), rows, right=(0, 1)))
    modules = sorted({m for c in by_cell[shown] for m in c.chosen}, key=lambda m: -max(
        c.chosen.get(m, 0.0) for c in by_cell[shown]))
    out.write(f"\n{shown}: the share of each cell's episodes that granted each module\n")
    out.write(format_table(("beta", "uncertainty", *modules),
                           [(f"{c.beta:g}", f"{c.uncertainty:g}", *(f"{c.chosen.get(m, 0.0):.2f}" for m in modules))
                            for c in by_cell[shown]], right=tuple(range(2 + len(modules)))))
    if compared is not None:
        worse = ", ".join(f"beta {c['beta']:g} / {c['uncertainty']:g} m" for c in compared["cells_less_right"])
        out.write("\nthe bag against the paper's three: as right in every cell within the intervals: "
                  + (f"no, less right at {worse}" if worse else "yes")
                  + f"; mean sensing time {totals['bag'].sensing_time:.2f} s against "
                    f"{totals['paper'].sensing_time:.2f} s\n")
    out.write("right: the actuator action was go if and only if beta >= 60; rules: the paper's three modules under "
              "the hand rules (pinger if close; else the beta estimator; else the finder)\n")
    if args.plot:
        out.write(f"plot in {args.plot}\n")
    return 0


def report_corridor(args: argparse.Namespace, results: Mapping[str, Any]) -> int:
    """Each configuration's doors over the corridors, by band of the uncertainty on arrival and in all."""
    from sensorplan.sim.study.corridor_study import bands

    design = next(iter(results.values())).design
    by_band = {name: bands(result.rows) for name, result in results.items()}
    compared: dict[str, Any] | None = None
    if "bag" in by_band and "paper" in by_band:
        less = [b.label() for b, p in zip(by_band["bag"], by_band["paper"]) if b.cell.high < p.cell.low]
        compared = {"bands_less_right": less, "at_least_as_right_in_every_band": not less,
                    "sensing_time_lower": (by_band["bag"][-1].cell.sensing_time
                                           < by_band["paper"][-1].cell.sensing_time)}
    if args.json:
        print_json({"dir": str(args.output), "world": design.world, "task": TASK, "doors": design.doors,
                    "corridors": design.runs,
                    "planners": [{"planner": name, "dir": str(Path(args.output) / name), "ran": results[name].ran,
                                  "kept_before": results[name].kept_before, **b[-1].to_json(),
                                  "bands": [band.to_json() for band in b[:-1]]} for name, b in by_band.items()],
                    "comparison": compared})
        return 0
    out = sys.stdout
    out.write(f"study: the corridor, {len(results)} planners on the same {design.runs} corridors of {design.doors} "
              f"doors each, in {args.output}/NAME\n")
    out.write(_totals_table(("doors", "sensing s per door", "modules granted (share of doors)"),
                            [PlannerSummary.of(name, [b[-1].cell]) for name, b in by_band.items()]))
    columns = [n for n in ("paper", "bag", "rules") if n in by_band] or list(by_band)[:3]
    rows = [(band.label(), *(f"{c.rate:.2f} [{c.low:.2f}, {c.high:.2f}] {c.sensing_time:.1f} s ({c.episodes})"
                              for c in (by_band[n][k].cell for n in columns)))
            for k, band in enumerate(by_band[columns[0]][:-1])]
    out.write("\nby the uncertainty on arrival: right-action rate [Wilson 95%], mean sensing time (doors)\n")
    out.write(format_table(("uncertainty", *columns), rows))
    if compared is not None:
        short = ", ".join(compared["bands_less_right"])
        out.write("\nthe bag against the paper's three: as right in every band within the intervals: "
                  + (f"no, less right at {short}" if short else "yes")
                  + f"; mean sensing time per door {by_band['bag'][-1].cell.sensing_time:.2f} s against "
                    f"{by_band['paper'][-1].cell.sensing_time:.2f} s\n")
    out.write("right: at each door, go if and only if it was open\n")
    return 0
