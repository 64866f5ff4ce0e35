"""The planner's decisions on a compiled problem, made once for every run that meets the same problem.

A grant round (:func:`~sensorplan.planner.grants.grant_round`) and the actuator
action at the end are pure functions of the compiled problem and of the round's
tokens, modules and rule.  A :class:`~sensorplan.descriptions.compile.TaskCompiler`
that keeps compiled problems gives the same (read-only) object for the same inputs, so runs that
share a compiler (a study's episodes) meet the same problems again and again; a
:class:`DecisionMemo` shared with them decides each once.  Entries hold their
compiled object, so that the identity a key names stays that object's.
"""

from __future__ import annotations

from collections.abc import Collection, Mapping

from sensorplan.descriptions.compile import BoundedCache, Compiled
from sensorplan.influence import engines, values

from .grant_rules import GrantRule
from .grants import Evaluation, grant_round


class DecisionMemo:
    """Grant rounds and actuator actions already decided, by their compiled problem (least recently used
    dropped first).

    Examples
    --------
    >>> from sensorplan.descriptions.compile import State, TaskCompiler
    >>> from sensorplan.descriptions.loader import load_library
    >>> from sensorplan.descriptions.model import Request
    >>> compiler = TaskCompiler(load_library("lottery"), "lottery", keep=8)
    >>> c = compiler.compile(State(), [Request("perfect", {"phone": 1.0})])
    >>> memo = DecisionMemo()
    >>> first = memo.grant_round(c, {"phone": 1}, {"perfect:phone=1": "perfect"}, None, (), GrantRule.MYOPIC, "auto")
    >>> first is memo.grant_round(compiler.compile(State(), [Request("perfect", {"phone": 1.0})]), {"phone": 1},
    ...                           {"perfect:phone=1": "perfect"}, None, (), GrantRule.MYOPIC, "auto")
    True
    >>> [(e.decision.name, e.reason) for e in first]
    [('perfect:phone=1', 'granted')]
    """

    #: Decisions kept (each holds its compiled problem).
    LIMIT = 1024

    def __init__(self, limit: int = LIMIT) -> None:
        self._rounds = BoundedCache(limit)
        self._actions = BoundedCache(limit)

    def grant_round(self, compiled: Compiled, tokens: Mapping[str, int], modules: Mapping[str, str | None],
                    semantics: str | None, running: Collection[str], rule: GrantRule,
                    engine: str) -> tuple[Evaluation, ...]:
        """:func:`~sensorplan.planner.grants.grant_round` of these, decided once."""
        key = (id(compiled), tuple(tokens.items()), tuple(modules.items()), semantics, frozenset(running), rule,
               engine)
        found = self._rounds.get(key)
        if found is None or found[0] is not compiled:
            found = (compiled, tuple(grant_round(compiled, tokens, modules, semantics, rule=rule, running=running,
                                                 engine=engine)))
            self._rounds.put(key, found)
        return found[1]

    def actuator_action(self, compiled: Compiled, engine: str) -> tuple[str, dict[str, float]]:
        """The action taken now (ties to the first) and EU(a) of every action, decided once."""
        key = (id(compiled), engine)
        found = self._actions.get(key)
        if found is None or found[0] is not compiled:
            problem = compiled.problem
            expected = engines.action_values(problem, engine)
            best, _ = values.bayes_decision(expected)
            found = (compiled, (problem.actions[best], dict(zip(problem.actions, map(float, expected)))))
            self._actions.put(key, found)
        action, eu = found[1]
        return action, dict(eu)
