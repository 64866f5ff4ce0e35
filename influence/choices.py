"""The closed sets of choices a task makes about its values, in plain Python (no numpy).

Kept apart from :mod:`sensorplan.influence.values` so that the description
language and the command line's parsers can name them without loading the maths.
"""

from __future__ import annotations

from enum import Enum

#: The two evaluation semantics of a report's value, the default first: ``joint``, the exact
#: influence diagram, and ``paper``, each report over its own variables (fig. 4.4).
SEMANTICS: tuple[str, ...] = ("joint", "paper")


class CostRule(Enum):
    """How the costs C_h(A_i) of a request's sensors combine into C(A_i).

    ``SUM`` is eq. 4.4.  ``MAX`` is sec. 4.4.5's rule for sensors that would
    otherwise stand idle: a request costs what its dearest sensor costs.
    """

    SUM = "sum"
    MAX = "max"
