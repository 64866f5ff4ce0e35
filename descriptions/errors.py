"""The one error type of the description language, carrying FILE:LINE:COL places."""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from enum import Enum

from .limits import MAX_PROBLEMS_SHOWN, MESSAGE_VALUE_CHARS
from .model import Location


def shown(value: object, limit: int = MESSAGE_VALUE_CHARS) -> str:
    """``repr(value)`` for a message, cut to about ``limit`` characters.

    Messages quote what the user wrote; a value of any size must not make a
    message of that size.

    >>> shown("L1 * 2")
    "'L1 * 2'"
    >>> shown("x" * 1000)[-30:]
    "xxxxxxxx...' (1000 characters)"
    """
    if isinstance(value, str):
        if len(value) <= limit:
            return repr(value)
        return repr(value[: limit - 3] + "...") + f" ({len(value)} characters)"
    if isinstance(value, int) and not isinstance(value, bool) and value.bit_length() > 4 * limit:
        return f"an integer of {value.bit_length()} bits"
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def clip(text: str, limit: int = 2 * MESSAGE_VALUE_CHARS) -> str:
    """``text`` (a message from elsewhere, unquoted) cut to ``limit`` characters.

    >>> clip("math domain error")
    'math domain error'
    >>> len(clip("y" * 10**6))
    160
    """
    return text if len(text) <= limit else text[: limit - 3] + "..."


def listing(names: Iterable[str], limit: int = 12) -> str:
    """Names joined by commas for a message, at most ``limit`` of them.

    >>> listing(["a", "b"])
    'a, b'
    >>> listing([f"z{i}" for i in range(100)], limit=3)
    'z0, z1, z2, ... (100 in all)'
    """
    items = list(names)
    if len(items) <= limit:
        return ", ".join(items)
    return ", ".join(items[:limit]) + f", ... ({len(items)} in all)"


class Given(Enum):
    """What a caller gives besides the description files: a task, a state, a request, a report.

    A mistake in one of them is placed on it instead of on a file.  The core names
    them in the domain's words (``state: ...``); a front end names them its own way
    (the command line says ``--state: ...``) through :meth:`DescriptionError.render`.
    """

    TASK = "task"
    STATE = "state"
    REQUEST = "request"
    #: A report taken in before valuing (a finding).
    REPORT = "report"
    #: The semantics asked for instead of the task's.
    SEMANTICS = "semantics"
    #: Hard evidence on a variable (``door=door_open``).
    EVIDENCE = "evidence"
    #: Virtual evidence: a likelihood over a variable's states.
    LIKELIHOOD = "likelihood"


@dataclass(frozen=True)
class Problem:
    """One thing wrong, where it is, and (in the message) what was expected.

    ``message`` may contain ``{state}``, ``{request}`` or ``{task}``: the way to give
    that input, filled in by whoever shows the problem.
    """

    where: Location | Given | str
    message: str

    def parts(self, names: Mapping[Given, str] | None = None) -> tuple[str, str]:
        """``(where, message)``, with the inputs named by ``names`` (default: their domain words)."""
        names = names or {}
        message = self.message
        for g in Given:
            message = message.replace("{" + g.value + "}", names.get(g, f"the {g.value}"))
        where = names.get(self.where, self.where.value) if isinstance(self.where, Given) else str(self.where)
        return where, message

    def render(self, names: Mapping[Given, str] | None = None, caller: str = "") -> str:
        """``WHERE: message``, with the inputs named by ``names``; one placed on an input begins with
        ``caller: `` when a caller is named (the command that was given it)."""
        line = ": ".join(self.parts(names))
        return f"{caller}: {line}" if caller and isinstance(self.where, Given) else line

    def __str__(self) -> str:
        return self.render()


class DescriptionError(Exception):
    """Description files that cannot be used, with every problem found.

    ``str(error)`` is one ``FILE:LINE:COL: what is wrong`` line per problem, in
    file order, at most :data:`~sensorplan.descriptions.limits.MAX_PROBLEMS_SHOWN`
    of them and then how many more there are.
    """

    def __init__(self, problems: Iterable[Problem]) -> None:
        self.problems = sorted(problems, key=_order)
        super().__init__(self.render())

    def render(self, names: Mapping[Given, str] | None = None, caller: str = "") -> str:
        """The message, with the caller's inputs named by ``names`` (see :class:`Given`) and a problem placed
        on one of them begun by ``caller`` (see :meth:`Problem.render`)."""
        lines = [p.render(names, caller) for p in self.problems[:MAX_PROBLEMS_SHOWN]]
        if len(self.problems) > MAX_PROBLEMS_SHOWN:
            lines.append(f"... and {len(self.problems) - MAX_PROBLEMS_SHOWN} more problems")
        return "\n".join(lines)

    @classmethod
    def at(cls, where: Location | Given | str, message: str) -> "DescriptionError":
        """An error with one problem; a ``str`` place is used as it is (e.g. a file name)."""
        return cls([Problem(where, message)])


def _order(p: Problem) -> tuple:
    w = p.where
    if isinstance(w, Location):
        return (w.file, w.line, w.column)
    return (w.value if isinstance(w, Given) else str(w), 0, 0)

