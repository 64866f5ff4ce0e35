"""The corridor world: doors in a row, the uncertainty growing between them, the door task planned at each."""

import json

import pytest

from support.cli import run_cli as run
from sensorplan.sim.corridor import GROWTH, LEG


@pytest.mark.slow
def test_run_in_the_corridor_prints_each_doors_cycles_and_outcome(capsys):
    code, out, err = run(capsys, "run", "--world", "corridor", "--doors", "5", "--seed", "4")
    assert code == 0, err
    assert out.startswith("task door_bag in the world corridor, seed 4")
    for k in range(1, 6):
        assert f"=== plan {k} of 5 ===\ngo-to-door-{k}: " in out
    assert out.count("utility realised:") == 5 and out.count("\ncycle 1 ") == 5
    assert "5 plans: the clairvoyant's action in " in out and "ended in end" in out


@pytest.mark.slow
def test_each_door_is_reached_with_the_uncertainty_its_leg_grew_and_scored_by_itself(capsys):
    code, out, _ = run(capsys, "run", "--world", "corridor", "--doors", "4", "--seed", "9", "--json")
    assert code == 0
    doc = json.loads(out)
    plans = doc["plans"]
    assert len(plans) == 4 and plans[-1]["utility"] == doc["utility"]
    arrivals = [p["cycles"][0]["state"]["uncertainty"] for p in plans]
    assert len(set(arrivals)) == 4
    assert arrivals[0] <= (0.05 ** 2 + (GROWTH * LEG[1]) ** 2) ** 0.5 + 1e-9
    for p in plans:  # each door scored against its own truth
        assert p["truth"]["door"] in ("door_open", "door_closed")
        assert p["right"] == (p["utility"] == p["clairvoyant_utility"])
    assert [s["state"] for s in doc["tec"]].count("traverse-door") == 4


@pytest.mark.slow
def test_a_corridor_run_is_the_same_for_the_same_seed(capsys):
    first = run(capsys, "run", "--world", "corridor", "--doors", "2", "--seed", "3", "--json")
    again = run(capsys, "run", "--world", "corridor", "--doors", "2", "--seed", "3", "--json")
    other = run(capsys, "run", "--world", "corridor", "--doors", "2", "--seed", "5", "--json")
    assert first == again and json.loads(first[1])["plans"] != json.loads(other[1])["plans"]


@pytest.mark.parametrize("argv, message", [
    (["--doors", "0"], "argument --doors: 0 doors: a corridor has 1 to 100"),
    (["--doors", "101"], "a corridor has 1 to 100"),
    (["--doors", "five"], "'five' is not a whole number of doors, e.g. --doors 5"),
    (["--doors", "2", "--truth", "door=door_open"], "--truth: the corridor draws each door's state"),
    (["--doors", "2", "--world", "door-sim"], "--doors: the world 'door-sim' takes no doors"),
    (["--doors", "2", "--world", "model", "--task", "door_traverser"], "--doors: the world 'model' takes no doors"),
    (["--world", "model"], "--task is required: the world model runs no task of its own"),
    (["--world", "corridr"], "no world plug-in named 'corridr'; did you mean corridor?"),
])
def test_bad_corridor_flags_are_usage_errors_naming_the_flag(capsys, argv, message):
    code, out, err = run(capsys, "run", "--world", "corridor", *argv)
    assert code == 2 and message in err and "Traceback" not in err, err


@pytest.mark.slow
def test_at_a_dark_door_the_camera_does_not_ask_and_at_a_lit_one_it_looks_first():
    from sensorplan.descriptions.loader import load_library
    from sensorplan.sim.bag.camera import DARK
    from sensorplan.sim.corridor import open_corridor
    from sensorplan.sim.plugin_api import WorldSetup
    from sensorplan.sim.task_episode import run_task

    bag = load_library("door_bag")
    world = open_corridor(WorldSetup(bag, "door_bag", (), seed=2, options={"doors": 6}))
    doors = world.doors
    world.close()
    dark = [door.lighting < DARK for door in doors]
    assert any(dark) and not all(dark)
    run = run_task(bag, "door_bag", (), seed=2, world=open_corridor, options={"doors": 6})
    assert len(run.plans) == 6
    for is_dark, plan in zip(dark, run.plans):
        assert ("camera" not in plan.result.actions) if is_dark else plan.result.actions[0] == "camera"


def test_a_dark_doorway_leaves_the_depth_camera_few_pixels_and_more_noise():
    import numpy as np

    from sensorplan.sim.bag.camera import DepthCamera
    from sensorplan.sim.world import World

    with World.at_door(30.0, 0.05, 4) as world:
        camera = DepthCamera()
        lit = camera.read(world)
        world.lighting = 0.06
        dim = camera.read(world)
    assert np.isfinite(dim).sum() < 0.4 * np.isfinite(lit).sum()
