"""Decision analysis for sensor planning (chapters 2-4 of the specification).

Influence diagrams whose chance part is a pgmpy Bayesian network; the paper's value
functions (EU, Bayes decision rule, EVSI, EVPI, the investment ratios); the myopic
sensor-planning problem in two evaluation semantics; decision trees as networkx
graphs with folding back, export and drawing.  Knows nothing of files, robots or
time.
"""

from .diagram import Decision, InfluenceDiagram, UtilityTable
from .information import evpi, evsi, value_of_observing
from .network import ChanceNetwork, ChanceVariable
from .sensing import (
    SEMANTICS,
    Assessment,
    SensingProblem,
    SensoryAction,
    StateVariable,
    action_values,
    assess,
    assess_all,
    to_influence_diagram,
    uninformed,
)
from .solve import Solution, meu, solve
from .trees import (
    add_chance,
    add_decision,
    add_terminal,
    decision_tree,
    fold_back,
    myopic_tree,
    new_tree,
    optimal_path,
    propagate_costs,
)

__all__ = [
    "Assessment", "ChanceNetwork", "ChanceVariable", "Decision", "InfluenceDiagram",
    "SEMANTICS", "SensingProblem", "SensoryAction", "Solution", "StateVariable",
    "UtilityTable", "action_values", "add_chance", "add_decision", "add_terminal",
    "assess", "assess_all", "decision_tree", "evpi", "evsi", "fold_back", "meu",
    "myopic_tree", "new_tree", "optimal_path", "propagate_costs", "solve",
    "to_influence_diagram", "uninformed", "value_of_observing",
]
