"""Door scenarios: the experiment of chapter 7 from the command line.

The robot drives from room A to the door (odometry grows its positional
uncertainty), then the sensor planner runs the ``door_traverser`` task with the
three purposive modules until it goes through the door or aborts.  A scenario is a
run of the door task (:func:`~sensorplan.sim.task_episode.task_episode`, as
``sensorplan run`` makes) in a door world with its door at the angle asked for
(:class:`~sensorplan.sim.door_worlds.DoorWorld`), scored like any run.  Uncertainty
levels ``small``, ``medium`` and ``large`` are the positional uncertainty on arrival
at the door, in metres (:data:`UNCERTAINTY`):

* small, 5 cm: the pinger's beam clears the dilated door posts and the beta
  estimator sees the door; the door finder has nothing to add.
* medium, 18 cm: too uncertain for the pinger, still within the beta estimator's
  20 cm (table C.1); the finder's range.
* large, 40 cm: only the finder can help (its range is 50 cm, B.5).
"""

from __future__ import annotations

import asyncio
from collections import Counter
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any


from sensorplan.descriptions.compile import check_state_value
from sensorplan.descriptions.loader import Descriptions, load_library
from sensorplan.descriptions.model import Request
from sensorplan.planner.clock import Clock
from sensorplan.planner.control import PlannerConfig, TaskResult
from sensorplan.planner.log import EventLog

from .door_worlds import DoorWorld
from .facts import TASK, UNCERTAINTY, door_closed
from .lifelong import Lifelong
from .model_world import ModelWorld
from .plugin_api import ModuleFactory
from .task_episode import PlannerFactory, TaskRun, task_episode

#: Table 7.2 as printed: type, beta, uncertainty, actions, actuator action.
TABLE_72 = (
    (1, 5, "small", ("pinger",), "abort"),
    (2, 45, "small", ("pinger", "beta_est"), "abort"),
    (3, 90, "small", ("pinger", "beta_est"), "go"),
    (4, 5, "medium", ("beta_est",), "abort"),
    (5, 45, "medium", ("beta_est",), "abort"),
    (6, 90, "medium", ("beta_est", "finder", "pinger"), "go"),
    (7, 5, "large", ("finder", "pinger"), "abort"),
    (8, 45, "large", ("finder", "pinger", "beta_est"), "abort"),
    (9, 90, "large", ("finder", "pinger", "beta_est"), "go"),
)


def parse_uncertainty(text: str) -> float:
    """``small``, ``medium``, ``large`` or a number of metres >= 0."""
    if text in UNCERTAINTY:
        return UNCERTAINTY[text]
    try:
        value = float(text)
    except ValueError:
        raise ValueError(f"uncertainty {text!r}: expected small, medium, large or metres") from None
    try:
        return check_state_value("uncertainty", value)
    except ValueError as exc:
        raise ValueError(f"uncertainty {text!r}: {exc}") from None


@dataclass
class Episode:
    """One door scenario: the door, the uncertainty, the world, and the run of the door task in it."""

    beta: float
    uncertainty: float
    world: str
    run: TaskRun
    #: How far the robot truly was from where it believed, at the end (metres; the experimenter's view).
    final_error: float = float("nan")

    @property
    def result(self) -> TaskResult:
        """The planner's task: its cycles, actions and actuator action."""
        return self.run.result

    @property
    def tec_path(self) -> list[tuple[str, str]]:
        """Fig. 4.2's steps: (state, event) from go-to-door to the exit."""
        return list(self.run.tec_path)

    @property
    def exit(self) -> str:
        """Where the drive ended: ``room-B`` or ``aborted``."""
        return self.run.exit

    @property
    def log(self) -> EventLog:
        return self.run.log

    def to_json(self) -> dict[str, Any]:
        """``run``'s JSON of the door task (truth, utility, clairvoyant, ...) with the door's beta, uncertainty,
        world and final error."""
        return {"beta": self.beta, "uncertainty": self.uncertainty, "world": self.world, **self.run.to_json(),
                "final_error": self.final_error}


async def door_episode(
    beta: float,
    uncertainty: float,
    world: str = "model",
    seed: int = 0,
    log: EventLog | None = None,
    clock: Clock | None = None,
    descriptions: Descriptions | None = None,
    config: PlannerConfig = PlannerConfig(),
    at_end: Callable[[Any, Sequence[Any]], None] | None = None,
    shared: bool = False,
    modules: Mapping[str, ModuleFactory] | None = None,
    lifelong: Lifelong = Lifelong(),
    task: str = TASK,
    planner: PlannerFactory | None = None,
) -> Episode:
    """One drive from room A to room B through a door at ``beta`` degrees.

    ``world`` is ``model`` or ``sim`` (:data:`~sensorplan.sim.worlds.WORLDS`);
    ``uncertainty`` is the robot's positional uncertainty on arrival, in metres.
    ``at_end`` is called with the world and its modules when the task is over,
    before the world is closed (for pictures of the pybullet scene).  ``shared``
    builds the pybullet scene on the process's one connection (a study's worker).
    ``modules`` are module plug-ins standing for some of the three modules, by name.
    ``lifelong`` is what the robot brings from the episodes before (its learned
    tables, its worn sensors).  ``task`` is the door task of ``descriptions`` to run
    (the bag's, ``door_bag``, has more modules); ``planner`` stands for the sensor
    planner (:func:`~sensorplan.sim.task_episode.task_episode`).

    Examples
    --------
    >>> import asyncio
    >>> e = asyncio.run(door_episode(90.0, UNCERTAINTY["small"]))
    >>> e.result.actions, e.result.actuator_action, e.exit
    (['pinger', 'beta_est'], 'go', 'room-B')
    """
    descriptions = descriptions or load_library("door")
    seen: dict[str, float] = {}

    def ended(world: Any) -> None:  # the world task_episode opened, a DoorWorld
        if at_end is not None:
            at_end(world.scene, world.made)
        seen["error"] = world.position_error()

    run = await task_episode(descriptions, task, (), {"uncertainty": uncertainty}, None, seed, config,
                             log or EventLog(), clock, world=DoorWorld.at_beta(world, beta, shared),
                             modules=modules, at_end=ended, lifelong=lifelong, planner=planner)
    return Episode(beta, uncertainty, world, run, seen["error"])


def run_door(beta: float, uncertainty: float, world: str = "model", seed: int = 0,
             log: EventLog | None = None) -> Episode:
    """:func:`door_episode` on the simulated clock.

    Examples
    --------
    Table 7.2's row 7: a closed door, and too uncertain a position for the pinger:

    >>> e = run_door(5.0, UNCERTAINTY["large"])
    >>> e.result.actions, e.result.actuator_action, e.result.end
    (['finder', 'pinger'], 'abort', <TaskEnd.A0: 'A0'>)
    """
    return asyncio.run(door_episode(beta, uncertainty, world, seed, log))


@dataclass
class Row:
    """One row of Table 7.2 as run: the paper's sequence and action beside what the runs gave."""

    type: int
    beta: float
    uncertainty: str
    paper_actions: tuple[str, ...]
    paper_action: str
    sequences: Counter
    actuator_actions: Counter

    @property
    def most_frequent(self) -> tuple[tuple[str, ...], str]:
        (sequence, _), = self.sequences.most_common(1)
        (action, _), = self.actuator_actions.most_common(1)
        return sequence, action

    @property
    def match(self) -> bool:
        sequence, action = self.most_frequent
        return sequence == self.paper_actions and action == self.paper_action

    @property
    def runs(self) -> int:
        return sum(self.sequences.values())

    @property
    def right_action(self) -> str:
        """The action that is right for the door: go if and only if it is open (beta >= 60, Table 7.2)."""
        return "abort" if door_closed(self.beta) else "go"

    @property
    def paper_sequence_runs(self) -> int:
        """How many runs granted exactly the paper's sequence of modules."""
        return self.sequences[self.paper_actions]

    @property
    def right_action_runs(self) -> int:
        """How many runs took the right actuator action."""
        return self.actuator_actions[self.right_action]


def table72(world: str = "model", runs: int = 1, seed: int = 0,
            rows: Sequence[tuple] = TABLE_72, config: PlannerConfig = PlannerConfig()) -> list[Row]:
    """Every row of Table 7.2 run ``runs`` times (seeds ``seed``, ``seed+1``, ...).

    Examples
    --------
    >>> rows = table72()
    >>> sum(row.match for row in rows), len(rows)
    (9, 9)
    >>> rows[5].most_frequent
    (('beta_est', 'finder', 'pinger'), 'go')
    """
    descriptions = load_library("door")
    out = []
    for kind, beta, level, actions, action in rows:
        sequences: Counter = Counter()
        actuator: Counter = Counter()
        for k in range(runs):
            e = asyncio.run(door_episode(beta, UNCERTAINTY[level], world, seed + k, descriptions=descriptions,
                                         config=config))
            sequences[tuple(e.result.actions)] += 1
            actuator[e.result.actuator_action] += 1
        out.append(Row(kind, beta, level, tuple(actions), action, sequences, actuator))
    return out


def module_requests(uncertainty: float) -> list:
    """The requests the three modules of the model world make at ``uncertainty`` metres."""
    world = ModelWorld(beta=90.0, uncertainty=uncertainty)
    return [Request(m.model, m.times) for m in world.modules() if m.wants_sensors()]


def model_world_state(uncertainty: float) -> dict[str, float]:
    """The state variables of the model world at ``uncertainty`` metres (the heading's is its own)."""
    return dict(ModelWorld(beta=90.0, uncertainty=uncertainty).variables())
