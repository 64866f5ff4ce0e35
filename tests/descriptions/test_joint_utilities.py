"""Utilities over several variables at once, U( a , z_1 , z_2 ): exact on every engine, against enumeration."""

import itertools

import numpy as np
import pytest

from sensorplan.descriptions.compile import State, compile_task
from sensorplan.descriptions.errors import DescriptionError
from sensorplan.descriptions.loader import load
from sensorplan.descriptions.model import Request
from sensorplan.influence import engines

ENTRIES = {("treat", "yes", "yes"): 60, ("treat", "yes", "no"): 90, ("treat", "no", "yes"): -30,
           ("treat", "no", "no"): -10, ("wait", "yes", "yes"): 0, ("wait", "yes", "no"): 0,
           ("wait", "no", "yes"): 0, ("wait", "no", "no"): 5}


def task_text(entries=ENTRIES, extra=""):
    utilities = "\n".join(f'        U( {a} , either = {e} , smoke = {s} ) = "{u}"' for (a, e, s), u in entries.items())
    return f'''%aa treat wait
%%
sensor "machine" {{ 1 "stime" }}
task "clinic" {{
    network "bnlearn:asia"
    modules {{ xray }}
    actuator_actions {{ treat wait }}
    delta = "0.01"
    utilities {{
{utilities}
{extra}    }}
}}
mmodel "xray_film" {{ observes {{ xray }} asks {{ machine = 1 }} }}
'''


def load_text(tmp_path, text):
    path = tmp_path / "clinic.desc"
    path.write_text(text)
    return load([path])


def enumerated(d):
    """EU(a) and the perfect X-ray's EVSI by summing the whole joint of asia, with the utility as written."""
    world = [v for v in compile_task(d, "clinic").problem.variables if not v.name.endswith("_joint")]
    index = {v.name: i for i, v in enumerate(world)}
    eu = {"treat": 0.0, "wait": 0.0}
    by_xray = {s: {"treat": 0.0, "wait": 0.0} for s in range(2)}
    for combo in itertools.product(*(range(v.card) for v in world)):
        p = 1.0
        for v in world:
            p *= v.cpt[(combo[index[v.name]], *(combo[index[q]] for q in v.parents))]
        label = lambda n: world[index[n]].states[combo[index[n]]].split("=")[-1]
        for a in eu:
            u = ENTRIES[(a, label("either"), label("smoke"))]
            eu[a] += p * u
            by_xray[combo[index["xray"]]][a] += p * u
    return eu, sum(max(v.values()) for v in by_xray.values()) - max(eu.values())


@pytest.mark.parametrize("engine", ["fast", "pgmpy"])
def test_a_joint_utility_is_valued_exactly_on_every_engine(tmp_path, engine):
    d = load_text(tmp_path, task_text())
    eu, evsi = enumerated(d)
    request = Request("xray_film", {"machine": 1.0})
    problem = compile_task(d, "clinic", State(), [request], engine).problem
    np.testing.assert_allclose(engines.action_values(problem, engine), [eu["treat"], eu["wait"]], atol=1e-12)
    assert engines.assess(problem, request.label(), engine=engine).evsi == pytest.approx(evsi, abs=1e-12)


def test_an_additive_table_written_jointly_values_as_the_additive_one(tmp_path):
    u_either = {("treat", "yes"): 70, ("treat", "no"): -20, ("wait", "yes"): 0, ("wait", "no"): 1}
    u_smoke = {("treat", "yes"): -5, ("treat", "no"): 3, ("wait", "yes"): 2, ("wait", "no"): 0}
    joint = {(a, e, s): u_either[(a, e)] + u_smoke[(a, s)] for a in ("treat", "wait") for e in ("yes", "no")
             for s in ("yes", "no")}
    additive = "\n".join([*(f'        U( {a} , either = {e} ) = "{u}"' for (a, e), u in u_either.items()),
                          *(f'        U( {a} , smoke = {s} ) = "{u}"' for (a, s), u in u_smoke.items())])
    d_joint = load_text(tmp_path, task_text(joint))
    (tmp_path / "b").mkdir()
    d_additive = load_text(tmp_path / "b", task_text({}, additive + "\n"))
    request = Request("xray_film", {"machine": 1.0})
    for engine in ("fast", "pgmpy"):
        a = compile_task(d_joint, "clinic", State(), [request], engine).problem
        b = compile_task(d_additive, "clinic", State(), [request], engine).problem
        np.testing.assert_allclose(engines.action_values(a, engine), engines.action_values(b, engine), atol=1e-12)
        assert engines.evpi(a, engine=engine) == pytest.approx(engines.evpi(b, engine=engine), abs=1e-12)
        assert engines.assess(a, request.label(), engine=engine).evsi == pytest.approx(
            engines.assess(b, request.label(), engine=engine).evsi, abs=1e-12)


def test_pyagrum_solves_the_exported_diagram_of_a_joint_utility_as_we_do(tmp_path):
    gum = pytest.importorskip("pyagrum")
    from sensorplan.descriptions.compile import model_action
    from sensorplan.influence import solve
    from sensorplan.influence.diagram_io import to_bifxml
    from sensorplan.influence.sensing import to_influence_diagram

    d = load_text(tmp_path, task_text())
    compiled = compile_task(d, "clinic")
    problem = compiled.problem.with_sensing([model_action(d, compiled, "xray_film")])
    diagram = to_influence_diagram(problem, ["xray_film"])
    path = tmp_path / "clinic.bifxml"
    path.write_text(to_bifxml(diagram))
    inference = gum.ShaferShenoyLIMIDInference(gum.loadID(str(path)))
    inference.makeInference()
    eu, evsi = enumerated(d)
    assert inference.MEU()["mean"] == pytest.approx(solve(diagram).meu, abs=1e-9)
    assert solve(diagram).meu == pytest.approx(max(eu.values()) + evsi, abs=1e-9)


def test_a_run_realises_the_joint_utility_of_the_truth(tmp_path):
    from sensorplan.sim.task_episode import run_task

    d = load_text(tmp_path, task_text())
    for seed in range(5):
        run = run_task(d, "clinic", [Request("xray_film", {"machine": 1.0})], seed=seed)
        truth = {v: s.split("=")[-1] for v, s in run.truth.states.items()}
        assert run.utility == ENTRIES[(run.result.actuator_action, truth["either"], truth["smoke"])]


@pytest.mark.parametrize("change, message", [
    (lambda e: {k: v for k, v in e.items() if k != ("wait", "no", "no")},
     "the joint utility over either, smoke is incomplete; it needs 8 entries and has 7; missing "
     "U( wait , either=no , smoke=no )"),
    (lambda e: {**e, ("go", "yes", "yes"): 1}, "'go' is not an actuator action of task 'clinic'"),
])
def test_a_bad_joint_utility_is_refused_at_its_place(tmp_path, change, message):
    with pytest.raises(DescriptionError) as caught:
        load_text(tmp_path, task_text(change(ENTRIES)))
    assert any(message in str(p) for p in caught.value.problems), caught.value


@pytest.mark.parametrize("extra, message", [
    ('        U( wait , smoke = yes , either = no , lung = yes ) = "1"\n', "is incomplete"),
    ('        U( wait , smoke = no , either = yes ) = "1"\n', "name the variables in the order the first entry over them does (either, smoke)"),
    ('        U( wait , either = no , either = yes , smoke = yes ) = "1"\n', "two states of one variable"),
])
def test_joint_entries_must_name_distinct_variables_in_one_order(tmp_path, extra, message):
    with pytest.raises(DescriptionError) as caught:
        load_text(tmp_path, task_text(ENTRIES, extra))
    assert any(message in str(p) for p in caught.value.problems), caught.value
