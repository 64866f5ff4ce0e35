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
    """A module asks for a set of sensors (R = {Omega, t, M}); a new request replaces its last.

    ``origin`` is the token of the :class:`Link` that posted it: the planner takes a
    message only in the name of the module whose link it came through.
    """

    module: str
    request: Request
    origin: object = field(default=None, compare=False, repr=False)


@dataclass(frozen=True)
class Reported:
    """A granted module's report, and the state variables its work changed (if any)."""

    module: str
    grant: int
    report: str
    changes: Mapping[str, float] = field(default_factory=dict)
    origin: object = field(default=None, compare=False, repr=False)


class Link:
    """A module's line to the planner during one task, bound to that module: what it posts is in its own
    name, and it reaches neither the planner's clock nor another module's line.

    A module reads the time with :meth:`now`, and speaks with :meth:`request` and
    :meth:`report`.  Its messages carry the link's token, by which the planner knows
    which line each came through.  In one process this keeps a module from speaking
    for another by mistake or by a casual forgery, not from a determined one that
    digs through the interpreter's objects.
    """

    __slots__ = ("_module", "_now", "_post", "token", "open")

    def __init__(self, clock: Clock, module: str) -> None:
        self._module = module
        self._now = clock.now
        self._post = clock.post
        #: What the planner knows this line's messages by.
        self.token = object()
        self.open = True

    @property
    def module(self) -> str:
        """The module this line belongs to."""
        return self._module

    def now(self) -> float:
        """The task's time, in seconds."""
        return self._now()

    def request(self, request: Request, delay: float = 0.0) -> None:
        """Ask for ``request``'s sensors ``delay`` seconds from now."""
        if self.open:
            self._post(_delay(delay), Requested(self._module, request, self.token))

    def report(self, grant: Grant, report: str, delay: float, changes: Mapping[str, float] | None = None) -> None:
        """Report on ``grant`` ``delay`` seconds from now, with the state ``changes`` the work made."""
        if self.open:
            self._post(_delay(delay), Reported(self._module, grant.id, report, {} if changes is None else changes,
                                               self.token))


def _delay(delay: object) -> float:
    """A message's delay as the clock takes it: a number of seconds from 0 to a year; anything else is a
    ``ValueError``, which the planner counts as the module's fault."""
    if type(delay) is float and 0.0 <= delay <= MAX_DELAY:  # the common case
        return delay
    if isinstance(delay, bool) or not isinstance(delay, (int, float)):
        raise ValueError(f"a message's delay must be a number of seconds, not {type(delay).__name__}")
    # The number's own value, whatever a subclass says it is.
    seconds = float.__float__(delay) if isinstance(delay, float) else float(int.__index__(delay))
    if not 0.0 <= seconds <= MAX_DELAY:
        raise ValueError(f"a message's delay must be from 0 to {MAX_DELAY:g} seconds, not {seconds!r}")
    return seconds


#: The longest a message may be delayed: a year of task time.
MAX_DELAY = 365.0 * 24 * 3600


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
