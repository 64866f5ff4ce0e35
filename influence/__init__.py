"""Decision analysis for sensor planning (chapters 2-4 of the specification).

Influence diagrams whose chance part is a pgmpy Bayesian network; the paper's value
functions (EU, Bayes decision rule, EVSI, EVPI, the investment ratios); the myopic
sensor-planning problem, one type whose world variables form a Bayesian network, in two
evaluation semantics, answered by registered engines (numpy, pgmpy); decision trees as networkx
graphs with folding back, export and drawing.  Knows nothing of files, robots or
time.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from .lazy_names import resolver

#: Where each public name lives.  Submodules are imported on first use, so that
#: what needs only the numpy maths (the planner's hot path, ``sensorplan --help``)
#: never pays for pgmpy and networkx.
_WHERE = {
    "Decision": "diagram", "InfluenceDiagram": "diagram", "UtilityTable": "diagram",
    "diagram_evpi": "information", "diagram_evsi": "information", "value_of_observing": "information",
    "ChanceNetwork": "network", "ChanceVariable": "chance",
    "DEFAULT_SEMANTICS": "sensing", "SEMANTICS": "sensing", "Assessment": "sensing", "Finding": "sensing",
    "SensingProblem": "sensing", "SensoryAction": "sensing", "Valuation": "sensing",
    "to_influence_diagram": "sensing",
    "Engine": "engines", "action_values": "engines", "assess": "engines", "assess_all": "engines",
    "beliefs": "engines", "choose": "engines", "evpi": "engines", "register": "engines",
    "together_evsi": "engines", "uninformed": "engines", "valuation": "engines",
    "Solution": "solver", "meu": "solver", "solve": "solver",
    "add_chance": "trees", "add_decision": "trees", "add_terminal": "trees", "decision_tree": "trees",
    "fold_back": "trees", "myopic_tree": "trees", "new_tree": "trees", "optimal_path": "trees",
    "propagate_costs": "trees",
    "TooLarge": "limits",
}

__all__ = sorted(_WHERE)


__getattr__, __dir__ = resolver(__name__, _WHERE)


if TYPE_CHECKING:
    from .chance import ChanceVariable
    from .diagram import Decision, InfluenceDiagram, UtilityTable
    from .engines import (Engine, action_values, assess, assess_all, beliefs, choose, evpi, register, together_evsi,
                          uninformed, valuation)
    from .information import diagram_evpi, diagram_evsi, value_of_observing
    from .limits import TooLarge
    from .network import ChanceNetwork
    from .sensing import (DEFAULT_SEMANTICS, SEMANTICS, Assessment, Finding, SensingProblem, SensoryAction, Valuation,
                          to_influence_diagram)
    from .solver import Solution, meu, solve
    from .trees import (add_chance, add_decision, add_terminal, decision_tree, fold_back, myopic_tree, new_tree,
                        optimal_path, propagate_costs)
