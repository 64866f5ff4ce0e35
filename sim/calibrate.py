"""Calibration of the module models in the pybullet world (sec. 9.1-9.2).

A module is run many times over door angles and start errors; each run gives its
report, the world state it reported on (the truth: the door closed when beta < 60
degrees; the position correct after the finder when its error is under 10 cm) and
the uncertainty bin it ran in.  P(report | world state, bin) is then estimated by
pgmpy's maximum-likelihood parameter estimator, printed beside the shipped model
(``modules.desc``: tables B.1, C.1, D.1, read at each bin's middle), and can be
written as a module description file.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from sensorplan.descriptions.compile import State, compile_task
from sensorplan.descriptions.loader import load_library
from sensorplan.descriptions.model import Request

from .door import TABLE_72
from .facts import BETA_EST, FINDER, PINGER, TASK, ModuleFacts, door_closed
from .asking import AskingModule
from .modules.purposive import SimBetaEstimator, SimFinder, SimPinger
from .robot import Robot
from .world import HEADING_SIGMA, UNCERTAINTY_SIGMAS, World


@dataclass(frozen=True)
class Spec:
    """What is calibrated for one module: its model, reports, world states and uncertainty bins."""

    facts: ModuleFacts
    reports: tuple[str, str]
    states: tuple[str, str]
    bins: tuple[float, ...]                  # upper edges of the uncertainty bins (metres)
    run: Callable[..., tuple[str, str] | None]  # (rng, uncertainty, seed, beta=None) -> (report, state)
    #: Door angles (degrees) also run on their own: the closed doors Table 7.2 tried.
    angles: tuple[float, ...] = ()

    @property
    def model(self) -> str:
        return self.facts.model

    def middles(self) -> list[float]:
        """The middle of each uncertainty bin, where the shipped model is read."""
        return [(low + high) / 2 for low, high in _bin_edges(self)]


#: The heading uncertainty a robot arrives at the door with, in degrees (two standard deviations).
ARRIVAL_HEADING = math.degrees(UNCERTAINTY_SIGMAS * HEADING_SIGMA)


def shipped_table(spec: Spec) -> dict[tuple[str, int], float]:
    """P(first report | state) of the shipped model (``modules.desc``) at each bin's middle.

    The heading uncertainty is the arrival's, as in every calibration run.
    """
    descriptions = load_library("door")
    request = Request(spec.model, spec.facts.times)
    first = spec.reports[0]
    table = {}
    for b, middle in enumerate(spec.middles()):
        compiled = compile_task(descriptions, TASK, State({"uncertainty": middle, "heading_uncertainty": ARRIVAL_HEADING}),
                                [request])
        action = compiled.problem.sensing[0]
        states = compiled.grouping.variable_of(spec.states[0]).states  # the likelihood's columns
        row = action.reports.index(first)
        for z in spec.states:
            table[(z, b)] = float(action.likelihood[row, states.index(z)])
    return table


#: A position is correct (``pos_cor``) when the belief is within this many metres of the truth: B.5's
#: "under 10 cm" after a fix.
POSITION_CORRECT = 0.10


def _granted_work(module: AskingModule, world: World) -> str | None:
    """What the module reports when granted in ``world``, by its own code (None: it asks for no sensors there).

    The changes it reports are applied as the planner applies them, so that a
    position fix takes effect with its report.
    """
    if not module.wants_sensors():
        return None
    report, changes = module.work()
    world.apply(changes)
    return report


def _run_pinger(rng, uncertainty, seed, beta=None):
    beta = float(rng.uniform(0, 90)) if beta is None else beta
    with World.at_door(beta, uncertainty, seed) as w:
        report = _granted_work(SimPinger(Robot(w)), w)
    if report is None:
        return None  # the pinger does not ask for the sonars where it cannot see
    return report, ("door_closed" if door_closed(beta) else "door_open")


def _run_beta(rng, uncertainty, seed, beta=None):
    beta = float(rng.uniform(0, 90)) if beta is None else beta
    with World.at_door(beta, uncertainty, seed) as w:
        report = _granted_work(SimBetaEstimator(Robot(w)), w)
    return report, ("door_closed" if door_closed(beta) else "door_open")


def _run_finder(rng, uncertainty, seed, beta=None):
    with World.at_door(float(rng.uniform(0, 90)) if beta is None else beta, uncertainty, seed) as w:
        report = _granted_work(SimFinder(Robot(w)), w)
        error = float(np.linalg.norm(w.pose[:2] - w.belief.mean[:2]))
    return report, ("pos_cor" if error < POSITION_CORRECT else "pos_wrong")


SPECS = {
    PINGER.name: Spec(PINGER, ("shut", "up"), ("door_closed", "door_open"), (0.2,), _run_pinger,
                      angles=tuple(dict.fromkeys(float(beta) for _, beta, _, _, action in TABLE_72 if action == "abort"))),
    BETA_EST.name: Spec(BETA_EST, ("shut", "up"), ("door_closed", "door_open"), (0.2, 0.6), _run_beta),
    FINDER.name: Spec(FINDER, ("pos_ok", "pos_bad"), ("pos_cor", "pos_wrong"), (0.5, 1.0), _run_finder),
}


@dataclass
class Calibration:
    """A module's calibration: the runs, the estimated table, and the shipped model's beside it."""

    module: str
    spec: Spec
    samples: list[tuple[str, str, int]]
    table: dict[tuple[str, int], float]       # P(first report | state, bin)
    counts: dict[tuple[str, int], int]
    shipped: dict[tuple[str, int], float]     # the shipped model's P(first report | state) per bin
    #: At each of the spec's door angles: (runs, runs with the first report), in the first bin.
    at_angles: dict[float, tuple[int, int]] = field(default_factory=dict)

    def angle_rows(self) -> list[tuple[str, int, float | None]]:
        """``(beta, runs, P(first report))`` at each angle, then over all of them ("tried")."""
        rows: list[tuple[str, int, float | None]] = [
            (f"{beta:g}", n, k / n if n else None) for beta, (n, k) in self.at_angles.items()]
        if self.at_angles:
            n = sum(n for n, _ in self.at_angles.values())
            k = sum(k for _, k in self.at_angles.values())
            rows.append(("tried", n, k / n if n else None))
        return rows

    def rows(self) -> list[tuple[int, str, int, float | None, float | None]]:
        """``(bin, state, runs, estimated, shipped)`` for every bin and state."""
        out = []
        for b in range(len(self.spec.bins)):
            for z in self.spec.states:
                out.append((b, z, self.counts.get((z, b), 0), self.table.get((z, b)), self.shipped.get((z, b))))
        return out


def _bin_edges(spec: Spec) -> list[tuple[float, float]]:
    edges, low = [], 0.0
    for high in spec.bins:
        edges.append((low, high))
        low = high
    return edges


def calibrate(module: str, runs: int, seed: int = 0, progress: Callable[[int], None] | None = None) -> Calibration:
    """Run ``module`` ``runs`` times per uncertainty bin and estimate its table with pgmpy."""
    spec = SPECS[module]
    rng = np.random.default_rng(seed)
    samples: list[tuple[str, str, int]] = []
    for b, (low, high) in enumerate(_bin_edges(spec)):
        for k in range(runs):
            uncertainty = float(rng.uniform(low, high))
            outcome = spec.run(rng, uncertainty, int(rng.integers(1 << 30)))
            if outcome is not None:
                samples.append((outcome[0], outcome[1], b))
            if progress:
                progress(len(samples))
    at_angles = {}
    low, high = _bin_edges(spec)[0]
    for beta in spec.angles:
        n = k = 0
        for _ in range(runs):
            outcome = spec.run(rng, float(rng.uniform(low, high)), int(rng.integers(1 << 30)), beta)
            if outcome is not None:
                n += 1
                k += outcome[0] == spec.reports[0]
        at_angles[beta] = (n, k)
    table, counts = _estimate(spec, samples)
    return Calibration(module, spec, samples, table, counts, shipped_table(spec), at_angles)


def _estimate(spec: Spec, samples: Sequence[tuple[str, str, int]]):
    """P(report | state, bin) by pgmpy's maximum-likelihood estimator."""
    import pandas as pd

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        from pgmpy.estimators import MaximumLikelihoodEstimator
        from pgmpy.models import DiscreteBayesianNetwork

    counts: dict[tuple[str, int], int] = {}
    for _, z, b in samples:
        counts[(z, b)] = counts.get((z, b), 0) + 1
    if not samples:
        return {}, counts
    data = pd.DataFrame(samples, columns=["report", "state", "bin"]).astype(str)
    model = DiscreteBayesianNetwork([("state", "report"), ("bin", "report")])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        cpd = MaximumLikelihoodEstimator(model, data).estimate_cpd("report")
    names = cpd.state_names
    table = {}
    first = spec.reports[0]
    for z in spec.states:
        for b in range(len(spec.bins)):
            if counts.get((z, b)) and first in names["report"]:
                index = {"report": names["report"].index(first), "state": names["state"].index(z),
                         "bin": names["bin"].index(str(b))}
                order = [index[v] for v in cpd.variables]
                table[(z, b)] = float(cpd.values[tuple(order)])
            elif counts.get((z, b)):
                table[(z, b)] = 0.0
    return table, counts


def description(cal: Calibration) -> str:
    """A module description file for the calibrated model (uncertainty bins as conditionals)."""
    spec = cal.spec
    first, second = spec.reports
    lines = [f"# {spec.model} calibrated in the pybullet world: {len(cal.samples)} runs by `sensorplan calibrate "
             f"{cal.module}`.", f"%r {first} {second}", "%%", "", f'mmodel "{spec.model}" {{',
             f"    reports {{ {first} {second} }}", f"    world_states {{ {' '.join(spec.states)} }}", "    probs {"]
    for z in spec.states:
        values = [cal.table.get((z, b)) for b in range(len(spec.bins))]
        known = [v for v in values if v is not None]
        fallback = known[-1] if known else 0.5
        values = [round(v if v is not None else fallback, 4) for v in values]
        expr = f"{values[-1]}"
        for b in range(len(spec.bins) - 2, -1, -1):
            expr = f"{values[b]} if uncertainty <= {spec.bins[b]} else ({expr})"
        lines.append(f'        P( {first} | {z} ) = "{expr}"')
        lines.append(f'        P( {second} | {z} ) = "1 - ({expr})"')
    lines += ["    }", "}", ""]
    return "\n".join(lines)
