"""How the door modules deal with the planner, in either world (sec. 4.1, 5.2-5.3).

A module asks for its sensors when the task starts and after every report, until
the planner says it has had its grants for this task (``GrantReason.GRANT_LIMIT``); a module at
work does not ask again until its own report has been taken in.  When granted it
does its work at once and reports when the time it asked for has passed (the
modules are contract algorithms, sec. 5.4).  Subclasses say what they ask for
(``model`` and ``times``), whether they want the sensors now, and what their work
reports.
"""

from __future__ import annotations

from sensorplan.descriptions.model import Request
from sensorplan.planner.grants import Decision, GrantReason
from sensorplan.planner.modules import Grant, Link

from .facts import ModuleFacts

#: Latency of a module's answer to a message from the planner (seconds).
LATENCY = 0.05


class AskingModule:
    """A door module with a view of the robot in its world (what the robot has, not the truth).

    ``facts`` (Table 7.1) give its name, its model and the seconds it asks for.
    """

    facts: ModuleFacts

    def __init__(self, robot: object) -> None:
        self.robot = robot
        self.done = False
        self.working = False
        self.busy_until = 0.0

    def wants_sensors(self) -> bool:
        return True

    def work(self) -> tuple[str, dict[str, float]]:
        """Do the module's sensing; return its report and the state variables it changed."""
        raise TypeError(f"{type(self).__name__} does not say what its work reports")

    @property
    def name(self) -> str:
        return self.facts.name

    @property
    def model(self) -> str:
        return self.facts.model

    @property
    def times(self) -> dict[str, float]:
        return dict(self.facts.times)

    def _ask(self, link: Link) -> None:
        if not self.done and not self.working and self.wants_sensors():
            link.request(Request(self.model, self.times), LATENCY)

    def start(self, link: Link) -> None:
        self._ask(link)

    def updated(self, link: Link) -> None:
        if self.working and link.now() >= self.busy_until:
            self.working = False  # this module's own report has been taken in
        self._ask(link)

    def rejected(self, request: Request, decision: Decision, link: Link) -> None:
        if decision.cause is GrantReason.GRANT_LIMIT:
            self.done = True

    def preempted(self, grant: Grant, link: Link) -> None:
        self.working = False

    def stop(self, link: Link) -> None:
        self.done = True

    def granted(self, grant: Grant, link: Link) -> None:
        self.working = True
        self.busy_until = link.now() + grant.duration
        report, changes = self.work()
        link.report(grant, report, grant.duration, changes)
