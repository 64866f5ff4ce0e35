"""Learning the module models from runs (sec. 9.1-9.2): counts, Bayesian estimation and EM.

:mod:`.samples` holds what is learned from (a task's runs: reports and outcomes,
in pyarrow columns); :mod:`.logs` reads them from event logs; :mod:`.bins` bins a
state variable; :mod:`.estimate` turns counts into tables with pgmpy's estimators;
:mod:`.em` gives expected counts when the truth is hidden; :mod:`.learner` does it
all for a task; :mod:`.written` writes what was learned as a module description
file.  Nothing heavy is imported with the package.
"""

from typing import TYPE_CHECKING

from sensorplan.influence.lazy_names import resolver

_WHERE = {"Bins": "bins", "Learned": "learner", "LearnError": "learner", "Method": "estimate", "Runs": "samples",
          "learn": "learner"}

__all__ = sorted(_WHERE, key=str)

__getattr__, __dir__ = resolver(__name__, _WHERE)

if TYPE_CHECKING:
    from .bins import Bins
    from .estimate import Method
    from .learner import Learned, LearnError, learn
    from .samples import Runs
