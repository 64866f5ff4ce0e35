"""A robot's episodes one after another: the models it learns while it works, and the sensors that wear.

Between episodes a robot carries two things the files do not say (sec. 9.2): what
it has learned of its models (:class:`~sensorplan.learning.online.Tracking`,
``--learn``), and how worn its sensors are, by its age in episodes
(:mod:`.wear`).  :class:`Lifelong` holds both; the planner plans each episode with
:meth:`Lifelong.believed` (the learned tables, or with ``oracle`` the worn tables as
they truly are, or the files'), and :meth:`Lifelong.after` is the robot after it.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

from .wear import Wear, oracle

if TYPE_CHECKING:
    from sensorplan.descriptions.compile import TaskCompiler
    from sensorplan.descriptions.loader import Descriptions
    from sensorplan.influence.sensing import Finding
    from sensorplan.learning.online import Tracking

    from .task_episode import TaskRun


@dataclass(frozen=True)
class Lifelong:
    """What a robot brings to its next episode: what it learned (None: it does not learn), its worn
    models, its age in episodes, and whether its planner knows the true worn tables (an oracle)."""

    tracking: "Tracking | None" = None
    wear: tuple[Wear, ...] = ()
    age: int = 0
    oracle: bool = False

    def __post_init__(self) -> None:
        if self.oracle and self.tracking is not None:
            raise ValueError("an oracle knows the true tables; it does not learn them")

    def believed(self, descriptions: "Descriptions") -> "Descriptions | None":
        """What the planner plans with, where it is not the files (None)."""
        if self.tracking is not None:
            return self.tracking.believed(descriptions)
        if self.oracle and self.wear:
            return oracle(descriptions, self.wear, self.age)
        return None

    def after(self, compiler: "TaskCompiler", run: "TaskRun", evidence: Sequence["Finding"] = ()) -> "Lifelong":
        """The robot after ``run``, begun with ``evidence`` known: one episode older, and what it learned
        (``compiler`` is the files' task, whose prior and utilities the update reads)."""
        if self.tracking is None:
            return replace(self, age=self.age + 1)
        from sensorplan.learning.online import Observed, observed

        return replace(self, age=self.age + 1,
                       tracking=observed(self.tracking, compiler, Observed.of(run.result, run.utility), evidence))
