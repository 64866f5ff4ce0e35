"""Every docstring example of the installed package runs as a doctest and gives what it shows."""

import doctest
import importlib
import io
import pkgutil

import pytest

PACKAGES = ("influence", "descriptions", "planner", "learning", "sim", "cli")


def modules():
    names = []
    for package in PACKAGES:
        root = importlib.import_module(f"sensorplan.{package}")
        names.append(root.__name__)
        names += [m.name for m in pkgutil.walk_packages(root.__path__, prefix=f"{root.__name__}.")
                  if not m.name.endswith(".__main__")]  # importing it runs the command line
    return sorted(names)


MODULES = modules()


ENTRY_POINTS = [
    "descriptions.loader.load", "descriptions.loader.load_library", "descriptions.parser.parse_text",
    "descriptions.compile.compile_task", "influence.engines.assess", "influence.engines.valuation",
    "influence.engines.evpi", "influence.solver.solve", "influence.trees.fold_back", "influence.trees.decision_tree",
    "influence.trees.myopic_tree", "planner.grants.grant_round", "planner.voi.value_of_information",
    "planner.sweeps.sweep", "planner.control.TaskControl", "planner.conformance.check_module",
    "sim.door.door_episode", "sim.door.run_door", "sim.door.table72", "sim.worlds.open_world",
    "planner.sensitivity.one_way", "influence.engines.together_evsi", "descriptions.compile.take_report",
    "influence.engines.register", "influence.lookahead.optimal_plan",
]


@pytest.mark.parametrize("path", ENTRY_POINTS)
def test_each_public_entry_point_has_a_numpydoc_examples_section(path):
    module, name = f"sensorplan.{path}".rsplit(".", 1)
    doc = getattr(importlib.import_module(module), name).__doc__ or ""
    assert "\n    Examples\n    --------\n" in doc
    assert ">>> " in doc.split("Examples", 1)[1]


@pytest.mark.parametrize("name", MODULES)
def test_the_examples_of_each_module_hold(name):
    module = importlib.import_module(name)
    out = io.StringIO()
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    for test in doctest.DocTestFinder().find(module):
        runner.run(test, out=out.write)
    assert runner.failures == 0, out.getvalue()
