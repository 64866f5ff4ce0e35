"""Engines: what answers the questions of decision analysis, and the one place that picks one.

Every consumer (the grant rule, ``voi``, ``tree``, ``lookahead``, ``sensitivity``,
the planner's belief updates, ``sweep``, the studies) asks its questions through
the functions here, naming the engine it was given.  An engine is an object with
the methods of :class:`Engine`; it is registered under a name with
:func:`register` (one file and one call, as ``tests/support/oracle_engine.py``
shows), and :func:`choose` is the one dispatch point.

Two engines come registered, each imported only when it answers:

``fast``
    numpy (:mod:`sensorplan.influence.fast_engine`): one marginal per variable for
    the paper's structure, the dense joint belief for a network.
``pgmpy``
    pgmpy's ``VariableElimination`` on a ``DiscreteBayesianNetwork``
    (:mod:`sensorplan.influence.pgmpy_engine`).

``auto`` is not an engine but a rule: the fastest exact engine for the problem's
size (:data:`AUTO_DENSE_LIMIT`), or beyond it the fastest for each question
(``fast+pgmpy``), and it says which it chose and why.

Examples
--------
>>> from sensorplan.influence import examples
>>> p = examples.godfather_problem()
>>> c = choose("auto", p)
>>> c.engine.name, c.reason
('fast', "the paper's structure: one marginal per variable")
>>> valuation(p, engine="pgmpy").evsi.round(6).tolist()
[39.2, 27.16]
>>> round(evpi(p), 6), uninformed(p)
(39.2, ('state', 50.0))
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import replace

import numpy as np

from . import values
from .sensing import Assessment, Semantics, SensingProblem, SensoryAction, Valuation, check_semantics

from .registry import AUTO, AUTO_DENSE_LIMIT, Batches, Choice, Engine, engine, names, register, unregister

__all__ = ["AUTO", "AUTO_DENSE_LIMIT", "Batches", "Choice", "Engine", "action_values", "assess", "assess_all",
           "beliefs", "choose", "engine", "evidence_probability", "evpi", "finding_probabilities", "names", "posterior", "register", "report_probabilities",
           "report_scores", "together_evsi", "uninformed", "unregister", "valuation", "valuation_by_scores"]


def choose(name: "str | Engine", problem: SensingProblem) -> Choice:
    """The engine that answers for ``problem``: the one named, or ``auto``'s choice, with the reason.

    ``auto`` takes ``fast`` for the paper's structure and for a network whose dense
    belief has at most :data:`AUTO_DENSE_LIMIT` entries; beyond, each question goes
    to the fast engine's junction tree where it answers, and to ``pgmpy`` elsewhere
    (:class:`~sensorplan.influence.network_scale.NetworkScale`).
    """
    if not isinstance(name, str):
        return Choice(name, "given")
    if name != AUTO:
        return Choice(engine(name), "asked for")
    if problem.independent:
        return Choice(engine("fast"), "the paper's structure: one marginal per variable")
    entries = problem.joint_entries
    if entries <= AUTO_DENSE_LIMIT:
        return Choice(engine("fast"), f"a network whose dense belief has {entries} entries "
                                      f"(at most {AUTO_DENSE_LIMIT})")
    from .network_scale import NetworkScale

    return Choice(NetworkScale(), f"a network whose dense belief would have {entries} entries "
                                  f"(over {AUTO_DENSE_LIMIT}): the fast engine's junction tree for the "
                                  "beliefs and the value of observing a hypothesis, pgmpy for the rest")


def _semantics(problem: SensingProblem, semantics: str | None) -> str:
    chosen = problem.semantics if semantics is None else semantics
    check_semantics(chosen)
    return chosen


# -- the questions, each through the one dispatch point -----------------------------------
def beliefs(problem: SensingProblem, engine: "str | Engine" = AUTO) -> dict[str, np.ndarray]:
    """P(z_v | e) of every variable, by ``engine``."""
    return choose(engine, problem).engine.beliefs(problem)


def finding_probabilities(problem: SensingProblem, engine: "str | Engine" = AUTO) -> np.ndarray:
    """P(f_k | f_1, ..., f_k-1) of each finding in turn, by ``engine``: the chain rule of P(e).

    Each is the finding's likelihood summed against the posterior of its variables
    given the findings before it, so that any engine that gives posteriors gives
    P(e), and the first finding that makes the evidence impossible is the first 0.

    Examples
    --------
    Mr Loose says "good" (table 2.1: 0.9 if good, 0.2 if bad), and the mood is 0.7 good:

    >>> from sensorplan.influence import examples
    >>> from sensorplan.influence.sensing import Finding
    >>> p = examples.godfather_problem().with_findings(Finding("loose", ("mood",), np.array([0.9, 0.2])))
    >>> finding_probabilities(p).round(6).tolist()
    [0.69]
    """
    out = np.ones(len(problem.findings))
    for k, finding in enumerate(problem.findings):
        before = replace(problem, findings=problem.findings[:k], sensing=())
        joint = posterior(before, finding.variables, engine)
        out[k] = float(np.sum(joint * finding.likelihood))
        if out[k] <= 0.0:
            out[k:] = 0.0
            break
    return out


def evidence_probability(problem: SensingProblem, engine: "str | Engine" = AUTO) -> float:
    """P(e): the probability of all the problem's findings together, by ``engine`` (1 with none)."""
    return float(np.prod(finding_probabilities(problem, engine)))


def posterior(problem: SensingProblem, variables: Sequence[str], engine: "str | Engine" = AUTO) -> np.ndarray:
    """P(Z_S | e) over ``variables``, axes in the order given, by ``engine``."""
    return choose(engine, problem).engine.posterior(problem, list(variables))


def action_values(problem: SensingProblem, engine: "str | Engine" = AUTO) -> np.ndarray:
    """EU(a) of every actuator action under the beliefs (eq. 2.3), by ``engine``."""
    return choose(engine, problem).engine.action_values(problem)


def uninformed(problem: SensingProblem, engine: "str | Engine" = AUTO) -> tuple[str, float]:
    """The action taken now and its value EU(A_0) (eq. 3.4), over all variables; ties to the first action."""
    best, value = values.bayes_decision(action_values(problem, engine))
    return problem.actions[best], value


def report_probabilities(problem: SensingProblem, action: str, engine: "str | Engine" = AUTO) -> np.ndarray:
    """P(x | e) of every report of ``action``, by ``engine``."""
    return choose(engine, problem).engine.report_probabilities(problem, action)


def report_scores(problem: SensingProblem, action: str, semantics: str | None = None,
                  engine: "str | Engine" = AUTO) -> np.ndarray:
    """sum_Z P(x_j, Z | e) U(a_k, Z), shape (n, p), over the variables ``semantics`` aims at."""
    return choose(engine, problem).engine.report_scores(problem, action, _semantics(problem, semantics))


def valuation(problem: SensingProblem, semantics: str | None = None, engine: "str | Engine" = AUTO,
              batches: Batches | None = None) -> Valuation:
    """EVSI of every sensory action (eq. 4.2) in ``semantics`` (default: the problem's), by ``engine``.

    Examples
    --------
    >>> from sensorplan.influence import examples
    >>> v = valuation(examples.godfather_problem(cost_perfect=2.0))
    >>> v.names, v.evsi.round(6).tolist(), v.ratio.round(6).tolist()
    (('perfect', 'loose'), [39.2, 27.16], [19.6, 27.16])
    """
    return choose(engine, problem).engine.valuation(problem, _semantics(problem, semantics), batches)


def assess(problem: SensingProblem, action: str, semantics: str | None = None,
           engine: "str | Engine" = AUTO) -> Assessment:
    """The value of one sensory action (eq. 3.3, 4.2, 4.4), its cost by the problem's cost rule.

    Examples
    --------
    Mr Loose on the Godfather's mood (sec. 2.6, table 2.1), at a cost of 1:

    >>> from sensorplan.influence import examples
    >>> a = assess(examples.godfather_problem(), "loose")
    >>> round(a.evsi, 6), round(a.eu_informed, 6), round(a.ratio, 6)
    (27.16, 77.16, 27.16)
    """
    one = problem.with_sensing([problem.sensory_action(action)])
    return valuation(one, semantics, engine).assessments()[0]


def assess_all(problem: SensingProblem, semantics: str | None = None,
               engine: "str | Engine" = AUTO) -> list[Assessment]:
    """Every sensory action of ``problem`` as an :class:`Assessment`."""
    return valuation(problem, semantics, engine).assessments()


def together_evsi(problem: SensingProblem, actions: "Sequence[str | SensoryAction]",
                  engine: "str | Engine" = AUTO) -> float:
    """The EVSI of several sensory actions observed together, exact, in ``joint`` semantics (sec. 4.4.1).

    The reports are conditionally independent given the world state, as the paper
    assumes (sec. 3.3); the action taken after all of them serves every variable.

    Examples
    --------
    Mr Perfect tells all; Mr Loose adds nothing to him (sec. 2.6):

    >>> from sensorplan.influence import examples
    >>> p = examples.godfather_problem()
    >>> round(together_evsi(p, ["perfect", "loose"]), 6), round(together_evsi(p, ["loose"]), 6)
    (39.2, 27.16)
    """
    named = [a if isinstance(a, str) else a.name for a in actions]
    if len(set(named)) != len(named):
        raise ValueError(f"a sensory action is listed twice in {named}")
    for n in named:
        problem.sensory_action(n)
    if not named:
        return 0.0
    return choose(engine, problem).engine.together_evsi(problem, named)


def evpi(problem: SensingProblem, variables: Sequence[str] | None = None, semantics: str | None = None,
         engine: "str | Engine" = AUTO) -> float:
    """The expected value of perfect information on ``variables`` (default: all), given the findings.

    ``joint``: the value of knowing them before acting, every utility summed: the
    bound that the joint EVSI of any report about them stays under.
    ``paper``: the value of knowing them in the sub-problem of their own utilities
    (the others count for nothing), the bound that the ``paper`` EVSI of a report
    about them stays under.  With no ``variables``, ``paper`` gives the sum of each
    variable's own value: the bound of every report about one variable.

    Examples
    --------
    Knowing the Godfather's mood is worth 39.2 (sec. 2.6):

    >>> from sensorplan.influence import examples
    >>> round(evpi(examples.godfather_problem()), 6)
    39.2
    """
    names = [v.name for v in problem.variables] if variables is None else list(variables)
    for n in names:
        problem.variable(n)
    chosen = choose(engine, problem).engine
    if _semantics(problem, semantics) == "joint":
        return chosen.evpi(problem, names)
    if variables is None:
        return float(sum(chosen.evpi(_own(problem, [n]), [n]) for n in names))
    return chosen.evpi(_own(problem, names), names)


def _own(problem: SensingProblem, names: Sequence[str]) -> SensingProblem:
    """``problem`` with the utilities of ``names`` only: the sub-problem of the ``paper`` semantics (fig. 4.4)."""
    return replace(problem, utilities={v: (u if v in names else np.zeros_like(u)) for v, u in problem.utilities.items()})


def valuation_by_scores(problem: SensingProblem, semantics: str, marginals: Mapping[str, np.ndarray],
                        scores: Callable[[int], np.ndarray]) -> Valuation:
    """A :class:`Valuation` from P(z_v | e) and each sensory action's report scores, one action at a time.

    ``scores(i)`` is :meth:`Engine.report_scores` of sensory action i.  EVSI_i =
    sum_x max_a scores_i(x, a) - EU(A_0) over the aim (eq. 4.2); an EVSI within
    round-off of the utilities' scale is 0.  For engines with no faster way.
    """
    m = len(problem.sensing)
    evsi, informed, baseline = np.zeros(m), np.zeros(m), np.zeros(m)
    cost = problem.action_costs()
    for i, s in enumerate(problem.sensing):
        aim = problem.aim(s, semantics)
        base = float(np.max(sum((problem.utilities[v] @ marginals[v] for v in aim),
                                start=np.zeros(len(problem.actions)))))
        gain = float(scores(i).max(axis=1).sum()) - base
        evsi[i] = 0.0 if values.is_round_off(gain, problem.utility_scale(aim)) else gain
        baseline[i] = base
        informed[i] = base + evsi[i]
    return Valuation(tuple(s.name for s in problem.sensing), evsi, informed, baseline, cost, semantics)
