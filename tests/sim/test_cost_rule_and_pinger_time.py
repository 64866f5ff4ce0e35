"""How Table 7.2 depends on the cost rule (sum or max) and the pinger's time (the README's table)."""

import asyncio

import pytest

from sensorplan.descriptions import library_files, load
from sensorplan.sim import model_world
from sensorplan.sim.door import TABLE_72, UNCERTAINTY, door_episode
from sensorplan.sim.facts import PINGER, ModuleFacts


def rows_as_the_paper(folder, rule):
    for f in library_files("door"):
        text = f.read_text()
        if f.name == "door_traverser.desc":
            text = text.replace('cost_rule = "max"', f'cost_rule = "{rule}"')
        (folder / f.name).write_text(text)
    d = load(sorted(folder.glob("*.desc")), trust=True)
    out = set()
    for kind, beta, level, actions, action in TABLE_72:
        e = asyncio.run(door_episode(beta, UNCERTAINTY[level], descriptions=d))
        if tuple(e.result.actions) == actions and e.result.actuator_action == action:
            out.add(kind)
    return out


@pytest.mark.parametrize("rule, seconds, rows", [
    ("max", 0.5, set(range(1, 10))),
    ("max", 1.0, {4, 5, 6}),
    ("sum", 0.5, set(range(1, 7))),
    ("sum", 1.0, set(range(1, 7))),
])
def test_table_7_2_needs_the_max_rule_and_the_pingers_half_second(tmp_path, monkeypatch, rule, seconds, rows):
    assert PINGER.times == {"sonars": 0.5}
    monkeypatch.setattr(model_world.ModelPinger, "facts", ModuleFacts(PINGER.name, PINGER.model, {"sonars": seconds}))
    assert rows_as_the_paper(tmp_path, rule) == rows
