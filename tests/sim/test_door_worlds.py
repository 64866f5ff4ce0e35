"""The door worlds as worlds of any task: `run`, `study --task` and `check-module` plan the door task in
them as the `door` command does, the truth follows the door's angle and the robot's true error, and the
shipped door modules are module plug-ins like any package's."""

import asyncio
import json

import pytest

from sensorplan.cli.main import main
from sensorplan.descriptions import load_library
from sensorplan.sim.door import UNCERTAINTY, run_door
from sensorplan.sim.door_worlds import POSITION_CORRECT, DoorWorld, open_door_model
from sensorplan.sim.plugin_api import WorldSetup
from sensorplan.sim.plugins import Plugins
from sensorplan.sim.task_episode import task_episode

DOOR = load_library("door")
STATE = {"uncertainty": 0.18, "heading_uncertainty": 2.0}


def setup(seed, truth=None, uncertainty=0.18):
    return WorldSetup(DOOR, "door_traverser", (), {**STATE, "uncertainty": uncertainty}, truth or {}, seed)


@pytest.mark.parametrize("uncertainty", ["small", "medium", "large"])
@pytest.mark.parametrize("door", ["door_open", "door_closed"])
def test_a_run_in_the_door_model_world_is_the_door_scenario_at_the_same_angle(uncertainty, door):
    metres = UNCERTAINTY[uncertainty]
    for seed in range(3):
        world = DoorWorld(setup(seed, {"door": door}, metres), "model")
        assert (world.beta >= 60) == (door == "door_open")
        run = asyncio.run(task_episode(DOOR, "door_traverser", (), {**STATE, "uncertainty": metres},
                                       {"door": door}, seed, world=open_door_model))
        scenario = run_door(world.beta, metres, "model", seed)
        assert (run.result.actions, run.result.actuator_action) == (scenario.result.actions,
                                                                    scenario.result.actuator_action)
        assert run.truth.states["door"] == door
        assert run.right == (run.result.actuator_action == ("go" if door == "door_open" else "abort")
                             or run.truth.states["pos"] == "pos_wrong")


def test_the_truth_of_the_position_follows_the_robots_true_error():
    world = DoorWorld(setup(0, {"door": "door_open"}, 0.4), "model")
    assert world.truth.states["pos"] == ("pos_cor" if world.scene.position_error() < POSITION_CORRECT
                                         else "pos_wrong") == "pos_wrong"
    world.apply({"uncertainty": 0.05})  # a position fix
    assert world.truth.states["pos"] == "pos_cor"


def test_the_door_modules_are_module_plug_ins_of_the_robots_world():
    plugins = Plugins.find()
    world = DoorWorld(setup(1), "model")
    made = {m.name: m for m in world.modules()}
    for name in ("finder", "beta_est", "pinger"):
        assert plugins.module(name).source.startswith(f"entry point sensorplan.modules: {name} = ")
        factory = plugins.module_factories({name: name})[name]
        from sensorplan.sim.plugin_api import ModuleContext

        module = factory(ModuleContext(name, (), made[name].robot))
        assert type(module).__name__ == "GuardedModule" and type(module.wrapped) is type(made[name])


def test_run_check_module_and_study_take_the_door_worlds_by_name(capsys, tmp_path):
    code = main(["run", "--task", "door_traverser", "--world", "door-model", "--state", "uncertainty=0.05",
                 "--state", "heading_uncertainty=2", "--truth", "door=door_closed", "--seed", "1", "--json"])
    out, err = capsys.readouterr()
    assert code == 0, err
    doc = json.loads(out)
    assert doc["actuator_action"] == "abort" and doc["truth"]["door"] == "door_closed"
    # The pinger asks for its sonars only when its beam clears the door posts: a small uncertainty.
    assert main(["check-module", "pinger:pinger", "--task", "door_traverser", "--world", "door-model", "--state",
                 "uncertainty=0.05", "--state", "heading_uncertainty=2"]) == 0
    assert "conforms" in capsys.readouterr().out
    code = main(["study", "--task", "door_traverser", "--world", "door-model", "--state", "uncertainty=0.05",
                 "--state", "heading_uncertainty=2", "--runs", "8", "--workers", "1", "-o", str(tmp_path / "s"),
                 "--json"])
    out, err = capsys.readouterr()
    assert code == 0, err
    assert json.loads(out)["ran"] == 8


@pytest.mark.parametrize("argv, message", [
    (["--truth", "pos=pos_cor"], "in a door world the position's truth follows the robot's true error"),
    (["--truth", "door=door_ajar"], "'door_ajar' is not a state of door; its states are door_open, door_closed"),
])
def test_a_truth_a_door_world_cannot_hold_is_refused(capsys, argv, message):
    code = main(["run", "--task", "door_traverser", "--world", "door-model", *argv])
    _, err = capsys.readouterr()
    assert code == 2 and message in err and "Traceback" not in err


def test_a_door_world_for_another_task_is_refused(capsys):
    from sensorplan.descriptions.loader import library_files

    code = main(["run", *[str(p) for p in library_files("lottery")], "--task", "lottery", "--world", "door-model"])
    _, err = capsys.readouterr()
    assert code == 2 and "the door worlds are worlds of the door task; task lottery has no world state" in err


@pytest.mark.slow
def test_a_run_in_the_pybullet_door_world_plans_the_door_task():
    run = asyncio.run(task_episode(DOOR, "door_traverser", (), {**STATE, "uncertainty": 0.4}, {"door": "door_open"},
                                   2, world=Plugins.find().world_factory("door-sim")))
    assert run.result.actions[0] == "finder" and run.result.actuator_action == "go"


def test_a_door_world_at_a_given_angle_refuses_a_truth_the_angle_contradicts():
    world = DoorWorld.at_beta("model", 45.0)(setup(0, {"door": "door_closed"}))
    assert world.beta == 45.0 and world.truth.states["door"] == "door_closed"
    with pytest.raises(ValueError, match="--truth door=door_open: a door at 45 degrees is door_closed"):
        DoorWorld.at_beta("model", 45.0)(setup(0, {"door": "door_open"}))
    with pytest.raises(ValueError, match="between 0 and 180"):
        DoorWorld.at_beta("model", 200.0)(setup(0))


def test_a_door_world_drives_from_room_a_before_it_plans():
    run = asyncio.run(task_episode(DOOR, "door_traverser", (), STATE, {"door": "door_open"}, 4,
                                   world=open_door_model))
    assert run.tec_path == (("go-to-door", "at-door"), ("traverse-door", run.result.actuator_action))
    assert run.exit == ("room-B" if run.result.actuator_action == "go" else "aborted")
    motion, = run.log.of("motion")
    assert motion["distance"] == 3.0 and motion["uncertainty"] == 0.18
    assert run.result.cycles[0].t > motion["t"] == 10.0  # the 3 m drive at 0.3 m/s, then the planner
