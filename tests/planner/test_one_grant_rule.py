"""``voi`` and the planner grant by one rule: voi's grants are the planner's first-cycle grants."""

import asyncio

import numpy as np
import pytest

from sensorplan.descriptions.compile import State
from sensorplan.descriptions.loader import load_library
from sensorplan.descriptions.model import Request
from sensorplan.planner.clock import SimulatedClock
from sensorplan.planner.control import TaskControl
from sensorplan.planner.grants import GrantReason
from sensorplan.planner.voi import value_of_information
from sensorplan.sim import model_world
from support.probe import probe_files, write_set
from support.scripted import Scripted as Asking, Still as Fixed


def first_cycle(descriptions, task, modules, world):
    control = TaskControl(descriptions, task, modules, world, SimulatedClock())
    asyncio.run(control.run())
    return control.cycles[0]


def voi_grants(descriptions, task, cycle):
    requests = [e.request for e in cycle.evaluations]
    report = value_of_information(descriptions, task, State(dict(cycle.state)), requests)
    return {e.request.label(): (e.granted, e.reason) for e in report.requests}


def planner_grants(cycle):
    return {e.request.label(): (e.granted, e.reason) for e in cycle.evaluations}


@pytest.mark.parametrize("uncertainty", [0.02, 0.05, 0.12, 0.18, 0.25, 0.40, 0.6])
@pytest.mark.parametrize("beta", [5.0, 90.0])
def test_voi_grants_what_the_planner_grants_first_in_the_door_library(beta, uncertainty):
    d = load_library("door")
    world = model_world.ModelWorld(beta=beta, uncertainty=uncertainty)
    cycle = first_cycle(d, "door_traverser", world.modules(), world)
    assert cycle.evaluations, "the modules asked for nothing"
    assert voi_grants(d, "door_traverser", cycle) == planner_grants(cycle)


ALTERNATIVES = probe_files({"slow": 0.9, "slow_eye": 0.95}, sensors=("arm", "eye"))


def test_voi_grants_one_of_a_modules_sensor_alternatives_as_the_planner_does(tmp_path):
    d = write_set(tmp_path, ALTERNATIVES)
    requests = [Request("slow", {"arm": 10.0}), Request("slow_eye", {"eye": 10.0})]
    report = value_of_information(d, "probe", State(), requests)
    assert [(e.request.model, e.granted, e.reason) for e in report.requests] == [
        ("slow", False, "alternative granted"), ("slow_eye", True, "granted")]
    cycle = first_cycle(d, "probe", [Asking("slow", requests, "yes")], Fixed({}))
    assert voi_grants(d, "probe", cycle) == planner_grants(cycle)


def random_task(rng):
    """Description files of a random task: 1-2 variables, 2-5 modules, some with a second sensor alternative."""
    variables = [[f"v{i}s{j}" for j in range(int(rng.integers(2, 4)))] for i in range(int(rng.integers(1, 3)))]
    sensors = [f"s{k}" for k in range(int(rng.integers(1, 4)))]
    tokens = {s: int(rng.integers(1, 3)) for s in sensors}
    modules, models = [], []
    for m in range(int(rng.integers(2, 6))):
        name = f"mod{m}"
        modules.append(name)
        var = variables[int(rng.integers(len(variables)))]
        for alternative in ([name] if rng.random() < 0.6 else [name, f"{name}_alt"]):
            table = rng.dirichlet(np.ones(2), size=len(var)).T  # (reports, states)
            probs = " ".join(f'P( r{j} | {z} ) = "{float(table[j, i])!r}"' for i, z in enumerate(var) for j in range(2))
            models.append(f'mmodel "{alternative}" {{ reports {{ r0 r1 }} world_states {{ {" ".join(var)} }} '
                          f'probs {{ {probs} }} }}')
    states = [z for var in variables for z in var]
    utilities = " ".join(f'U( {a} , {z} ) = "{float(rng.normal(0, 10))!r}"' for a in ("a0", "a1", "a2") for z in states)
    priors = " ".join(f'P( {z} ) = "{float(p)!r}"' for var in variables for z, p in zip(var, rng.dirichlet(np.ones(len(var)))))
    return {
        "sensors.desc": "%%\n" + "\n".join(f'sensor "{s}" {{ {tokens[s]} "stime * {float(rng.uniform(0.5, 2))!r}" }}'
                                            for s in sensors) + "\n",
        "task.desc": (f"%aa a0 a1 a2\n%ws {' '.join(states)}\n%%\n"
                      f'task "t" {{ modules {{ {" ".join(modules)} }} actuator_actions {{ a0 a1 a2 }} '
                      f'world_states {{ {" ".join(states)} }} delta = "{float(rng.uniform(0.0005, 0.05))!r}" '
                      f"utilities {{ {utilities} }} priors {{ {priors} }} }}\n"),
        "models.desc": "%r r0 r1\n%%\n" + "\n".join(models) + "\n",
    }, sensors


def random_cycle(folder, seed):
    """A random task, its modules asking for random sensor sets, and the planner's first cycle."""
    rng = np.random.default_rng(seed)
    files, sensors = random_task(rng)
    d = write_set(folder, files)
    by_module: dict[str, list[Request]] = {}
    for model in d.models.values():
        chosen = rng.choice(sensors, size=int(rng.integers(1, len(sensors) + 1)), replace=False)
        request = Request(model.name, {str(s): float(rng.uniform(1, 5)) for s in sorted(chosen)})
        by_module.setdefault(model.module(d.tasks["t"].module_set()), []).append(request)
    modules = [Asking(name, requests, "r0") for name, requests in by_module.items()]
    return d, first_cycle(d, "t", modules, Fixed({}))


SEEDS = range(40)


@pytest.mark.parametrize("seed", SEEDS)
def test_voi_grants_what_the_planner_grants_first_on_random_tasks(tmp_path, seed):
    d, cycle = random_cycle(tmp_path, seed)
    assert len(cycle.evaluations) == len(d.models)
    assert voi_grants(d, "t", cycle) == planner_grants(cycle)


def test_the_random_tasks_reach_every_reason_of_the_grant_rule(tmp_path):
    causes = set()
    for seed in SEEDS:
        folder = tmp_path / str(seed)
        folder.mkdir()
        causes |= {e.decision.cause for e in random_cycle(folder, seed)[1].evaluations}
    assert causes == {GrantReason.GRANTED, GrantReason.BELOW_DELTA, GrantReason.SENSORS_TAKEN,
                      GrantReason.ALTERNATIVE_GRANTED}


def test_a_grant_round_values_in_the_semantics_asked_and_the_joint_rule_always_in_joint():
    """The door library declares paper semantics; a round asked for joint values the requests over both
    variables, and the joint rule does whatever the round is asked."""
    from sensorplan.descriptions import Request, State, compile_task, load_library
    from sensorplan.influence import engines
    from sensorplan.planner.grants import GrantRule, grant_round

    d = load_library("door")
    requests = [Request("finder_sonars", {"vehicle": 100.0, "sonars": 100.0}),
                Request("beta_est_linestriper", {"vehicle": 8.0, "sonars": 8.0, "linestriper": 8.0})]
    c = compile_task(d, "door_traverser", State({"uncertainty": 0.18, "heading_uncertainty": 2.0}), requests)
    modules = {label: r.model for label, r in c.requests.items()}
    tokens = {name: s.tokens for name, s in d.sensors.items()}
    paper = engines.valuation(c.problem, "paper").evsi.tolist()
    joint = engines.valuation(c.problem, "joint").evsi.tolist()
    assert paper != pytest.approx(joint)
    assert [e.evsi for e in grant_round(c, tokens, modules)] == pytest.approx(paper)
    assert [e.evsi for e in grant_round(c, tokens, modules, "joint")] == pytest.approx(joint)
    for semantics in ("paper", "joint"):
        rows = grant_round(c, tokens, modules, semantics, rule=GrantRule.JOINT)
        assert [e.evsi for e in rows] == pytest.approx(joint)
    rows = grant_round(c, tokens, modules)
    assert [e.costs for e in rows] == [(100.0, 100.0), (8.0, 8.0, 8.0)]
    assert [e.cost for e in rows] == [100.0, 8.0]  # the door task's cost rule: the dearest sensor (sec. 4.4.5)


def test_a_cost_so_small_that_the_ratio_overflows_is_refused_naming_the_request():
    from sensorplan.descriptions import compile_task
    from sensorplan.descriptions.errors import DescriptionError
    from sensorplan.planner.grants import grant_round

    request = Request("perfect", {"phone": 1e-320})
    c = compile_task(load_library("lottery"), "lottery", State(), [request])
    with pytest.raises(DescriptionError) as refused:
        grant_round(c, {"phone": 1}, {request.label(): "perfect"})
    assert str(refused.value) == (f"request: {request.label()}: the ratio EVSI / cost (eq. 4.4) = 39.2 / "
                                  f"{1e-320:g} is not a finite number; the cost is too small")
