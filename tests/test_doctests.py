"""Every docstring example of the installed package runs as a doctest and gives what it shows."""

import doctest
import importlib
import io
import pkgutil

import pytest

PACKAGES = ("influence", "descriptions", "planner", "sim", "cli")


def modules():
    names = []
    for package in PACKAGES:
        root = importlib.import_module(f"sensorplan.{package}")
        names.append(root.__name__)
        names += [m.name for m in pkgutil.walk_packages(root.__path__, prefix=f"{root.__name__}.")
                  if not m.name.endswith(".__main__")]  # importing it runs the command line
    return sorted(names)


MODULES = modules()


def test_the_public_entry_points_have_examples():
    with_examples = [name for name in MODULES
                     if any(t.examples for t in doctest.DocTestFinder().find(importlib.import_module(name)))]
    assert len(with_examples) >= 20, with_examples


@pytest.mark.parametrize("name", MODULES)
def test_the_examples_of_each_module_hold(name):
    module = importlib.import_module(name)
    out = io.StringIO()
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    for test in doctest.DocTestFinder().find(module):
        runner.run(test, out=out.write)
    assert runner.failures == 0, out.getvalue()
