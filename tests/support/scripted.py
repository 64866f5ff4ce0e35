"""A scripted purposive module and a still world, for planner tests that need no simulator.

The module follows the protocol of :mod:`sensorplan.planner.modules` to the letter:
it asks for its requests when the task starts and reports what it is told to.
"""

from __future__ import annotations


class Scripted:
    """Asks for ``requests`` at the start (one every 10 ms), reports ``report`` with ``changes`` when granted."""

    def __init__(self, name, requests, report, changes=None):
        self.name, self.requests, self.report, self.changes = name, list(requests), report, dict(changes or {})

    def start(self, link):
        for k, request in enumerate(self.requests):
            link.request(request, 0.01 * k)

    def granted(self, grant, link):
        link.report(grant, self.report, grant.duration, self.changes)

    def rejected(self, request, decision, link):
        pass

    def preempted(self, grant, link):
        pass

    def updated(self, link):
        pass

    def stop(self, link):
        pass


class Still:
    """A world whose state variables change only by the modules' reports."""

    def __init__(self, values=None):
        self.values = dict(values or {})

    def variables(self):
        return dict(self.values)

    def apply(self, changes):
        self.values.update(changes)
