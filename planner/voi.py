"""The value-of-information report of one planning cycle, as ``sensorplan voi`` shows it.

For a task in a state: EU(a) of every actuator action, acting now (eq. 3.4), the
EVPI of all the task's variables, each module model's EVSI, and each request's
cost, ratio (eq. 4.4) and grant decision against Delta with the sensors' tokens.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

from sensorplan.descriptions.errors import DescriptionError, Given, shown
from sensorplan.descriptions.compile import Compiled, State, compile_task, model_action
from sensorplan.descriptions.loader import Descriptions
from sensorplan.descriptions.model import Request
from sensorplan.influence import engines
from sensorplan.influence.engines import AUTO, Engine

from .grants import Evaluation, GrantRule, grant_round


@dataclass(frozen=True)
class ModelValue:
    """A module model's value (eq. 4.2) without its cost: its EVSI, and the EUs it is the difference of.

    ``eu_baseline`` is EU(A_0) over the variables the semantics asks for: in
    ``paper`` semantics the model's own variable only, so it may be far below the
    task's EU(A_0) over all variables.
    """

    model: str
    module: str
    #: The variable the model reports on (comma-separated when it testifies about several).
    variable: str
    evsi: float
    eu_informed: float
    eu_baseline: float


@dataclass(frozen=True)
class Together:
    """Module models observed together (sec. 4.4.1): their joint EVSI beside the sum of their own.

    Both are exact, in ``joint`` semantics.  ``redundancy`` is the sum minus the
    joint value: what granting them together would pay twice for (negative when
    they complement each other).
    """

    models: tuple[str, ...]
    evsi: float
    sum_single: float

    @property
    def redundancy(self) -> float:
        return self.sum_single - self.evsi


@dataclass(frozen=True)
class VoiReport:
    """Everything ``sensorplan voi`` shows for a task in a state (sec. 3.3, 4.2-4.4).

    The beliefs, EU(a) of every actuator action and the action taken now, the EVPI
    of all variables (and of each), each model's EVSI, and each request's cost,
    ratio and grant decision.  :meth:`to_json` is the ``--json`` document.
    """

    task: str
    semantics: str
    cost_rule: str
    delta: float
    priors: dict[str, float]
    variables: dict[str, tuple[str, ...]]
    actions: dict[str, float]
    action_uninformed: str
    eu_uninformed: float
    evpi: float
    evpi_by_variable: dict[str, float]
    models: list[ModelValue]
    requests: list[Evaluation]
    together: list[Together] = field(default_factory=list)
    grant_rule: str = GrantRule.MYOPIC.value
    #: The engine that computed the values (:mod:`sensorplan.influence.engines`), and why it was chosen.
    engine: str = "fast"
    engine_reason: str = ""
    #: Each variable's parents in the task's network (empty: the paper's independent variables).
    parents: dict[str, tuple[str, ...]] = field(default_factory=dict)
    #: The reports taken in before valuing, as ``MODEL: REPORT``, in order.
    findings: list[str] = field(default_factory=list)

    def to_json(self) -> dict:
        """The ``voi --json`` document (README: "The value of information")."""
        return {
            "task": self.task,
            "engine": self.engine,
            "engine_reason": self.engine_reason,
            "reports": self.findings,
            "semantics": self.semantics,
            "cost_rule": self.cost_rule,
            "grant_rule": self.grant_rule,
            "delta": self.delta,
            "eu_uninformed": self.eu_uninformed,
            "action_uninformed": self.action_uninformed,
            "evpi": self.evpi,
            "evpi_by_variable": self.evpi_by_variable,
            "actions": [{"action": a, "eu": v} for a, v in self.actions.items()],
            "variables": [{"variable": v, "states": list(s), "prior": [self.priors[z] for z in s],
                           "parents": list(self.parents.get(v, ()))} for v, s in self.variables.items()],
            "models": [{"model": m.model, "module": m.module, "variable": m.variable, "evsi": m.evsi,
                        "eu_informed": m.eu_informed, "eu_baseline": m.eu_baseline} for m in self.models],
            "requests": [{"model": r.request.model, "sensors": dict(r.request.times), "costs": list(r.costs or ()),
                          "cost": r.cost, "evsi": r.evsi, "ratio": r.ratio, "granted": r.granted,
                          "reason": r.reason, "marginal_ratio": r.marginal_ratio} for r in self.requests],
            "together": [{"models": list(t.models), "evsi": t.evsi, "sum_single": t.sum_single,
                          "redundancy": t.redundancy} for t in self.together],
        }


def value_of_information(
    descriptions: Descriptions,
    task_name: str,
    state: State = State(),
    requests: Sequence[Request] = (),
    semantics: str | None = None,
    together: Sequence[Sequence[str]] = (),
    grant_rule: GrantRule = GrantRule.MYOPIC,
    engine: "str | Engine" = AUTO,
) -> VoiReport:
    """Everything ``voi`` reports, computed through the influence engine.

    The requests are granted by the planner's own rule (:func:`~sensorplan.planner.grants.grant_round`),
    with every sensor's tokens free: what the planner would grant in its first cycle.
    Each set in ``together`` names module models valued as observed together
    (:class:`Together`).  ``engine`` computes every value (``auto``: the fastest
    exact engine for the problem, :func:`~sensorplan.influence.engines.choose`);
    ``semantics`` is the task's unless given, and the joint grant rule values in
    ``joint``.  The EVPIs, whole and by variable, are in the same semantics as the
    EVSIs, so that no report is worth more than knowing its variables.

    Examples
    --------
    >>> from sensorplan.descriptions import load_library
    >>> requests = [Request("perfect", {"phone": 1.0}), Request("loose", {"phone": 1.0})]
    >>> r = value_of_information(load_library("lottery"), "lottery", requests=requests)
    >>> r.action_uninformed, r.eu_uninformed, round(r.evpi, 6)
    ('L1', 50.0, 39.2)
    >>> [(e.request.model, round(e.ratio, 4), e.reason) for e in r.requests]
    [('perfect', 39.2, 'granted'), ('loose', 27.16, 'phone taken')]
    """
    compiled: Compiled = compile_task(descriptions, task_name, state, requests, engine, semantics)
    problem = compiled.problem
    semantics = "joint" if grant_rule is GrantRule.JOINT else problem.semantics
    choice = engines.choose(engine, problem)
    used = choice.engine
    task = descriptions.task(task_name)
    action, eu0 = engines.uninformed(problem, used)
    mine = descriptions.models_for(task)
    with_models = problem.with_sensing([model_action(descriptions, compiled, m.name, state) for m in mine])
    valued = engines.valuation(with_models, semantics, used)
    models = [ModelValue(m.name, m.module(task.module_set()) or "",
                         ", ".join(v.name for v in compiled.grouping.testifies[m.name]),
                         float(valued.evsi[i]), float(valued.eu_informed[i]), float(valued.eu_baseline[i]))
              for i, m in enumerate(mine)]
    sets = []
    for names in together:
        unknown = [n for n in names if n not in {m.name for m in mine}]
        if unknown:
            raise DescriptionError.at(Given.TASK, f"task '{task_name}' has no model {shown(unknown[0])}")
        sets.append(Together(tuple(names), engines.together_evsi(with_models, names, used),
                             sum(engines.together_evsi(with_models, [n], used) for n in names)))
    request_values = grant_round(
        compiled, {name: s.tokens for name, s in descriptions.sensors.items()},
        {label: descriptions.models[r.model].module(task.module_set()) for label, r in compiled.requests.items()},
        semantics, rule=grant_rule, engine=used)
    states = {v.name: v.states for v in problem.variables}
    return VoiReport(
        task=task_name,
        semantics=semantics,
        cost_rule=problem.cost_rule.value,
        delta=problem.delta,
        priors=dict(compiled.priors),
        variables=states,
        actions=dict(zip(problem.actions, map(float, engines.action_values(problem, used)))),
        action_uninformed=action,
        eu_uninformed=eu0,
        evpi=engines.evpi(problem, semantics=semantics, engine=used),
        evpi_by_variable={v: engines.evpi(problem, [v], semantics, used) for v in states},
        models=models,
        requests=request_values,
        together=sets,
        grant_rule=grant_rule.value,
        engine=used.name,
        engine_reason=choice.reason,
        parents={v: ps for v, ps in compiled.grouping.parents.items() if ps},
        findings=[f.name for f in state.findings],
    )
