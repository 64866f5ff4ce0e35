"""What the planner knows of a purposive module: the messages they exchange (sec. 4.1-4.2).

A module is told when its services are wanted, granted, rejected, preempted, when the
state has changed, and when to stop.  It answers when it likes by posting
:class:`Requested` and :class:`Reported` events through its :class:`Link`; it holds
the tokens of a :class:`Grant` until it reports or is preempted.  Modules are
domain objects (``sensorplan.sim``); the planner only sees this protocol.
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Protocol

from sensorplan.descriptions.model import Request

from .clock import Clock

if TYPE_CHECKING:
    from .grants import Decision

_ids = itertools.count(1)


@dataclass(frozen=True)
class Grant:
    """Tokens passed to a module: its request, when, and for how long (the longest time asked)."""

    module: str
    request: Request
    start: float
    id: int = field(default_factory=lambda: next(_ids))

    @property
    def duration(self) -> float:
        return max(self.request.times.values())

    def remaining(self, now: float) -> float:
        return max(0.0, self.start + self.duration - now)


@dataclass(frozen=True)
class Requested:
    """A module asks for a set of sensors (R = {Omega, t, M}); a new request replaces its last."""

    module: str
    request: Request


@dataclass(frozen=True)
class Reported:
    """A granted module's report, and the state variables its work changed (if any)."""

    module: str
    grant: int
    report: str
    changes: Mapping[str, float] = field(default_factory=dict)


class Link:
    """A module's line to the planner during one task."""

    def __init__(self, clock: Clock, module: str) -> None:
        self.clock = clock
        self.module = module
        self.open = True

    def request(self, request: Request, delay: float = 0.0) -> None:
        if self.open:
            self.clock.post(delay, Requested(self.module, request))

    def report(self, grant: Grant, report: str, delay: float, changes: Mapping[str, float] | None = None) -> None:
        if self.open:
            self.clock.post(delay, Reported(self.module, grant.id, report, dict(changes or {})))


class PurposiveModule(Protocol):
    """What the planner needs of a module: its name and the protocol's six methods.

    :func:`sensorplan.planner.conformance.check_module` checks that a module keeps it.
    """

    @property
    def name(self) -> str:
        """The module's name, as the task lists it."""

    def start(self, link: Link) -> None:
        """The task wants this module's services; it may request sensors from now on."""

    def granted(self, grant: Grant, link: Link) -> None:
        """The tokens are the module's: work, then report through ``link``."""

    def rejected(self, request: Request, decision: Decision, link: Link) -> None:
        """The request was not granted this time; ``decision.cause`` says why."""

    def preempted(self, grant: Grant, link: Link) -> None:
        """The tokens are taken back before the work is done; no report is expected."""

    def updated(self, link: Link) -> None:
        """A report changed the beliefs or the state."""

    def stop(self, link: Link) -> None:
        """The task is over: stop requesting."""
