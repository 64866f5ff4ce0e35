"""The size limits of exact computations (README, "Limits and bad input").

Exact evaluation over several variables at once (the joint EVPI, an influence
diagram solved whole, a decision tree over state combinations) grows with the
product of their state counts.  Each is sized before anything is built and
refused with :class:`TooLarge` over its limit, so that no request can exhaust
the machine's memory.

>>> check_size("the joint EVPI", ["a", "b"], 2 * 2 * 2, limit=10)
>>> try:
...     check_size("the joint EVPI", [f"v{i}" for i in range(30)], 2**31)
... except TooLarge as exc:
...     print(exc.size, exc.limit, exc.names[-1])
2147483648 4194304 v29
"""

from __future__ import annotations

from collections.abc import Sequence

#: The one tolerance for a probability table's column (or a prior) to count as normalised, wherever it comes
#: from: a description file (``check`` and every command alike) or the Python API.  Seven digits, as a user
#: writes 1/3 as "0.3333333"; a column within it is renormalised (:func:`~.values.normalised`).
PROBABILITY_TOLERANCE = 1e-6

#: Entries of one joint table (utility or probability over the variables' states and the actions).
MAX_TABLE_ENTRIES = 2**22
#: Nodes of one decision tree.
MAX_TREE_NODES = 50_000
#: A tree's picture, sized before it is drawn: pixels (a PNG that image viewers and Pillow open; measured
#: on a 2-core machine, about 0.5 MB of memory per drawn leaf), and nodes (about 12 ms each to draw).
MAX_PICTURE_PIXELS = 50_000_000
MAX_PICTURE_NODES = 2_000
#: Nodes of a tree's interactive page (``--format html``): the page holds them all, laid out in the browser.
MAX_PAGE_NODES = 5_000


class TooLarge(ValueError):
    """A computation refused because it would need more than its documented size."""

    def __init__(self, what: str, names: Sequence[str], size: int, limit: int, unit: str,
                 kind: str = "variables") -> None:
        shown = ", ".join(names[:8]) + (f", ... ({len(names)} {kind})" if len(names) > 8 else "")
        over = f" over {shown}" if names else ""
        super().__init__(f"{what}{over} needs {size} {unit}; the limit is {limit}")
        self.what, self.names, self.size, self.limit = what, tuple(names), size, limit


def check_size(what: str, names: Sequence[str], entries: int, limit: int = MAX_TABLE_ENTRIES,
               unit: str = "table entries", kind: str = "variables") -> None:
    """Raise :class:`TooLarge` when ``entries`` exceeds ``limit``; ``names`` are the ``kind`` it is over."""
    if entries > limit:
        raise TooLarge(what, list(names), entries, limit, unit, kind)
