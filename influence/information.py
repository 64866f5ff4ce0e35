"""The value of information on a general influence diagram (sec. 2.5-2.6).

For the myopic sensing problem of chapter 4, :func:`sensorplan.influence.evpi`
and :func:`sensorplan.influence.assess` give the same numbers in either semantics;
here they are computed on any diagram, exactly.

EVPI of a set of chance variables: how much the maximum expected utility grows
when a decision (by default the first) is taken knowing them.  EVSI of an
observation: the same for a variable that is only evidence about the state, such
as a sensor report; it may be a variable of the diagram or a new one with its
conditional probability table.

Example, fig. 2.6-2.7 (the Godfather, Mr Perfect and Mr Loose):

>>> from sensorplan.influence import examples
>>> d = examples.godfather()
>>> round(diagram_evpi(d, ["mood"]), 6)
39.2
>>> round(diagram_evsi(d, examples.mr_loose()), 6)
27.16
"""

from __future__ import annotations

from collections.abc import Sequence

from .diagram import InfluenceDiagram
from .network import ChanceVariable
from .solver import meu


def value_of_observing(
    diagram: InfluenceDiagram,
    variables: Sequence[str],
    before: str | None = None,
    extra: Sequence[ChanceVariable] = (),
) -> float:
    """MEU with ``variables`` observed before decision ``before``, minus the MEU without."""
    informed = diagram.with_observation(variables, before, extra)
    uninformed = diagram.with_observation((), before, extra) if extra else diagram
    return meu(informed) - meu(uninformed)


def diagram_evpi(diagram: InfluenceDiagram, variables: Sequence[str] | None = None, before: str | None = None) -> float:
    """The expected value of perfect information on ``variables`` (default: all chance).

    The variables must not be influenced by decision ``before`` or a later one
    (perfect information is about the state, not about the future).
    """
    chosen = list(variables) if variables is not None else list(diagram.chance_variables)
    return value_of_observing(diagram, chosen, before)


def diagram_evsi(diagram: InfluenceDiagram, observation: str | ChanceVariable, before: str | None = None) -> float:
    """The expected value of sample information of one observation.

    ``observation`` is the name of a chance variable of the diagram, or a new
    :class:`ChanceVariable` (a report with its P(report | parents)) to add.
    """
    if isinstance(observation, ChanceVariable):
        return value_of_observing(diagram, [observation.name], before, [observation])
    return value_of_observing(diagram, [observation], before)
