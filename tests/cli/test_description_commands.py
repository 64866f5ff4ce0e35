"""check, voi, tree and export on the shipped libraries, read back by other tools."""

import json
from pathlib import Path

import networkx as nx
import numpy as np
import pytest

from sensorplan.cli.main import main
from sensorplan.descriptions.loader import library_files
from sensorplan.descriptions.compile import State, compile_task, model_action
from sensorplan.descriptions.loader import load_library
from sensorplan.influence import SensingProblem, meu, to_influence_diagram

LOTTERY = [str(p) for p in library_files("lottery")]
DOOR_STATE = ["--task", "door_traverser", "--state", "uncertainty=0.1", "--state", "heading_uncertainty=2"]


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_voi_on_the_lottery_gives_chapter_2s_figures(capsys):
    code, out, _ = run(capsys, "voi", *LOTTERY, "--task", "lottery",
                       "--request", "perfect:phone=1", "--request", "loose:phone=1", "--json")
    assert code == 0
    doc = json.loads(out)
    assert doc["eu_uninformed"] == pytest.approx(50.0) and doc["action_uninformed"] == "L1"
    assert doc["evpi"] == pytest.approx(39.2)
    models = {m["model"]: m for m in doc["models"]}
    assert models["perfect"]["evsi"] == pytest.approx(39.2)
    assert models["loose"]["evsi"] == pytest.approx(27.16, abs=1e-12)
    assert models["loose"]["eu_informed"] == pytest.approx(77.16)
    requests = {r["model"]: r for r in doc["requests"]}
    for name in ("perfect", "loose"):
        r = requests[name]
        assert r["sensors"] == {"phone": 1.0} and r["ratio"] == pytest.approx(models[name]["evsi"] / r["cost"])
    assert requests["perfect"]["granted"] and not requests["loose"]["granted"]  # one phone line
    assert {a["action"]: a["eu"] for a in doc["actions"]} == pytest.approx({"L1": 50.0, "L2": 47.2})
    for key in ("task", "semantics", "delta"):
        assert key in doc


def test_voi_ratios_use_the_cost_function_of_each_sensor(capsys):
    _, out, _ = run(capsys, "voi", *LOTTERY, "--task", "lottery", "--request", "loose:phone=4", "--json")
    (r,) = json.loads(out)["requests"]
    assert r["cost"] == 4.0 and r["ratio"] == pytest.approx(27.16 / 4)


def test_voi_table_lists_every_action_and_request(capsys):
    code, out, _ = run(capsys, "voi", *DOOR_STATE, "--request", "pinger_sonars:sonars=0.5",
                       "--request", "beta_est_linestriper:vehicle=8+sonars=8+linestriper=8")
    assert code == 0
    assert "<- acting now, EU(A_0) (eq. 3.4)" in out
    assert any(line.startswith("pinger_sonars:sonars=0.5") and line.endswith("yes") for line in out.splitlines())
    assert any(line.startswith("beta_est_linestriper") and "no (sonars taken)" in line for line in out.splitlines())


def test_voi_joint_semantics_equals_the_exact_diagram(capsys):
    _, out, _ = run(capsys, "voi", *DOOR_STATE, "--semantics", "joint", "--json")
    doc = json.loads(out)
    d = load_library("door")
    c = compile_task(d, "door_traverser", State({"uncertainty": 0.1, "heading_uncertainty": 2.0}))
    reports = tuple(model_action(d, c, m["model"], State({"uncertainty": 0.1, "heading_uncertainty": 2.0})) for m in doc["models"])
    p = SensingProblem(c.problem.variables, c.problem.actions, c.problem.utilities, reports, c.problem.delta)
    base = meu(to_influence_diagram(p))
    assert doc["eu_uninformed"] == pytest.approx(base)
    for m in doc["models"]:
        assert m["evsi"] == pytest.approx(meu(to_influence_diagram(p, [m["model"]])) - base, abs=1e-9)


@pytest.mark.parametrize("argv, message", [
    (["voi", "--task", "door_traverser"], "needs the state variable uncertainty"),
    (["voi", *DOOR_STATE, "--request", "pinger_sonars"], "expected MODEL:SENSOR=SECONDS"),
    (["voi", *DOOR_STATE, "--request", "pinger_sonars:sonars=fast"], "'fast' is not a number"),
    (["voi", *DOOR_STATE, "--state", "uncertainty"], "expected KEY=VALUE"),
    (["voi", "--task", "nope"], "no task named 'nope'"),
    (["voi", *DOOR_STATE, "--semantics", "exact"], "invalid choice"),
    (["tree", *DOOR_STATE, "--format", "png"], "give a file with -o FILE.png"),
    (["export", *DOOR_STATE], "required: --format"),
])
def test_bad_command_lines_exit_2_with_a_message(capsys, argv, message):
    code, out, err = run(capsys, *argv)
    assert code == 2 and out == ""
    assert message in err and "Traceback" not in err


def test_check_reports_what_the_library_describes(capsys):
    door = [str(p) for p in library_files("door")]
    code, out, _ = run(capsys, "check", *door)
    assert code == 0
    assert "task door_traverser: variables pos = {pos_cor, pos_wrong}; door = {door_open, door_closed}" in out
    code, out, _ = run(capsys, "check", *door, "--json")
    doc = json.loads(out)
    assert doc["ok"] and {m["name"] for m in doc["models"]} == {"finder_sonars", "beta_est_linestriper",
                                                               "pinger_sonars"}


def test_tree_text_shows_probability_times_utility_at_leaves(capsys):
    code, out, _ = run(capsys, "tree", *LOTTERY, "--task", "lottery", "--request", "loose:phone=1")
    assert code == 0
    assert out.splitlines()[0] == "[] sensory action  EU=77.16  ratio=27.16 (delta=1)"
    assert "-mood_good  p=0.7  -> U=106  p*U=74.2" in out


@pytest.mark.parametrize("fmt", ["json", "graphml", "dot", "png", "svg"])
def test_tree_files_are_read_by_other_tools(capsys, tmp_path, fmt):
    path = tmp_path / f"tree.{fmt}"
    code, _, _ = run(capsys, "tree", *DOOR_STATE, "--request", "pinger_sonars:sonars=1", "--format", fmt,
                     "-o", str(path))
    assert code == 0
    if fmt == "json":
        tree = nx.node_link_graph(json.loads(path.read_text()), edges="edges")
    elif fmt == "graphml":
        tree = nx.read_graphml(path, node_type=int)
    elif fmt == "dot":
        pytest.importorskip("pydot")
        tree = nx.DiGraph(nx.nx_pydot.read_dot(path))
    else:
        assert path.stat().st_size > 1000
        return
    assert tree.number_of_nodes() > 10
    kinds = {str(d.get("kind", "")).strip('"') for _, d in tree.nodes(data=True)}
    assert {"decision", "chance", "terminal"} <= kinds


def _our_meu(observed):
    d = load_library("door")
    c = compile_task(d, "door_traverser", State({"uncertainty": 0.1, "heading_uncertainty": 2.0}))
    reports = tuple(model_action(d, c, m.name, State({"uncertainty": 0.1, "heading_uncertainty": 2.0}))
                    for m in d.models_for(d.task("door_traverser")))
    p = SensingProblem(c.problem.variables, c.problem.actions, c.problem.utilities, reports, c.problem.delta)
    return meu(to_influence_diagram(p, observed))


@pytest.mark.parametrize("observe", [[], ["beta_est_linestriper"], ["finder_sonars", "pinger_sonars"]])
def test_exported_bifxml_loads_in_pyagrum_with_our_meu(capsys, tmp_path, observe):
    gum = pytest.importorskip("pyagrum")
    path = tmp_path / "door.bifxml"
    requests = [arg for m in observe for arg in ("--request", f"{m}:sonars=1")]
    code, _, _ = run(capsys, "export", *DOOR_STATE, *requests, "--format", "id-bifxml", "-o", str(path))
    assert code == 0
    diagram = gum.loadID(str(path))
    inference = gum.ShaferShenoyLIMIDInference(diagram)
    inference.makeInference()
    assert inference.MEU()["mean"] == pytest.approx(_our_meu(observe), abs=1e-9)


@pytest.mark.parametrize("fmt", ["xmlbif", "bif", "xdsl", "net"])
def test_exported_networks_are_read_by_pgmpy(capsys, tmp_path, fmt):
    from pgmpy.readwrite import BIFReader, NETReader, XDSLReader, XMLBIFReader

    path = tmp_path / f"door.{fmt}"
    code, _, _ = run(capsys, "export", *DOOR_STATE, "--format", fmt, "-o", str(path))
    assert code == 0
    reader = {"xmlbif": XMLBIFReader, "bif": BIFReader, "xdsl": XDSLReader, "net": NETReader}[fmt]
    model = reader(path=str(path)).get_model()
    assert set(model.nodes()) == {"pos", "door", "finder_sonars", "beta_est_linestriper", "pinger_sonars"}
    pos = model.get_cpds("pos")
    assert np.allclose(pos.values, [0.65, 0.35])  # the piecewise prior at 10 cm
    pinger = model.get_cpds("pinger_sonars")
    assert np.allclose(pinger.values, [[0.0, 0.4], [1.0, 0.6]])


def test_exported_hugin_net_carries_decisions_utilities_and_information_arcs(capsys, tmp_path):
    path = tmp_path / "door.net"
    run(capsys, "export", *DOOR_STATE, "--request", "pinger_sonars:sonars=1", "--format", "id-net", "-o", str(path))
    text = path.read_text()
    assert "decision actuator_action\n{" in text and 'states = ("go" "abort");' in text
    assert "utility U_pos\n{" in text and "utility U_door\n{" in text
    assert "potential (actuator_action | pinger_sonars)\n{\n}" in text
    assert "potential (U_door | actuator_action door)\n{\n    data = ((15.0 -30.0)\n" in text
    # The chance part alone is Hugin NET as pgmpy reads it.
    from pgmpy.readwrite import NETReader

    chance = "\n\n".join(block for block in text.split("\n\n")
                         if not block.startswith(("decision", "utility", "potential (actuator", "potential (U_")))
    model = NETReader(string=chance).get_model()
    assert np.allclose(model.get_cpds("pinger_sonars").values, [[0.0, 0.4], [1.0, 0.6]])


def test_export_writes_to_stdout_without_o(capsys):
    code, out, _ = run(capsys, "export", *DOOR_STATE, "--format", "id-bifxml")
    assert code == 0 and out.startswith('<?xml version="1.0" encoding="UTF-8"?>')
    assert Path(LOTTERY[0]).exists()


def test_a_sensor_with_a_constant_price_costs_it_however_long_it_is_held(tmp_path, capsys):
    # The README's example of costs that are money.
    courier = tmp_path / "courier.desc"
    courier.write_text('# A courier charges $5 a trip.\n%%\nsensor "courier" { 1 "5" }\n')
    code, out, _ = run(capsys, "voi", *LOTTERY, str(courier), "--task", "lottery", "--request", "loose:courier=30",
                       "--request", "perfect:phone=45", "--json")
    assert code == 0
    requests = {r["model"]: r for r in json.loads(out)["requests"]}
    assert requests["loose"]["cost"] == 5.0 and requests["loose"]["ratio"] == pytest.approx(27.16 / 5)
    assert requests["loose"]["granted"]
    assert requests["perfect"]["cost"] == 45.0 and requests["perfect"]["ratio"] == pytest.approx(39.2 / 45)
    assert not requests["perfect"]["granted"] and requests["perfect"]["reason"] == "below delta"


def test_voi_values_models_together_beside_the_sum_of_their_own(capsys):
    code, out, _ = run(capsys, "voi", *LOTTERY, "--task", "lottery", "--together", "perfect,loose", "--json")
    assert code == 0
    (together,) = json.loads(out)["together"]
    assert together["models"] == ["perfect", "loose"]
    assert together["evsi"] == pytest.approx(39.2)            # Mr Perfect already tells all
    assert together["sum_single"] == pytest.approx(39.2 + 27.16)
    assert together["redundancy"] == pytest.approx(27.16)
    code, text, _ = run(capsys, "voi", *LOTTERY, "--task", "lottery", "--together", "perfect,loose")
    assert "perfect, loose" in text and "redundancy" in text


@pytest.mark.parametrize("value, message", [
    ("perfect", "give two or more module models"),
    ("perfect,lose", "no module model 'lose' in the task; did you mean loose?"),
    ("perfect,perfect", "a model is named twice"),
    ("perfect,", "give two or more module models"),
])
def test_voi_together_refuses_bad_sets_naming_the_flag(capsys, value, message):
    code, out, err = run(capsys, "voi", *LOTTERY, "--task", "lottery", "--together", value)
    assert code == 2 and out == "" and err.startswith("sensorplan voi: --together") and message in err
