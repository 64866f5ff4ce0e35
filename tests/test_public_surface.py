"""Every package says what it offers in ``__all__``, and every name there is importable."""

import importlib
import subprocess
import sys

import pytest

PACKAGES = ["sensorplan.influence", "sensorplan.descriptions", "sensorplan.planner", "sensorplan.learning",
            "sensorplan.sim",
            "sensorplan.sim.modules", "sensorplan.sim.study", "sensorplan.cli"]


@pytest.mark.parametrize("name", PACKAGES)
def test_every_package_lists_its_public_names_and_each_resolves(name):
    package = importlib.import_module(name)
    assert package.__all__ and len(set(package.__all__)) == len(package.__all__)
    assert list(package.__all__) == sorted(package.__all__, key=str)
    for public in package.__all__:
        assert getattr(package, public) is not None


def test_the_lazy_influence_package_has_a_home_for_every_public_name():
    influence = importlib.import_module("sensorplan.influence")
    assert sorted(influence._WHERE) == influence.__all__


@pytest.mark.parametrize("name", ["sensorplan.influence", "sensorplan.descriptions", "sensorplan.planner",
                                  "sensorplan.learning", "sensorplan.sim", "sensorplan.sim.study", "sensorplan.cli", "sensorplan.cli.main"])
def test_importing_a_package_pulls_in_no_heavy_library(name):
    code = (f"import sys, {name}; "
            "print(' '.join(m for m in ('pgmpy', 'matplotlib', 'pybullet', 'networkx', 'pandas', 'dask', 'distributed', 'pyarrow', 'SALib') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == ""


@pytest.mark.parametrize("command", ["", "voi", "door", "run", "table72", "sweep", "sensitivity", "lookahead", "tree",
                                     "export", "study", "check", "check-module", "calibrate", "examples"])
def test_the_command_lines_help_loads_no_maths(command):
    argv = [command, "--help"] if command else ["--help"]
    code = ("import contextlib, io, sys\n"
            "from sensorplan.cli.main import main\n"
            "with contextlib.redirect_stdout(io.StringIO()):\n"
            f"    status = main({argv!r})\n"
            "print(status, ' '.join(m for m in ('numpy', 'lark', 'pgmpy', 'networkx', 'importlib.metadata') "
            "if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "0"  # importlib.metadata too: it is slow to import, and read only to find plug-ins
