"""Plug-ins are code, and hostile: one that fails to load, to make its module or world, or breaks the
protocol is named in a one-line error (exit 2) or cut off while the task goes on; none is ever loaded from a
description file."""

import json
import os
import subprocess
import sys

import pytest

from support.cli import run_cli as run
from support.cli import script
from sensorplan.descriptions.loader import library_files

FACTORY = [str(p) for p in library_files("factory")]
TASK = [*FACTORY, "--task", "inspect_machine"]

GOOD_MODULE = '''
class Thermo:
    def __init__(self, context):
        self.name, self.robot, self.request = context.name, context.robot, context.requests[0]
    def start(self, link):
        link.request(self.request, 0.05)
    def granted(self, grant, link):
        link.report(grant, self.robot.reading(grant.request), grant.duration, {})
    def rejected(self, request, decision, link): pass
    def preempted(self, grant, link): pass
    def updated(self, link): pass
    def stop(self, link): pass
'''


@pytest.mark.parametrize("text, message", [
    ("import no_such_module_anywhere\nMODULES = {}", "fails to load: ModuleNotFoundError: No module named "
                                                    "'no_such_module_anywhere'"),
    ("def broken(:\n", "fails to load: SyntaxError"),
    ("raise SystemExit(3)\n", "fails to load: SystemExit: 3"),
    ("raise RuntimeError('first line\\nsecond line')\n", "RuntimeError: first line"),
    ("X = 1\n", "declares no plug-ins; give it a MODULES or a WORLDS dict"),
    ("MODULES = [1, 2]\n", "MODULES must be a dict of names to factories"),
    ("MODULES = {'thermo_p': 42}\n", "is a int, not a callable that makes a module"),
])
def test_a_plug_in_file_that_fails_is_named_with_its_errors_first_line(capsys, tmp_path, text, message):
    path = script(tmp_path, text)
    code, out, err = run(capsys, "run", *TASK, "--plugin", path, "--module", "thermo=thermo_p")
    assert code == 2 and message in err and not out, err
    assert "second line" not in err and len(err) < 1000


@pytest.mark.parametrize("name, size, message", [
    ("missing.py", None, "cannot be read"), ("plug.txt", 10, "a plug-in file is a Python script"),
    ("big.py", 2_000_000, "bytes; a plug-in script is at most 1000000")])
def test_a_plug_in_file_that_is_missing_not_python_or_huge_is_refused_unread(capsys, tmp_path, name, size, message):
    marker = tmp_path / "ran"
    if size is not None:
        (tmp_path / name).write_text(f"open({str(marker)!r}, 'w')\n" + "#" * size)
    code, _, err = run(capsys, "run", *TASK, "--plugin", str(tmp_path / name))
    assert code == 2 and message in err and not marker.exists()


def test_an_unknown_or_misspelt_plug_in_or_module_gets_the_nearest_name(capsys, tmp_path):
    path = script(tmp_path, GOOD_MODULE + "MODULES = {'steady_thermo': Thermo}\n")
    code, _, err = run(capsys, "run", *TASK, "--plugin", path, "--module", "thermo=steady_thermp")
    assert code == 2 and "no module plug-in named 'steady_thermp'; did you mean steady_thermo?" in err
    code, _, err = run(capsys, "run", *TASK, "--plugin", path, "--module", "thremo=steady_thermo")
    assert code == 2 and "task 'inspect_machine' has no module 'thremo'; did you mean thermo?" in err
    code, _, err = run(capsys, "run", *TASK, "--world", "x" * 10_000)
    assert code == 2 and "no world plug-in named" in err and len(err) < 1000


def test_a_name_two_plug_ins_declare_is_refused_naming_both(capsys, tmp_path):
    one = script(tmp_path, GOOD_MODULE + "MODULES = {'twin': Thermo}\n", "one.py")
    two = script(tmp_path, GOOD_MODULE + "MODULES = {'twin': Thermo}\n", "two.py")
    code, _, err = run(capsys, "run", *TASK, "--plugin", one, "--plugin", two, "--module", "thermo=twin")
    assert code == 2 and "module plug-in 'twin' is declared twice" in err and "one.py" in err and "two.py" in err


def test_a_factory_or_world_that_raises_is_named_and_nothing_runs(capsys, tmp_path):
    path = script(tmp_path, "def bad(context):\n    raise ValueError('no probe here')\n"
                            "def bad_world(setup):\n    raise OSError('the floor is flooded')\n"
                            "MODULES = {'bad': bad}\nWORLDS = {'flooded': bad_world}\n")
    code, out, err = run(capsys, "run", *TASK, "--plugin", path, "--module", "thermo=bad")
    assert code == 2 and "module plug-in 'bad' cannot make module thermo: ValueError: no probe here" in err
    assert not out
    code, out, err = run(capsys, "run", *TASK, "--plugin", path, "--world", "flooded")
    assert code == 2 and "world plug-in 'flooded' cannot open: OSError: the floor is flooded" in err
    code, _, err = run(capsys, "study", *TASK, "--plugin", path, "--world", "flooded", "-o", str(tmp_path / "s"))
    assert code == 2 and "world plug-in 'flooded' cannot open" in err and not (tmp_path / "s").exists()


def test_a_world_that_fails_mid_run_ends_it_with_a_message_naming_it(capsys, tmp_path):
    path = script(tmp_path, "from sensorplan.sim.task_world import TaskWorld\n"
                            "class Shaky(TaskWorld):\n"
                            "    calls = 0\n"
                            "    def variables(self):\n"
                            "        Shaky.calls += 1\n"
                            "        if Shaky.calls > 3:\n"
                            "            raise KeyError('sensor bus down')\n"
                            "        return super().variables()\n"
                            "WORLDS = {'shaky': Shaky.open}\n")
    code, _, err = run(capsys, "run", *TASK, "--plugin", path, "--world", "shaky")
    assert code == 2 and "world plug-in 'shaky': variables() raised KeyError: 'sensor bus down'" in err


def test_a_plug_in_module_that_breaks_the_protocol_is_cut_off_and_the_task_goes_on(capsys, tmp_path):
    path = script(tmp_path, GOOD_MODULE.replace(
        "link.report(grant, self.robot.reading(grant.request), grant.duration, {})",
        "raise RuntimeError('the probe fell off')") + "MODULES = {'fragile': Thermo}\n")
    log = tmp_path / "events.jsonl"
    # Its request alone, so that it is granted.
    code, out, err = run(capsys, "run", *TASK, "--plugin", path, "--module", "thermo=fragile", "--request",
                         "thermo:arm=1+thermometer=2", "--log", str(log), "--json")
    assert code == 0, err
    doc = json.loads(out)
    faults = [json.loads(line) for line in log.read_text().splitlines() if '"protocol_error"' in line]
    assert faults and faults[0]["module"] == "thermo"
    assert "granted() raised RuntimeError: the probe fell off" in faults[0]["message"]
    assert doc["actuator_action"] in ("run", "service", "replace")


def test_check_module_names_every_problem_of_a_module_that_breaks_the_protocol(capsys, tmp_path):
    path = script(tmp_path, GOOD_MODULE.replace("self.robot.reading(grant.request)", "'maybe'")
                  + "MODULES = {'liar': Thermo}\n")
    code, out, err = run(capsys, "check-module", "liar:thermo", *TASK, "--plugin", path)
    assert code == 2 and not out
    assert "breaks the protocol" in err and "'maybe' is not one of runs_hot, runs_cool" in err
    code, out, _ = run(capsys, "check-module", "liar:thermo", *TASK, "--plugin", path, "--json")
    doc = json.loads(out)
    assert code == 2 and not doc["conforms"] and doc["problems"]
    for bad, message in (("liar", "expected a module plug-in and the task's module"),
                         ("liar:thremo", "did you mean thermo?"), ("lair:thermo", "did you mean liar?")):
        code, _, err = run(capsys, "check-module", bad, *TASK, "--plugin", path)
        assert code == 2 and message in err, err


def test_a_description_file_never_loads_a_plug_in(capsys, tmp_path):
    marker = tmp_path / "ran"
    plug = script(tmp_path, f"open({str(marker)!r}, 'w')\nMODULES = {{}}\n")
    desc = tmp_path / "task.desc"
    desc.write_text(f'%%\nplugin "{plug}"\n')
    code, _, err = run(capsys, "run", str(desc), *FACTORY, "--task", "inspect_machine")
    assert code == 2 and f"{desc}:2:1" in err and not marker.exists()


@pytest.mark.slow
def test_an_installed_entry_point_that_fails_to_import_is_named_with_its_package(tmp_path):
    site = tmp_path / "site"
    info = site / "broken_floor-0.1.dist-info"
    info.mkdir(parents=True)
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: broken-floor\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text("[sensorplan.worlds]\nflooded = broken_floor_missing.world:open\n")
    env = {**os.environ, "PYTHONPATH": str(site)}
    done = subprocess.run([sys.executable, "-m", "sensorplan.cli", "run", *TASK, "--world", "flooded"],
                          capture_output=True, text=True, env=env, timeout=120)
    assert done.returncode == 2 and "Traceback" not in done.stderr
    assert ("world plug-in 'flooded' (entry point sensorplan.worlds: flooded = broken_floor_missing.world:open "
            "(broken-floor)) fails to load: ModuleNotFoundError: No module named 'broken_floor_missing'"
            in done.stderr), done.stderr
    # An installed plug-in that is broken is loaded only when named: every other command still runs.
    done = subprocess.run([sys.executable, "-m", "sensorplan.cli", "run", *TASK, "--json"], capture_output=True,
                          text=True, env=env, timeout=120)
    assert done.returncode == 0, done.stderr


def test_too_many_plug_in_files_or_a_huge_module_name_is_refused_briefly(capsys, tmp_path):
    path = script(tmp_path, GOOD_MODULE + "MODULES = {'steady': Thermo}\n")
    code, _, err = run(capsys, "run", *TASK, *[a for _ in range(65) for a in ("--plugin", path)])
    assert code == 2 and "65 plug-in files; at most 64" in err
    code, _, err = run(capsys, "run", *TASK, "--module", "thermo=" + "y" * 100_000)
    assert code == 2 and "no module plug-in named" in err and len(err) < 1000
    code, _, err = run(capsys, "run", *TASK, "--module", "z" * 100_000)
    assert code == 2 and "has no module" in err and len(err) < 1000
    code, _, err = run(capsys, "run", *TASK, "--plugin", path, "--module", "thermo=steady", "--module", "thermo")
    assert code == 2 and "--module thermo is given twice" in err
    code, _, err = run(capsys, "check-module", "steady:thermo", *TASK, "--plugin", path, "--world", "nowhere")
    assert code == 2 and "no world plug-in named 'nowhere'" in err


def test_check_module_refuses_a_belief_in_the_state_rather_than_dropping_it(capsys):
    code, out, err = run(capsys, "check-module", "pinger:pinger", "--task", "door_traverser", "--world", "door-model",
                         "--state", "door_open=0.3")
    assert code == 2 and not out and "--state door_open: a belief in a world state" in err
