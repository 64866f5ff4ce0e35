"""The one error type of the description language, carrying FILE:LINE:COL places."""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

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


@dataclass(frozen=True)
class Problem:
    """One thing wrong, where it is, and (in the message) what was expected."""

    where: Location | str
    message: str

    def __str__(self) -> str:
        return f"{self.where}: {self.message}"


class DescriptionError(Exception):
    """Description files that cannot be used, with every problem found.

    ``str(error)`` is one ``FILE:LINE:COL: what is wrong`` line per problem, in
    file order, at most :data:`~sensorplan.descriptions.limits.MAX_PROBLEMS_SHOWN`
    of them and then how many more there are.
    """

    def __init__(self, problems: Iterable[Problem]) -> None:
        self.problems = sorted(problems, key=_order)
        lines = [str(p) for p in self.problems[:MAX_PROBLEMS_SHOWN]]
        if len(self.problems) > MAX_PROBLEMS_SHOWN:
            lines.append(f"... and {len(self.problems) - MAX_PROBLEMS_SHOWN} more problems")
        super().__init__("\n".join(lines))

    @classmethod
    def at(cls, where: Location | str, message: str) -> "DescriptionError":
        return cls([Problem(where, message)])


def _order(p: Problem) -> tuple:
    w = p.where
    return (w.file, w.line, w.column) if isinstance(w, Location) else (str(w), 0, 0)

