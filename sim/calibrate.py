"""Calibration of the module models in the pybullet world (sec. 9.1-9.2).

A module is run many times over door angles and start errors; each run gives its
report, the world state it reported on (the truth: the door closed when beta < 60
degrees; the position correct after the finder when its error is under 10 cm) and
the uncertainty bin it ran in.  P(report | world state, bin) is then estimated by
pgmpy's maximum-likelihood parameter estimator, printed beside the paper's table
(B.1, C.1, D.1), and can be written as a module description file.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from .modules import beta_estimator, finder, pinger
from .model_world import CLOSED_BELOW_DEG
from .modules.purposive import BETA_AIM, BETA_SET_POINT
from .sensors import LineStriper, SonarRing
from .world import SetPoint, World


@dataclass(frozen=True)
class Spec:
    """What is calibrated for one module, and the paper's table to compare with."""

    model: str
    reports: tuple[str, str]
    states: tuple[str, str]
    bins: tuple[float, ...]                  # upper edges of the uncertainty bins (metres)
    paper: dict[tuple[str, str, int], float]  # P(first report | state, bin) as printed
    run: Callable[[np.random.Generator, float, int], tuple[str, str] | None]


def _run_pinger(rng, uncertainty, seed):
    beta = float(rng.uniform(0, 90))
    with World.at_door(beta, uncertainty, seed) as w:
        report = pinger.ping(w, SonarRing())
    if report is None:
        return None  # the pinger does not ask for the sonars where it cannot see
    return report, ("door_closed" if beta < CLOSED_BELOW_DEG else "door_open")


def _run_beta(rng, uncertainty, seed):
    beta = float(rng.uniform(0, 90))
    striper = LineStriper()
    with World.at_door(beta, uncertainty, seed) as w:
        x, y = BETA_SET_POINT
        w.follow([SetPoint(x, y, math.atan2(BETA_AIM[1] - y, BETA_AIM[0] - x))])
        reading = beta_estimator.estimate_beta(striper.image(w), striper, w.belief.mean, w.doorway)
    report = "shut" if reading is None or reading < CLOSED_BELOW_DEG else "up"
    return report, ("door_closed" if beta < CLOSED_BELOW_DEG else "door_open")


def _run_finder(rng, uncertainty, seed):
    with World.at_door(float(rng.uniform(0, 90)), uncertainty, seed) as w:
        report, shift = finder.find_door(w)
        if shift is not None:
            finder.fix_position(w, shift)
        error = float(np.linalg.norm(w.pose[:2] - w.belief.mean[:2]))
    return report, ("pos_cor" if error < 0.10 else "pos_wrong")


SPECS = {
    "pinger": Spec("pinger_sonars", ("shut", "up"), ("door_closed", "door_open"), (0.2,),
                   {("shut", "door_closed", 0): 0.4, ("shut", "door_open", 0): 0.0}, _run_pinger),
    "beta_est": Spec("beta_est_linestriper", ("shut", "up"), ("door_closed", "door_open"), (0.2, 0.6),
                     {("shut", "door_closed", 0): 0.95, ("shut", "door_open", 0): 0.02,
                      ("shut", "door_closed", 1): 0.95, ("shut", "door_open", 1): 0.95}, _run_beta),
    "finder": Spec("finder_sonars", ("pos_ok", "pos_bad"), ("pos_cor", "pos_wrong"), (0.5, 1.0),
                   {("pos_ok", "pos_cor", 0): 0.85, ("pos_ok", "pos_cor", 1): 0.85}, _run_finder),
}


@dataclass
class Calibration:
    module: str
    spec: Spec
    samples: list[tuple[str, str, int]]
    table: dict[tuple[str, int], float]       # P(first report | state, bin)
    counts: dict[tuple[str, int], int]

    def rows(self) -> list[tuple[int, str, int, float | None, float | None]]:
        out = []
        for b in range(len(self.spec.bins)):
            for z in self.spec.states:
                out.append((b, z, self.counts.get((z, b), 0), self.table.get((z, b)),
                            self.spec.paper.get((self.spec.reports[0], z, b))))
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
    return Calibration(module, spec, samples, *_estimate(spec, samples))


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
