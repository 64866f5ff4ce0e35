"""A module plug-in is checked as it registers with a world: a sensor the world lacks, or a world state the task
lacks, is refused naming the module and what it names; the bag registers by entry points alone, and the planner,
the grant rule and the paper's modules know nothing of it."""

import hashlib
import shutil
import subprocess
from pathlib import Path

import pytest

from support.cli import run_cli as run
from support.cli import script
from sensorplan.descriptions.loader import library_files
from sensorplan.sim.plugins import Kind, Plugins

ROOT = Path(__file__).resolve().parents[2]
BAG = [str(p) for p in library_files("door_bag")]
NIGHT_VISION = '''%r dark light
%ws is_night is_day
%%
mmodel "nightvision" {
    reports { dark light }
    world_states { is_night is_day }
    probs {
        P( dark | is_night ) = "0.9"
        P( light | is_night ) = "0.1"
        P( dark | is_day ) = "0.2"
        P( light | is_day ) = "0.8"
    }
}
'''
MODULES = '''
from sensorplan.sim.asking import AskingModule
from sensorplan.sim.facts import ModuleFacts

def declaring(model, times):
    class Declared(AskingModule):
        facts = ModuleFacts("camera", model, times)
        def work(self):
            return "up", {}
    return lambda context: Declared(context.robot)

MODULES = {"thermal_cam": declaring("camera_depthcam", {"thermal": 1.0}),
           "night_cam": declaring("nightvision", {"depthcam": 1.0}),
           "ghost_cam": declaring("no_such_model", {"depthcam": 1.0}),
           "fine_cam": declaring("camera_depthcam", {"depthcam": 0.5})}
'''
#: What the bag is called in its own files: names the planner and the paper's modules must not use.
BAG_NAMES = ("camera", "lidar", "touch", "depthcam", "probe", "door_bag", "sim.bag", "CameraDoorDetector",
             "LaserScanner", "TouchProbe")
#: The files the bag must leave alone: the planner (with its grant rule) and the paper's three modules.
UNTOUCHED = ("planner", "sim/modules", "sim/model_world.py", "sim/asking.py")


def bag_run(capsys, tmp_path, plugin):
    extra = tmp_path / "night.desc"
    extra.write_text(NIGHT_VISION)
    return run(capsys, "run", *BAG, str(extra), "--task", "door_bag", "--world", "door-model", "--state",
               "uncertainty=0.05", "--plugin", script(tmp_path, MODULES), "--module", f"camera={plugin}")


@pytest.mark.parametrize("plugin, message", [
    ("thermal_cam", "the module plug-in standing for camera: its model camera_depthcam asks for sensor 'thermal', "
                    "which the world does not have (its sensors: depthcam, lidar, linestriper, probe, sonars, "
                    "vehicle)"),
    ("night_cam", "the module plug-in standing for camera: its model nightvision names world state 'is_night', "
                  "which task door_bag lacks (its states: door_closed, door_open, pos_cor, pos_wrong)"),
    ("ghost_cam", "its model 'no_such_model' is not in the description files"),
])
def test_a_module_whose_sensor_or_states_the_world_lacks_is_refused_as_it_registers(capsys, tmp_path, plugin,
                                                                                       message):
    code, out, err = bag_run(capsys, tmp_path, plugin)
    assert code == 2 and message in err and not out, err
    assert "world plug-in" not in err  # named once, as the module's own


def test_a_bag_module_in_a_world_without_its_sensor_is_refused_naming_both(capsys, tmp_path):
    code, _, err = bag_run(capsys, tmp_path, "fine_cam")
    assert code == 2 and "module lidar reads a planar laser scan, which only the pybullet worlds have" in err


def test_the_bag_and_the_corridor_are_found_by_their_entry_points():
    found = Plugins.find()
    for name in ("camera", "lidar", "touch"):
        assert found.module(name).declared.startswith(f"entry point sensorplan.modules: {name} = sensorplan.sim.bag.")
    assert found.world("corridor").declared == ("entry point sensorplan.worlds: corridor = "
                                                "sensorplan.sim.corridor:open_corridor")
    assert {"camera", "lidar", "touch"} <= set(found.names(Kind.MODULE))


def _sources(parts):
    for part in parts:
        path = ROOT / part
        yield from sorted(path.rglob("*.py")) if path.is_dir() else [path]


def test_the_planner_the_grant_rule_and_the_papers_modules_name_nothing_of_the_bag():
    for path in _sources(UNTOUCHED):
        text = path.read_text()
        named = [n for n in BAG_NAMES if n in text]
        assert not named, f"{path.relative_to(ROOT)} names {named}"


@pytest.mark.slow
def test_registering_and_running_the_bag_leaves_the_planners_files_as_they_were(capsys):
    before = {p: hashlib.sha256(p.read_bytes()).hexdigest() for p in _sources(UNTOUCHED)}
    code, out, _ = run(capsys, "run", "--world", "door-sim", *BAG, "--task", "door_bag", "--seed", "2")
    assert code == 0 and "lidar" in out and "camera" in out
    assert {p: hashlib.sha256(p.read_bytes()).hexdigest() for p in _sources(UNTOUCHED)} == before


#: The commit before the bag was added.
BEFORE_THE_BAG = "80b2188"
#: The bag's own files: a commit that touches them is one that adds or changes the bag.
BAG_FILES = ("sim/bag", "descriptions/library/door_bag")


def _git(*argv):
    return subprocess.run(["git", "-C", str(ROOT), *argv], capture_output=True, text=True)


@pytest.mark.skipif(shutil.which("git") is None or not (ROOT / ".git").exists(), reason="not a git checkout")
def test_no_commit_that_added_the_bag_changed_a_line_of_the_planner_or_the_papers_modules():
    if _git("cat-file", "-e", f"{BEFORE_THE_BAG}^{{commit}}").returncode != 0:
        pytest.skip("a shallow checkout without the commit before the bag")
    commits = _git("log", "--format=%H", f"{BEFORE_THE_BAG}..HEAD", "--", *BAG_FILES).stdout.split()
    assert commits, "the bag's files have no commits after the one before the bag"
    for commit in commits:
        touched = _git("show", "--name-only", "--format=", commit, "--", *UNTOUCHED).stdout.split()
        assert touched == [], f"{commit[:7]} changed {touched}"
