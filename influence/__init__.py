"""Decision analysis for sensor planning (chapters 2-4 of the specification).

Influence diagrams whose chance part is a pgmpy Bayesian network; the paper's value
functions (EU, Bayes decision rule, EVSI, EVPI, the investment ratios); the myopic
sensor-planning problem in two evaluation semantics, for independent world variables
and for a Bayesian network of them, with a numpy and a pgmpy engine; decision trees as networkx
graphs with folding back, export and drawing.  Knows nothing of files, robots or
time.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

#: Where each public name lives.  Submodules are imported on first use, so that
#: what needs only the numpy maths (the planner's hot path, ``sensorplan --help``)
#: never pays for pgmpy and networkx.
_WHERE = {
    "Decision": "diagram", "InfluenceDiagram": "diagram", "UtilityTable": "diagram",
    "diagram_evpi": "information", "diagram_evsi": "information", "value_of_observing": "information",
    "evpi": "sensing", "DEFAULT_SEMANTICS": "sensing", "valuation": "sensing",
    "ChanceNetwork": "network", "ChanceVariable": "chance",
    "SEMANTICS": "sensing", "Assessment": "sensing", "SensingProblem": "sensing", "SensoryAction": "sensing",
    "StateVariable": "sensing", "action_values": "sensing", "assess": "sensing", "assess_all": "sensing",
    "to_influence_diagram": "sensing", "uninformed": "sensing",
    "Solution": "solve", "meu": "solve", "solve": "solve",
    "add_chance": "trees", "add_decision": "trees", "add_terminal": "trees", "decision_tree": "trees",
    "fold_back": "trees", "myopic_tree": "trees", "new_tree": "trees", "optimal_path": "trees",
    "propagate_costs": "trees",
    "TooLarge": "limits",
    "Engine": "engines", "value_all": "engines",
    "Finding": "world_network", "NetworkProblem": "world_network", "Testimony": "world_network",
    "network_valuation": "world_network",
    "pgmpy_valuation": "pgmpy_engine",
}

__all__ = [
    "Assessment", "ChanceNetwork", "ChanceVariable", "DEFAULT_SEMANTICS", "Decision", "Engine", "Finding",
    "InfluenceDiagram", "NetworkProblem", "SEMANTICS", "SensingProblem", "SensoryAction", "Solution",
    "StateVariable", "Testimony", "TooLarge", "UtilityTable", "action_values", "add_chance", "add_decision",
    "add_terminal", "assess", "assess_all", "decision_tree", "diagram_evpi", "diagram_evsi", "evpi", "fold_back",
    "meu", "myopic_tree", "network_valuation", "new_tree", "optimal_path", "pgmpy_valuation", "propagate_costs",
    "solve", "to_influence_diagram", "uninformed", "valuation", "value_all", "value_of_observing",
]


# ``solve`` is both a submodule and its function: bound here, the function wins.
from .solve import Solution, meu, solve  # noqa: E402  (numpy only)


def __getattr__(name: str) -> Any:
    module = _WHERE.get(name)
    if module is None:
        raise AttributeError(f"module 'sensorplan.influence' has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{module}", __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_WHERE))


if TYPE_CHECKING:
    from .diagram import Decision, InfluenceDiagram, UtilityTable
    from .engines import Engine, value_all
    from .pgmpy_engine import pgmpy_valuation
    from .world_network import Finding, NetworkProblem, Testimony, network_valuation
    from .information import diagram_evpi, diagram_evsi, value_of_observing
    from .limits import TooLarge
    from .chance import ChanceVariable
    from .network import ChanceNetwork
    from .sensing import (DEFAULT_SEMANTICS, SEMANTICS, Assessment, evpi, valuation, SensingProblem, SensoryAction, StateVariable, action_values,
                          assess, assess_all, to_influence_diagram, uninformed)
    from .solve import Solution, meu, solve
    from .trees import (add_chance, add_decision, add_terminal, decision_tree, fold_back, myopic_tree, new_tree,
                        optimal_path, propagate_costs)
