"""The one error type of the description language, carrying FILE:LINE:COL places."""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

from .model import Location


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
    file order.
    """

    def __init__(self, problems: Iterable[Problem]) -> None:
        self.problems = sorted(problems, key=_order)
        super().__init__("\n".join(str(p) for p in self.problems))

    @classmethod
    def at(cls, where: Location | str, message: str) -> "DescriptionError":
        return cls([Problem(where, message)])


def _order(p: Problem) -> tuple:
    w = p.where
    return (w.file, w.line, w.column) if isinstance(w, Location) else (str(w), 0, 0)
