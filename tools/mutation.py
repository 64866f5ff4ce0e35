"""Mutation testing of ``influence/`` and ``planner/grants.py`` with mutmut (docs/mutation.md).

    python tools/mutation.py [--max-children N] [--results]

mutmut imports the mutated code from the folder it runs in, under the names the
tests import.  The repository's folders are the subpackages of ``sensorplan``
only once installed, so this stages a copy laid out as the installed package
(``build/mutation/sensorplan/influence``, ...) with the tests beside it, and runs
mutmut there on the quick tests of ``tests/influence``, ``tests/planner`` and
``tests/descriptions``.  Left out: the slow, whole-process tests, and the four
sweeps over hundreds of random tasks (engines against each other and pyAgrum, the
sensitivity's fine scan, the lookahead against the planner), which would test
every surviving mutant for minutes; the smaller tests of the same properties stay.
``--results`` prints the survivors of the last run and the score.
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
STAGE = ROOT / "build" / "mutation"
PACKAGES = ("influence", "descriptions", "planner", "learning", "sim", "cli")

CONFIG = """\
[tool.mutmut]
source_paths = ["sensorplan/influence", "sensorplan/planner/grants.py"]
also_copy = ["sensorplan", "tests"]
pytest_add_cli_args = ["-p", "no:xdist", "-p", "no:cacheprovider", "-q", "-m", "not slow", "-x", "-k",
                       "not 300_random and not pyagrum_gives and not fine_scan and not 100_random"]
pytest_add_cli_args_test_selection = ["tests/influence", "tests/planner", "tests/descriptions"]

[tool.pytest.ini_options]
pythonpath = ["tests"]
addopts = "--import-mode=importlib"
markers = ["slow: takes seconds"]
filterwarnings = ["ignore::FutureWarning", "ignore::DeprecationWarning"]
"""


def stage() -> None:
    """A fresh copy of the package and its tests, laid out as installed."""
    if STAGE.exists():
        shutil.rmtree(STAGE)
    package = STAGE / "sensorplan"
    package.mkdir(parents=True)
    (package / "__init__.py").write_text('"""sensorplan, staged for mutation testing."""\n')
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc")
    for name in PACKAGES:
        shutil.copytree(ROOT / name, package / name, ignore=ignore)
    shutil.copytree(ROOT / "tests", STAGE / "tests", ignore=ignore)
    (STAGE / "pyproject.toml").write_text(CONFIG)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--max-children", type=int, default=2, help="mutants tested at once")
    parser.add_argument("--results", action="store_true", help="print the last run's survivors and score")
    args = parser.parse_args()
    if not args.results:
        stage()
        done = subprocess.run([sys.executable, "-m", "mutmut", "run", "--max-children", str(args.max_children)],
                              cwd=STAGE, check=False)
        if done.returncode:
            return done.returncode
    results = subprocess.run([sys.executable, "-m", "mutmut", "results", "--all", "true"], cwd=STAGE,
                             capture_output=True, text=True, check=False)
    lines = [line.strip() for line in results.stdout.splitlines() if ":" in line]
    states: dict[str, int] = {}
    for line in lines:
        state = line.rsplit(":", 1)[1].strip()
        states[state] = states.get(state, 0) + 1
    killed = states.get("killed", 0)
    total = sum(states.values())
    for line in lines:
        if line.endswith("survived"):
            print(line)
    print(", ".join(f"{n} {s}" for s, n in sorted(states.items())))
    if total:
        print(f"mutation score: {killed} of {total} killed ({100 * killed / total:.1f} %)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
