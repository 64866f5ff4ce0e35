"""A machine whose spindle wears: the truth is its wear, and the probes read physics, not tables.

The wear w is drawn in [0, 1]: fine below 0.4, worn below 0.8, broken above (the
state is drawn from the task's priors, then w uniformly within it).  The
thermometer reads 50 + 40 w degrees with noise, hot above 75; the accelerometer
reads a vibration of 0.2 + 2 w with noise; the camera sees a crack when the wear
has opened one (w > 0.85), and now and then a shadow.
"""

from __future__ import annotations

import numpy as np

from sensorplan.descriptions.compile import State, TaskCompiler
from sensorplan.planner.clock import SimulatedClock
from sensorplan.sim.plugin_api import modules_for
from sensorplan.sim.task_world import draw_truth, task_module

BANDS = {"machine_ok": (0.0, 0.4), "machine_worn": (0.4, 0.8), "machine_broken": (0.8, 1.0)}


class FloorRobot:
    """What a module on the floor has: its probes' readings, never the wear itself."""

    __slots__ = ("_machine",)

    def __init__(self, machine: "WearingMachine") -> None:
        self._machine = machine

    def reading(self, request) -> str:
        return self._machine.probe(request.model)


class WearingMachine:
    """The world plug-in ``wearing_machine`` (sensorplan.sim.plugin_api.World)."""

    def __init__(self, setup) -> None:
        self.setup = setup
        self.rng = np.random.default_rng(setup.seed)
        self.compiler = setup.compiler or TaskCompiler(setup.descriptions, setup.task, setup.engine)
        self.state = dict(setup.state)
        self.truth = draw_truth(self.compiler, State(self.state), dict(setup.truth), self.rng)
        low, high = BANDS[self.truth.states["machine"]]
        self.wear = float(self.rng.uniform(low, high))
        self._clock = SimulatedClock()

    @classmethod
    def open(cls, setup) -> "WearingMachine":
        return cls(setup)

    def probe(self, model: str) -> str:
        if model == "thermo":
            return "runs_hot" if 50 + 40 * self.wear + self.rng.normal(0, 6) > 75 else "runs_cool"
        if model == "vibration":
            amplitude = 0.2 + 2 * self.wear + self.rng.normal(0, 0.3)
            return "smooth" if amplitude < 0.9 else "rough" if amplitude < 1.7 else "shaking"
        if model == "inspector":
            shadow = self.rng.random() < 0.1
            return "looks_cracked" if self.wear > 0.85 or shadow else "looks_fine"
        raise ValueError(f"the floor has no probe for model {model!r}")

    def variables(self):
        return dict(self.state)

    def apply(self, changes) -> None:
        self.state.update(changes)

    def clock(self):
        return self._clock

    def modules(self):
        return modules_for(self.setup, self.compiler.module_of, FloorRobot(self), task_module)

    def true_state(self):
        return State(self.state, {}, self.truth.findings(self.compiler.grouping))

    def close(self) -> None:
        pass
