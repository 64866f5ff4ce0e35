"""Numbers of a task set to given values, for studies of how the outcome depends on them (sec. 9.1, 9.3).

A study perturbs the models and utilities the planner reasons with, not the world:
each :class:`Setting` names a number as ``sensorplan sensitivity`` does and gives
it a value, and :func:`applied` puts it into every compiled cycle.  The names:

``U(a, z)``
    a utility;
``MODEL: P(x | z)``
    a model's table entry, the other reports of its column co-varying in proportion;
``P(z)``
    a prior, the other states co-varying; used only while the planner holds no
    belief of its own about the variable (before any report on it);
``cost(SENSOR)``
    a factor on that sensor's cost in every request (1: as described);
``delta``
    Delta, the minimum accepted rate of return (eq. 4.3).
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Sequence
from dataclasses import dataclass, replace

from sensorplan.descriptions.compile import Compiled, State, compile_task
from sensorplan.descriptions.errors import DescriptionError, Given, listing, shown
from sensorplan.descriptions.loader import Descriptions
from sensorplan.descriptions.model import Request

from .sensitivity import Kind, Parameter, parameters, with_parameter


@dataclass(frozen=True)
class Setting:
    """A number of the task, named as the sensitivity command names it, and the value it is given."""

    name: str
    value: float


def canonical(name: str) -> str:
    """A parameter name without spaces, so that ``U(go,pos_wrong)`` is ``U(go, pos_wrong)``."""
    return "".join(name.split())


def _is_cost(name: str) -> bool:
    return name.startswith("cost(") and name.endswith(")")


def _all_parameters(descriptions: Descriptions, task_name: str, state: State) -> list[Parameter]:
    """Every parameter of the task with one request of every model of it, in ``state``."""
    task = descriptions.task(task_name)
    sensor = next(iter(descriptions.sensors), None)
    requests = [Request(m.name, {sensor: 1.0}) for m in descriptions.models_for(task)] if sensor else []
    return parameters(descriptions, task_name, compile_task(descriptions, task_name, state, requests))


def settable(descriptions: Descriptions, task_name: str, state: State) -> dict[str, tuple[str, float, float]]:
    """Every name a setting may take in ``task_name`` (canonical spelling): its display name and the range
    its values must lie in."""
    out = {canonical(p.name): (p.name, p.low, p.high) for p in _all_parameters(descriptions, task_name, state)
           if p.kind is not Kind.COST}
    out.update({canonical(f"cost({s})"): (f"cost({s})", 0.0, math.inf) for s in descriptions.sensors})
    out["delta"] = ("delta", 0.0, math.inf)
    return out


def check_settings(descriptions: Descriptions, task_name: str, state: State, names: Sequence[str],
                   ranges: Sequence[tuple[float, float]]) -> list[str]:
    """The names as the sensitivity command spells them, each checked to be a number of the task and its
    range inside the number's domain; a mistake is a :class:`DescriptionError` on the task, with the
    nearest name."""
    known = settable(descriptions, task_name, state)
    out = []
    for name, (low, high) in zip(names, ranges):
        key = canonical(name)
        if key not in known:
            close = difflib.get_close_matches(key, list(known), n=1, cutoff=0.6)
            raise DescriptionError.at(Given.TASK, f"{shown(name)} is not a number of task '{task_name}'"
                                                  + (f"; did you mean {known[close[0]][0]}?" if close else
                                                     f" (for example {listing(sorted(v[0] for v in known.values())[:6])})"))
        display, lo, hi = known[key]
        positive = key == "delta" or _is_cost(key)  # Delta and a cost factor must stay > 0
        if not lo <= low <= high <= hi or (positive and low <= 0):
            raise DescriptionError.at(Given.TASK, f"{name}={low:g}:{high:g} leaves the number's domain "
                                                  f"({'(0' if positive else f'[{lo:g}'}, {hi:g}])")
        out.append(display)
    return out


def applied(descriptions: Descriptions, task_name: str, compiled: Compiled, settings: Sequence[Setting],
            held: frozenset[str] = frozenset()) -> Compiled:
    """``compiled`` with every setting put in; ``held`` are the variables the planner has taken reports about.

    A setting of a number the cycle does not have (a model with no request this
    cycle) changes nothing in it.
    """
    if not settings:
        return compiled
    by_name = {canonical(p.name): p for p in parameters(descriptions, task_name, compiled)}
    for setting in settings:
        key = canonical(setting.name)
        if _is_cost(key):
            compiled = _cost_factor(compiled, key[len("cost("):-1], setting.value)
            continue
        parameter = by_name.get(key)
        if parameter is None:
            continue
        if parameter.kind is Kind.PRIOR:
            if parameter.key[0] in held:
                continue
        compiled = with_parameter(compiled, parameter, setting.value)
    return compiled


def _cost_factor(compiled: Compiled, sensor: str, factor: float) -> Compiled:
    """Every request's cost of ``sensor`` times ``factor``."""
    p = compiled.problem
    sensing = [replace(s, costs=tuple(c * factor if n == sensor else c
                                      for n, c in zip(compiled.requests[s.name].sensors, s.costs)))
               for s in p.sensing]
    return replace(compiled, problem=p.with_sensing(sensing), batches=None)
