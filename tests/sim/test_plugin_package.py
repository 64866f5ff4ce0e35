"""A package of its own (tests/plugins/factory_floor) adds a world and a module through entry points, and
``run``, ``study`` and ``check-module`` use them once it is installed, with no file of sensorplan naming it:
new worlds and modules are added without changing the system (ch. 7-8)."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pyarrow.dataset as ds
import pytest

from sensorplan.descriptions.loader import library_files

ROOT = Path(__file__).resolve().parents[2]
PACKAGE = ROOT / "tests" / "plugins" / "factory_floor"
FACTORY = [str(p) for p in library_files("factory")]
TASK = [*FACTORY, "--task", "inspect_machine"]
#: What the package is called, and what it declares: names no other file may use.
ITS_NAMES = ("factory_floor", "factory-floor", "wearing_machine", "careful_thermo", "WearingMachine", "CarefulThermo")


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    """The package pip-installed into a folder of its own, and an environment that sees it."""
    import shutil

    target, source = tmp_path_factory.mktemp("site"), tmp_path_factory.mktemp("source") / "factory_floor"
    shutil.copytree(PACKAGE, source, ignore=shutil.ignore_patterns("__pycache__", "*.egg-info", "build"))
    subprocess.run([sys.executable, "-m", "pip", "install", "--quiet", "--no-deps", "--target", str(target),
                    str(source)], check=True, capture_output=True, timeout=300)
    return {**os.environ, "PYTHONPATH": os.pathsep.join([str(target), os.environ.get("PYTHONPATH", "")])}


def sensorplan(env, *argv):
    done = subprocess.run([sys.executable, "-m", "sensorplan.cli", *argv], capture_output=True, text=True, env=env,
                          timeout=300)
    assert "Traceback" not in done.stderr, done.stderr
    return done


@pytest.mark.slow
def test_run_uses_the_installed_world_and_module_by_name(installed):
    done = sensorplan(installed, "run", *TASK, "--world", "wearing_machine", "--module", "thermo=careful_thermo",
                      "--seed", "4", "--json")
    assert done.returncode == 0, done.stderr
    doc = json.loads(done.stdout)
    assert doc["truth"] == {"machine": "machine_broken"} and doc["actuator_action"] in ("service", "replace")
    # The careful thermometer asks for twice its model's time when it is granted.
    asked = [r for c in doc["cycles"] for r in c["requests"] if r["module"] == "thermo"]
    assert asked and all(r["sensors"] == {"arm": 2.0, "thermometer": 4.0} for r in asked)


@pytest.mark.slow
def test_check_module_passes_the_installed_module_in_either_world(installed):
    for world in ("model", "wearing_machine"):
        done = sensorplan(installed, "check-module", "careful_thermo:thermo", *TASK, "--world", world, "--json")
        assert done.returncode == 0, done.stderr
        doc = json.loads(done.stdout)
        assert doc["conforms"] and doc["source"].startswith("entry point sensorplan.modules: careful_thermo")


@pytest.mark.slow
def test_a_study_runs_in_the_installed_world_on_dask_workers(installed, tmp_path):
    done = sensorplan(installed, "study", *TASK, "--world", "wearing_machine", "--module", "thermo=careful_thermo",
                      "--runs", "60", "--workers", "2", "-o", str(tmp_path / "s"), "--json")
    assert done.returncode == 0, done.stderr
    doc = json.loads(done.stdout)
    assert doc["world"] == "wearing_machine" and doc["ran"] == 60
    rows = ds.dataset(str(tmp_path / "s"), format="parquet").to_table().to_pylist()
    assert len(rows) == 60 and all(r["utility"] <= r["clairvoyant_utility"] for r in rows)
    meta = json.loads((tmp_path / "s" / "_study.json").read_text())
    assert meta["world"] == "wearing_machine" and meta["modules"] == {"thermo": "careful_thermo"}


def test_without_the_package_its_names_are_unknown_with_a_hint(tmp_path):
    done = sensorplan(dict(os.environ), "run", *TASK, "--world", "wearing_machine")
    assert done.returncode == 2 and "no world plug-in named 'wearing_machine'" in done.stderr


def test_adding_the_package_changes_no_file_of_the_system():
    """The diff of adding the package is the package and this test: nothing else names it."""
    tracked = subprocess.run(["git", "ls-files"], cwd=ROOT, capture_output=True, text=True, check=True).stdout.split()
    if not tracked:
        pytest.skip("not a git checkout")
    mine = {str(Path(__file__).resolve().relative_to(ROOT))}
    naming = []
    for name in tracked:
        path = ROOT / name
        if name.startswith("tests/plugins/factory_floor/") or name in mine or not path.is_file():
            continue
        try:
            text = path.read_text(encoding="utf-8")
        except (UnicodeDecodeError, OSError):
            continue
        naming += [f"{name}: {word}" for word in ITS_NAMES if word in text]
    assert naming == []
    assert {Path(n).name for n in tracked if n.startswith("tests/plugins/factory_floor/")} == {
        "pyproject.toml", "__init__.py", "world.py", "modules.py"}
