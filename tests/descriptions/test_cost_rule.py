"""A task's cost rule: eq. 4.4's sum by default, or sec. 4.4.5's dearest sensor."""

import json

import pytest

from sensorplan.cli.main import main
from sensorplan.descriptions import DescriptionError, Request, State, compile_task
from sensorplan.influence.values import CostRule
from support.probe import probe_files, write_set


def probe(tmp_path, rule):
    return write_set(tmp_path, probe_files({"slow": 0.9}, sensors=("arm", "eye"), cost_rule=rule))


@pytest.mark.parametrize("rule, expected", [(None, CostRule.SUM), ("sum", CostRule.SUM), ("max", CostRule.MAX)])
def test_the_cost_rule_is_read_and_sum_is_the_default(tmp_path, rule, expected):
    d = probe(tmp_path, rule)
    assert d.tasks["probe"].cost_rule is expected
    c = compile_task(d, "probe", State(), [Request("slow", {"arm": 3.0, "eye": 5.0})])
    assert c.problem.cost_rule is expected
    assert c.problem.action_cost(c.problem.sensing[0]) == (8.0 if expected is CostRule.SUM else 5.0)


@pytest.mark.parametrize("written, hint", [("mx", " (did you mean 'max'?)"), ("average", ""), ("", "")])
def test_an_unknown_cost_rule_is_refused_at_its_place(tmp_path, written, hint):
    with pytest.raises(DescriptionError) as info:
        probe(tmp_path, written)
    assert str(info.value) == (f"{tmp_path / 'task.desc'}:9:17: task 'probe': cost_rule {written!r} is not a rule; "
                               f"expected 'sum' or 'max'{hint}")


def test_a_second_cost_rule_is_refused(tmp_path):
    files = probe_files({"slow": 0.9}, cost_rule="max")
    files["task.desc"] = files["task.desc"].replace('cost_rule = "max"', 'cost_rule = "max" cost_rule = "sum"')
    with pytest.raises(DescriptionError, match="a second 'cost_rule' block"):
        write_set(tmp_path, files)


def test_check_voi_tree_and_sweep_use_the_tasks_cost_rule(tmp_path, capsys):
    d = probe(tmp_path, "max")
    files = [str(f.path) for f in d.files]
    assert main(["check", *files, "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["tasks"][0]["cost_rule"] == "max"
    request = ["--request", "slow:arm=3+eye=5"]
    assert main(["voi", *files, "--task", "probe", *request, "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["cost_rule"] == "max" and doc["requests"][0]["cost"] == 5.0
    assert doc["requests"][0]["ratio"] == pytest.approx(doc["requests"][0]["evsi"] / 5.0)
    assert main(["tree", *files, "--task", "probe", *request]) == 0
    assert "cost=5  ratio=" in capsys.readouterr().out
    assert main(["sweep", *files, "--task", "probe", "--var", "on", "--range", "0.5:0.5:1", *request, "--json"]) == 0
    sweep = json.loads(capsys.readouterr().out)["points"][0]["ratios"]["slow"]
    assert sweep == pytest.approx(doc["requests"][0]["ratio"])


def test_a_task_declares_its_semantics_and_a_misspelt_one_is_refused_at_its_place(tmp_path):
    from sensorplan.descriptions import compile_task, load
    from sensorplan.descriptions.errors import DescriptionError

    def task(semantics: str) -> list:
        (tmp_path / "t.desc").write_text(f'''%aa go stop
%ws z_on z_off
%r x y
%%
sensor "s" {{ 1 "stime" }}
task "t" {{
    modules {{ m }}
    actuator_actions {{ go stop }}
    world_states {{ z_on z_off }}
    delta = "0.1"
    {semantics}
    utilities {{ U( go , z_on ) = "1" U( go , z_off ) = "0" U( stop , z_on ) = "0" U( stop , z_off ) = "1" }}
    priors {{ P( z_on ) = "0.5" P( z_off ) = "0.5" }}
}}
mmodel "m" {{ reports {{ x y }} world_states {{ z_on z_off }}
    probs {{ P( x | z_on ) = "0.9" P( y | z_on ) = "0.1" P( x | z_off ) = "0.2" P( y | z_off ) = "0.8" }} }}
''')
        return [tmp_path / "t.desc"]

    assert compile_task(load(task("")), "t").problem.semantics == "joint"
    assert compile_task(load(task('semantics = "paper"')), "t").problem.semantics == "paper"
    assert compile_task(load(task('semantics = "paper"')), "t", semantics="joint").problem.semantics == "joint"
    with pytest.raises(DescriptionError) as info:
        load(task('semantics = "papr"'))
    assert str(info.value) == (f"{tmp_path / 't.desc'}:11:17: task 't': semantics 'papr' is not a semantics; "
                               "expected 'joint' or 'paper' (did you mean 'paper'?)")
    with pytest.raises(DescriptionError) as info:
        load(task('semantics = "joint"\n    semantics = "paper"'))
    assert "a second 'semantics' block" in str(info.value)
