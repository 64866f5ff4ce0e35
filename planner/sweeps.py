"""Ratios of eq. 4.4 across a range of one state variable (fig. 4.6).

For each value of the variable the task is compiled in that state with the
requests the purposive modules would make there, and each module's ratio
EVSI / cost is recorded beside Delta.  This is how a support module's utilities
are engineered (sec. 4.5): its ratio must be below Delta where the productive
modules can work, above it where only it can help, and below again beyond its range.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
import math
from dataclasses import dataclass

import numpy as np

from sensorplan.descriptions.compile import State, TaskCompiler
from sensorplan.descriptions.loader import Descriptions
from sensorplan.descriptions.model import Request
from sensorplan.influence.engines import AUTO, Engine

from .grants import value_requests


@dataclass(frozen=True)
class SweepPoint:
    """One value of the swept variable: Delta there, and each module's best ratio (eq. 4.4)."""

    value: float
    delta: float
    ratios: dict[str, float]


#: The most points one sweep evaluates.
MAX_SWEEP_POINTS = 100_000


def frange(start: float, stop: float, step: float, limit: int = MAX_SWEEP_POINTS) -> list[float]:
    """start, start+step, ... up to stop inclusive (to rounding); at most ``limit`` points.

    The count is checked before any point is made.

    >>> frange(0, 0.2, 0.1)
    [0.0, 0.1, 0.2]
    """
    if not all(math.isfinite(x) for x in (start, stop, step)):
        raise ValueError("START, STOP and STEP must be finite numbers")
    if not step > 0 or stop < start:
        raise ValueError("a range needs START <= STOP and STEP > 0")
    span = (stop - start) / step
    if not span < limit:
        raise ValueError(f"{span + 1:.0f} points; at most {limit}")
    count = int(np.floor(span + 1e-9)) + 1
    return [round(start + i * step, 12) for i in range(count)]


def sweep(
    descriptions: Descriptions,
    task_name: str,
    var: str,
    points: Sequence[float],
    requests_at: Callable[[float], Sequence[Request]],
    base: State = State(),
    semantics: str | None = None,
    engine: "str | Engine" = AUTO,
) -> list[SweepPoint]:
    """One :class:`SweepPoint` per value; ratios keyed by purposive module.

    ``var`` is a state variable or a world state (a belief); ``requests_at(value)``
    gives the requests the modules would make there; ``engine`` values them.

    Examples
    --------
    Mr Loose is worth most where the mood is least certain for NN's choice:

    >>> from sensorplan.descriptions import load_library
    >>> points = sweep(load_library("lottery"), "lottery", "mood_good", [0.5, 0.7, 0.9],
    ...                lambda value: [Request("loose", {"phone": 1.0})])
    >>> [(p.value, round(p.ratios["loose"], 4)) for p in points]
    [(0.5, 15.4), (0.7, 27.16), (0.9, 2.52)]
    """
    task = descriptions.task(task_name)
    compiler = TaskCompiler(descriptions, task_name, engine, semantics)
    out = []
    for value in points:
        if var in task.state_names():
            state = State(base.variables, {**base.beliefs, var: value})
        else:
            state = State({**base.variables, var: value}, base.beliefs)
        requests = list(requests_at(value))
        compiled = compiler.compile(state, requests)
        ratios: dict[str, float] = {}
        valued, request_ratios = value_requests(compiled, semantics, engine)
        for name, ratio in zip(valued.names, request_ratios.tolist()):
            request = compiled.requests[name]
            module = descriptions.models[request.model].module(task.module_set()) or request.model
            ratios[module] = max(ratio, ratios.get(module, -np.inf))
        out.append(SweepPoint(value, compiled.problem.delta, ratios))
    return out


def plot(points: Sequence[SweepPoint], var: str, task: str, path: str, units: Mapping[str, str] | None = None,
         belief: bool = False) -> None:
    """A PNG of :func:`figure`."""
    figure(points, var, task, units, belief).savefig(path, dpi=120)


def figure(points: Sequence[SweepPoint], var: str, task: str, units: Mapping[str, str] | None = None,
           belief: bool = False):
    """Each module's ratio against the variable, with the Delta line; a world state swept (``belief``) is
    labelled as the probability it is, ``P(var)``."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(7.5, 4.2))
    ax = fig.add_subplot()
    modules = sorted({m for p in points for m in p.ratios})
    xs = [p.value for p in points]
    for m in modules:
        ax.plot(xs, [p.ratios.get(m, np.nan) for p in points], label=m, linewidth=1.8)
    ax.plot(xs, [p.delta for p in points], "k--", linewidth=1.0, label="Delta, the rate acting now is scored at (eq. 4.3)")
    unit = (units or {}).get(var, "")
    name = f"P({var})" if belief else var
    ax.set_xlabel(f"{name}{f' [{unit}]' if unit else ''}")
    ax.set_ylabel("EU(A_i) = EVSI / cost (eq. 4.4)")
    ax.set_title(f"{task}: ratio of each module's request against {name}")
    finite = [r for p in points for r in p.ratios.values() if np.isfinite(r)] + [points[0].delta]
    ax.set_ylim(0, max(finite) * 1.1 if finite else 1)
    ax.legend(loc="upper right", fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    return fig
