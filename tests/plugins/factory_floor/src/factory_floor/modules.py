"""A thermometer module that asks for a longer look when the machine is likely worn."""

from __future__ import annotations

from sensorplan.descriptions.model import Request


class CarefulThermo:
    """The module plug-in ``careful_thermo``: the thermo module, asking for twice the thermometer's time."""

    def __init__(self, context) -> None:
        self.name, self.robot = context.name, context.robot
        (base,) = context.requests or (Request("thermo", {"arm": 1.0, "thermometer": 2.0}),)
        self.request = Request(base.model, {s: 2 * t for s, t in base.times.items()})
        self.done = self.working = False

    def _ask(self, link) -> None:
        if not self.done and not self.working:
            link.request(self.request, 0.05)

    def start(self, link) -> None:
        self._ask(link)

    def granted(self, grant, link) -> None:
        self.working = True
        link.report(grant, self.robot.reading(grant.request), grant.duration, {})

    def rejected(self, request, decision, link) -> None:
        if decision.cause.name == "GRANT_LIMIT":
            self.done = True

    def preempted(self, grant, link) -> None:
        self.working = False

    def updated(self, link) -> None:
        self.working = False
        self._ask(link)

    def stop(self, link) -> None:
        self.done = True
