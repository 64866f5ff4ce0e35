"""Calibration of the module models in the pybullet world (sec. 9.1-9.2): ``learn`` on runs it makes itself.

A module is run many times over door angles and start errors; each run is one
report of its model, made in the state of its run (the uncertainty, and the
arrival's heading uncertainty), whose truth the simulator knows: the door closed
when beta < 60 degrees, the position correct after the finder when its error is
under 10 cm.  The runs are handed to :func:`~sensorplan.learning.learner.learn`
as any task's runs are, and learned by maximum likelihood per uncertainty bin,
each entry with its 95 % interval; beside it stands the shipped model
(``modules.desc``: tables B.1, C.1, D.1, read at each bin's middle).  Written out,
it is the door library's ``modules.desc`` with the learned table in place of the
model's, as ``sensorplan learn -o`` writes any.  The bag's modules (camera, lidar,
touch) are calibrated the same way, against the ``door_bag`` set's models.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from sensorplan.descriptions.compile import State, compile_task
from sensorplan.descriptions.loader import load_library
from sensorplan.descriptions.model import Request

from .bag.camera import CameraDoorDetector
from .bag.facts import CAMERA, LIBRARY as BAG_LIBRARY, LIDAR, TASK as BAG_TASK, TOUCH
from .bag.lidar import LaserScanner
from .bag.touch import TouchProbe
from .door import TABLE_72
from .door_worlds import BETA_RANGES
from .facts import BETA_EST, FINDER, PINGER, TASK, ModuleFacts, door_closed
from .asking import AskingModule
from .modules.purposive import SimBetaEstimator, SimFinder, SimPinger
from .robot import Robot
from .world import HEADING_SIGMA, UNCERTAINTY_SIGMAS, World

if TYPE_CHECKING:
    from sensorplan.learning.bins import Bins
    from sensorplan.learning.learner import Learned, LearnedModel
    from sensorplan.learning.samples import Runs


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
    #: The description set the module's model is in, and the task it serves there.
    library: str = "door"
    task: str = TASK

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
    descriptions = load_library(spec.library)
    request = Request(spec.model, spec.facts.times)
    first = spec.reports[0]
    table = {}
    for b, middle in enumerate(spec.middles()):
        compiled = compile_task(descriptions, spec.task, State({"uncertainty": middle, "heading_uncertainty": ARRIVAL_HEADING}),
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


def _run_bag(cls, rng, uncertainty, seed, beta=None):
    """A bag module's run at a door drawn as the door worlds draw one: shut or open at even odds, beta
    uniform in the state's range."""
    if beta is None:
        low, high = BETA_RANGES["door_closed" if rng.random() < 0.5 else "door_open"]
        beta = float(rng.uniform(low, high))
    with World.at_door(beta, uncertainty, seed) as w:
        report = _granted_work(cls(Robot(w)), w)
    return report, ("door_closed" if door_closed(beta) else "door_open")


def _bag_spec(facts: ModuleFacts, cls: type, bins: tuple[float, ...]) -> Spec:
    return Spec(facts, ("shut", "up"), ("door_closed", "door_open"), bins, functools.partial(_run_bag, cls),
                library=BAG_LIBRARY, task=BAG_TASK)


SPECS = {
    PINGER.name: Spec(PINGER, ("shut", "up"), ("door_closed", "door_open"), (0.2,), _run_pinger,
                      angles=tuple(dict.fromkeys(float(beta) for _, beta, _, _, action in TABLE_72 if action == "abort"))),
    BETA_EST.name: Spec(BETA_EST, ("shut", "up"), ("door_closed", "door_open"), (0.2, 0.6), _run_beta),
    FINDER.name: Spec(FINDER, ("pos_ok", "pos_bad"), ("pos_cor", "pos_wrong"), (0.5, 1.0), _run_finder),
    CAMERA.name: _bag_spec(CAMERA, CameraDoorDetector, (0.1, 0.2, 0.3, 0.45, 0.8)),
    LIDAR.name: _bag_spec(LIDAR, LaserScanner, (0.2, 0.45, 0.8)),
    TOUCH.name: _bag_spec(TOUCH, TouchProbe, (0.2, 0.45, 0.8)),
}


@dataclass
class Calibration:
    """A module's calibration: the runs, what ``learn`` made of them, and the shipped model's table beside it."""

    module: str
    spec: Spec
    #: Each run's report, the true state and the uncertainty it ran at.
    runs: list[tuple[str, str, float]]
    learned: "Learned"
    shipped: dict[tuple[str, int], float]     # the shipped model's P(first report | state) per bin
    #: At each of the spec's door angles: (runs, runs with the first report), in the first bin.
    at_angles: dict[float, tuple[int, int]] = field(default_factory=dict)

    @property
    def model(self) -> "LearnedModel":
        return self.learned.models[0]

    def angle_rows(self) -> list[tuple[str, int, float | None]]:
        """``(beta, runs, P(first report))`` at each angle, then over all of them ("tried")."""
        rows: list[tuple[str, int, float | None]] = [
            (f"{beta:g}", n, k / n if n else None) for beta, (n, k) in self.at_angles.items()]
        if self.at_angles:
            n = sum(n for n, _ in self.at_angles.values())
            k = sum(k for _, k in self.at_angles.values())
            rows.append(("tried", n, k / n if n else None))
        return rows

    def rows(self) -> list["CalibrationRow"]:
        """The first report's row for every bin and state."""
        m = self.model
        states = m.shape.states[0]
        out = []
        for b in range(len(self.spec.bins)):
            for z in self.spec.states:
                cell = (states.index(z), b)
                n = int(m.estimate.counts[(slice(None), *cell)].sum())
                seen = float(m.estimate.counts[(0, *cell)]) / n if n else None
                interval = (float(m.estimate.low[(0, *cell)]), float(m.estimate.high[(0, *cell)])) if n else None
                out.append(CalibrationRow(b, z, n, seen, self.shipped.get((z, b)), interval,
                                          float(m.estimate.table[(0, *cell)])))
        return out


@dataclass(frozen=True)
class CalibrationRow:
    """P(first report | state, bin): how often the runs gave it, its 95 % interval and the learned table's value
    (smoothed where a report was never seen), beside the shipped model's."""

    bin: int
    state: str
    runs: int
    #: The share of the runs with the first report (None: no run in this state and bin).
    seen: float | None
    shipped: float | None
    interval: tuple[float, float] | None
    learned: float


def _bin_edges(spec: Spec) -> list[tuple[float, float]]:
    edges, low = [], 0.0
    for high in spec.bins:
        edges.append((low, high))
        low = high
    return edges


def calibration_bins(spec: Spec) -> "Bins":
    """The uncertainty's bins ``learn`` is given: the spec's inner edges (a spec of one bin keeps its edge, and
    the bin above it, where the module never ran, keeps the shipped table)."""
    from sensorplan.learning.bins import Bins

    return Bins("uncertainty", spec.bins[:-1] or spec.bins)


def runs_of(spec: Spec, samples: Sequence[tuple[str, str, float]]) -> "Runs":
    """The calibration's samples (report, true state, uncertainty) as runs of the door task, one report each."""
    from sensorplan.descriptions.variables import own_name
    from sensorplan.learning.samples import Runs, reports_table, runs_table

    descriptions = load_library(spec.library)
    variable = descriptions.variables(descriptions.task(spec.task)).variable_of(spec.states[0]).name
    reports = reports_table([{"run": k, "model": spec.model, "report": x,
                              "state": {"uncertainty": u, "heading_uncertainty": ARRIVAL_HEADING}}
                             for k, (x, _, u) in enumerate(samples)])
    outcomes = runs_table([{"run": k, "actuator_action": "", "utility": math.nan,
                            "truth": {variable: own_name(variable, z)}} for k, (_, z, _) in enumerate(samples)])
    return Runs(spec.task, descriptions.digest, f"calibrate {spec.facts.name}", reports, outcomes)


def calibrate(module: str, runs: int, seed: int = 0, progress: Callable[[int], None] | None = None) -> Calibration:
    """Run ``module`` ``runs`` times per uncertainty bin in the pybullet world and learn its table from them.

    Examples
    --------
    >>> cal = calibrate("pinger", runs=4, seed=1)
    >>> cal.model.shape.model, cal.learned.method.value, cal.model.bins[0].label(0)
    ('pinger_sonars', 'mle', 'uncertainty <= 0.2')
    """
    from sensorplan.learning.estimate import Method
    from sensorplan.learning.learner import learn

    spec = SPECS[module]
    rng = np.random.default_rng(seed)
    samples: list[tuple[str, str, float]] = []
    for low, high in _bin_edges(spec):
        for k in range(runs):
            uncertainty = float(rng.uniform(low, high))
            outcome = spec.run(rng, uncertainty, int(rng.integers(1 << 30)))
            if outcome is not None:
                samples.append((outcome[0], outcome[1], uncertainty))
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
    learned = learn(load_library(spec.library), spec.task, runs_of(spec, samples), Method.MLE, bins=[calibration_bins(spec)],
                    models=[spec.model])
    return Calibration(module, spec, samples, learned, shipped_table(spec), at_angles)
