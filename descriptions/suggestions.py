""""Did you mean ...?": the known name nearest to a misspelt one, from an index, for the first few only.

``difflib`` compares a name with every candidate, so a check that suggested a
name for each of 4,000 unknown states among 4,000 took a minute, and 8,000 four
(it was quadratic).  Here the known names are indexed by length, a name is compared
only with those whose length lets ``difflib``'s ratio reach the cutoff (at most
:data:`MAX_COMPARED` of them, those sharing its first letter first), and one
:class:`Suggestions` gives at most
:data:`MAX_SUGGESTED` suggestions: past a few mistakes, a list of them helps more
than a guess for each.

Examples
--------
>>> s = Suggestions(["door_open", "door_closed", "pos_right"])
>>> s.hint("door_opne")
'; did you mean door_open?'
>>> s.hint("nothing_alike")
''
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Iterable, Sequence

#: Suggestions one check gives, at most.
MAX_SUGGESTED = 20
#: Candidates a name is compared with, at most.
MAX_COMPARED = 200


class Suggestions:
    """The known names of one check (a task's states, a model's reports, ...), and how many it has suggested."""

    def __init__(self, known: Iterable[str], cutoff: float = 0.6) -> None:
        self.cutoff = cutoff
        self.given = 0
        self._by_length: dict[int, list[str]] = {}
        for name in dict.fromkeys(known):
            self._by_length.setdefault(len(name), []).append(name)

    def nearest(self, name: str) -> str | None:
        """The known name nearest to ``name``, or None (none near enough, or enough suggested already)."""
        if self.given >= MAX_SUGGESTED:
            return None
        self.given += 1
        # A ratio 2M / (a + b) >= c needs b within a c / (2 - c) and a (2 - c) / c: no other length can match.
        c, a = self.cutoff, len(name)
        lengths = (range(math.ceil(a * c / (2 - c) - 1e-9), math.floor(a * (2 - c) / c + 1e-9) + 1) if c > 0
                   else self._by_length)  # the 1e-9: 3 * 1.4 / 0.6 is 6.999... in floats, and 7 can match
        near = [n for length in lengths for n in self._by_length.get(length, ())]
        if len(near) > MAX_COMPARED:
            near = sorted(near, key=lambda c: (c[:1] != name[:1], abs(len(c) - len(name))))[:MAX_COMPARED]
        close = difflib.get_close_matches(name, near, n=1, cutoff=self.cutoff)
        return close[0] if close else None

    def hint(self, name: str) -> str:
        """``"; did you mean NAME?"`` for the nearest known name, or ``""``."""
        close = self.nearest(name)
        return f"; did you mean {close}?" if close else ""


def nearest(name: str, known: Iterable[str], cutoff: float = 0.6) -> str | None:
    """The known name nearest to ``name`` (one question: a flag, a world, a model), or None.

    >>> nearest("--taks", ["--task", "--state"])
    '--task'
    """
    return Suggestions(known, cutoff).nearest(name)


def hint_for(name: str, names: Sequence[str], what: str) -> str:
    """A hint for an unknown ``name``: the nearest of ``names``, else the first 20 of them after ``what``.

    >>> hint_for("mod", ["mood"], "the variables are"), hint_for("x", ["mood"], "the variables are")
    ('did you mean mood?', 'the variables are mood')
    """
    close = nearest(name, list(names))
    if close:
        return f"did you mean {close}?"
    return f"{what} {', '.join(names[:20])}" + (" ..." if len(names) > 20 else "")
