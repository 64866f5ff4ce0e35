"""``task "b" extends "a" { ... }``: task a with the blocks b writes, each replacing a's whole."""

import json
import subprocess
import sys
import time

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from sensorplan.cli.main import main
from sensorplan.descriptions import DescriptionError, Request, State, compile_task
from sensorplan.descriptions.loader import load, load_library
from sensorplan.influence.values import CostRule
from support.probe import probe_files, write_set

FIELDS = ("actuator_actions", "world_states", "delta", "utilities", "joint_utilities", "priors",
          "conditional_priors", "variables", "cost_rule", "semantics", "network")


def with_variant(tmp_path, variant: str, name: str = "a_variant.desc", **probe):
    """The probe task's files with ``variant`` beside them, in a file that loads before the task's."""
    files = probe_files({"slow": 0.9, "quick": 0.6}, **probe)
    files[name] = "%%\n" + variant
    return write_set(tmp_path, files)


def test_the_bag_task_is_the_door_task_with_six_modules():
    d = load_library("door_bag")
    door, bag = d.tasks["door_traverser"], d.tasks["door_bag"]
    assert bag.module_names() == ("finder", "beta_est", "pinger", "camera", "lidar", "touch")
    assert all(getattr(bag, f) == getattr(door, f) for f in FIELDS)
    state = State({"uncertainty": 0.18, "heading_uncertainty": 2.0})
    a, b = compile_task(d, "door_traverser", state), compile_task(d, "door_bag", state)
    assert b.problem.delta == a.problem.delta == 0.05 and b.priors == a.priors and b.problem.cost_rule is CostRule.MAX


def test_a_block_the_variant_writes_replaces_the_bases_whole_and_the_rest_is_the_bases(tmp_path):
    d = with_variant(tmp_path, 'task "cautious" extends "probe" {\n'
                               '    modules { slow }\n'
                               '    utilities { U( act , on ) = "5" U( act , off ) = "-40" U( skip , on ) = "0" U( skip , off ) = "0" }\n'
                               '    cost_rule = "max"\n'
                               '}\n')
    probe, cautious = d.tasks["probe"], d.tasks["cautious"]
    assert cautious.module_names() == ("slow",) and probe.module_names() == ("slow", "quick")
    assert {k: e.source for k, e in cautious.utilities.items()} == {("act", "on"): "5", ("act", "off"): "-40",
                                                                    ("skip", "on"): "0", ("skip", "off"): "0"}
    assert cautious.priors == probe.priors and cautious.delta == probe.delta
    assert cautious.cost_rule is CostRule.MAX and probe.cost_rule is CostRule.SUM
    assert cautious.blocks == {"modules", "utilities", "cost_rule"} and cautious.extends.text == "probe"
    assert str(cautious.where).startswith(str(tmp_path / "a_variant.desc"))
    c = compile_task(d, "cautious", State(), [Request("slow", {"arm": 1.0})])
    assert c.priors == {"on": 0.5, "off": 0.5} and c.problem.cost_rule is CostRule.MAX


def test_a_chain_of_variants_takes_each_block_from_the_nearest_task_that_writes_it(tmp_path):
    d = with_variant(tmp_path, 'task "c" extends "b" { delta = "0.3" }\n'
                               'task "b" extends "probe" { delta = "0.2" semantics = "paper" }\n')
    assert d.tasks["c"].delta.source == "0.3" and d.tasks["b"].delta.source == "0.2"
    assert d.tasks["c"].semantics == d.tasks["b"].semantics == "paper"
    assert d.tasks["c"].utilities == d.tasks["probe"].utilities


def test_a_long_chain_to_an_unknown_base_is_one_problem_found_in_linear_time(tmp_path):
    chain = "".join(f'task "v{k}" extends "{"nothing" if k == 0 else f"v{k - 1}"}" {{ }}\n' for k in range(3000))
    started = time.perf_counter()
    with pytest.raises(DescriptionError) as info:
        with_variant(tmp_path, chain)
    assert time.perf_counter() - started < 60
    assert [p.message for p in info.value.problems] == [
        "task 'v0' extends 'nothing', which is not a task of these files"]


def test_a_long_chain_loads_without_recursion(tmp_path):
    chain = "".join(f'task "v{k}" extends "{"probe" if k == 0 else f"v{k - 1}"}" {{ }}\n' for k in range(3000))
    started = time.perf_counter()
    d = with_variant(tmp_path, chain)
    assert time.perf_counter() - started < 60
    assert d.tasks["v2999"].utilities == d.tasks["probe"].utilities


@pytest.mark.parametrize("written, hint", [("prob", "; did you mean 'probe'?"), ("door", ""), ("", "")])
def test_an_unknown_base_is_refused_at_its_name_with_the_nearest_task(tmp_path, written, hint):
    with pytest.raises(DescriptionError) as info:
        with_variant(tmp_path, f'task "v" extends "{written}" {{ modules {{ slow }} }}\n')
    assert str(info.value) == (f"{tmp_path / 'a_variant.desc'}:2:18: task 'v' extends '{written}', which is not a "
                               f"task of these files{hint}")


@pytest.mark.parametrize("variant, loop", [
    ('task "v" extends "v" { }\n', "v -> v"),
    ('task "v" extends "w" { }\ntask "w" extends "v" { }\n', "v -> w -> v"),
    ('task "u" extends "v" { }\ntask "v" extends "w" { }\ntask "w" extends "v" { }\n', "v -> w -> v"),
])
def test_a_chain_that_comes_back_to_itself_is_refused_naming_the_loop(tmp_path, variant, loop):
    with pytest.raises(DescriptionError) as info:
        with_variant(tmp_path, variant)
    assert [p.message.split(": ", 1)[1] for p in info.value.problems] == [loop]  # said once, where it closes


def test_a_variant_still_refuses_a_block_written_twice_and_a_bad_value(tmp_path):
    with pytest.raises(DescriptionError, match="a second 'delta' block"):
        with_variant(tmp_path, 'task "v" extends "probe" { delta = "1" delta = "2" }\n')
    with pytest.raises(DescriptionError, match="cost_rule 'mx' is not a rule"):
        with_variant(tmp_path, 'task "v" extends "probe" { cost_rule = "mx" }\n')
    with pytest.raises(DescriptionError, match=r"a_variant.desc:2:\d+: .*'act'|a_variant.desc:2:\d+"):
        with_variant(tmp_path, 'task "v" extends "probe" { actuator_actions { act jump } }\n')


@pytest.mark.parametrize("written", ['task "v" extend "probe" { }', 'task "v" extends probe { }',
                                     'task "v" extends "probe" "other" { }', 'task extends "probe" { }'])
def test_a_misspelled_extends_is_a_syntax_error_at_its_place(tmp_path, written):
    with pytest.raises(DescriptionError) as info:
        with_variant(tmp_path, written + "\n")
    assert str(info.value).startswith(f"{tmp_path / 'a_variant.desc'}:2:")


def test_an_inherited_expression_keeps_the_functions_of_the_file_it_is_written_in(tmp_path):
    (tmp_path / "base.desc").write_text(
        '%aa act skip\n%ws on off\n%%\n'
        'task "base" { modules { slow } actuator_actions { act skip } world_states { on off }\n'
        '    delta = "margin()" utilities { U( act , on ) = "1" U( act , off ) = "-1" U( skip , on ) = "0"\n'
        '    U( skip , off ) = "0" } priors { P( on ) = "0.5" P( off ) = "0.5" } }\n'
        '%%\ndef margin():\n    return 0.125\n')
    (tmp_path / "variant.desc").write_text('%%\ntask "variant" extends "base" { }\n'
                                           '%%\ndef margin():\n    return 0.875\n')
    (tmp_path / "models.desc").write_text(probe_files({"slow": 0.9})["models.desc"])
    (tmp_path / "sensors.desc").write_text(probe_files({"slow": 0.9})["sensors.desc"])
    d = load(sorted(tmp_path.glob("*.desc")), trust=True)
    assert compile_task(d, "variant").problem.delta == compile_task(d, "base").problem.delta == 0.125


def test_an_inherited_network_is_read_beside_the_file_that_names_it(tmp_path):
    clinic = tmp_path / "clinic"
    clinic.mkdir()
    (clinic / "asia.bif").write_text(_asia_bif())
    shipped = load_library("clinic")
    (clinic / "clinic.desc").write_text(_clinic_with_file(shipped))
    other = tmp_path / "elsewhere"
    other.mkdir()
    (other / "variant.desc").write_text('%%\ntask "careful" extends "clinic" { semantics = "paper" }\n')
    d = load([clinic / "clinic.desc", other / "variant.desc"])
    assert set(d.tasks["careful"].tables) == set(d.tasks["clinic"].tables) and d.tasks["careful"].tables
    assert d.tasks["careful"].semantics == "paper"


def _asia_bif() -> str:
    from sensorplan.descriptions.networks import network_text

    return network_text("bnlearn:asia", ".", True).text


def _clinic_with_file(shipped) -> str:
    path = next(f.path for f in shipped.files if any(t.name == "clinic" for t in f.tasks))
    text = open(path).read()
    assert 'network "bnlearn:asia"' in text
    return text.replace('network "bnlearn:asia"', 'network "asia.bif"')


def test_check_refuses_an_unknown_base_with_exit_2_and_no_traceback(tmp_path, capsys):
    files = probe_files({"slow": 0.9})
    files["variant.desc"] = '%%\ntask "v" extends "prob" { }\n'
    for name, text in files.items():
        (tmp_path / name).write_text(text)
    code = main(["check", *sorted(str(p) for p in tmp_path.glob("*.desc"))])
    err = capsys.readouterr().err
    assert code == 2 and "extends 'prob', which is not a task of these files; did you mean 'probe'?" in err
    done = subprocess.run([sys.executable, "-c", "from sensorplan.cli.console import run; run()", "check", str(tmp_path / "variant.desc")],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 2 and "Traceback" not in done.stderr
    assert "extends 'prob', which is not a task of these files" in done.stderr


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(seed=st.integers(0, 10_000), paper=st.booleans())
def test_a_variant_is_valued_as_its_base_with_what_it_writes(tmp_path_factory, seed, paper):
    """On random networked tasks: a variant that writes nothing is its base to the last digit, and one that
    writes a semantics is its base valued in that semantics."""
    from sensorplan.influence import engines
    from support.random_networks import network_task

    files, requests = network_task(seed)
    folder = tmp_path_factory.mktemp("net")
    (folder / "net.desc").write_text(files["net.desc"])
    (folder / "variants.desc").write_text('%%\ntask "copy" extends "net" { }\n'
                                          f'task "other" extends "copy" {{ semantics = "{"paper" if paper else "joint"}" }}\n')
    d = load([folder / "variants.desc", folder / "net.desc"])
    base = compile_task(d, "net", State(), requests).problem
    for name, semantics in (("copy", None), ("other", "paper" if paper else "joint")):
        variant = compile_task(d, name, State(), requests).problem
        assert variant.semantics == (semantics or base.semantics)
        want = {a.name: a for a in engines.assess_all(base, semantics)}
        got = {a.name: a for a in engines.assess_all(variant)}
        assert want.keys() == got.keys()
        assert all(got[k] == want[k] for k in want)


def test_check_says_which_task_a_variant_extends(capsys):
    from sensorplan.descriptions.loader import library_files

    files = [str(p) for p in library_files("door_bag")]
    assert main(["check", *files]) == 0
    out = capsys.readouterr().out
    assert "task door_bag (extends door_traverser): variables pos = {pos_cor, pos_wrong}" in out
    assert "task door_traverser: variables" in out
    assert main(["check", *files, "--json"]) == 0
    tasks = {t["name"]: t for t in json.loads(capsys.readouterr().out)["tasks"]}
    assert tasks["door_bag"]["extends"] == "door_traverser" and tasks["door_traverser"]["extends"] is None
    assert tasks["door_bag"]["cost_rule"] == "max" and len(tasks["door_bag"]["modules"]) == 6


def test_every_block_the_grammar_lets_a_task_write_is_one_a_variant_can_replace():
    from dataclasses import fields
    from importlib.resources import files

    from sensorplan.descriptions.inheritance import BLOCK_FIELDS
    from sensorplan.descriptions.model import Task

    grammar = files("sensorplan.descriptions").joinpath("grammar.lark").read_text()
    rule = grammar.split("?task_field:", 1)[1].split("\n", 2)
    blocks = {b.strip() for b in (rule[0] + rule[1]).replace("|", " ").split()}
    assert blocks == set(BLOCK_FIELDS)
    assert {f for names in BLOCK_FIELDS.values() for f in names} <= {f.name for f in fields(Task)}
