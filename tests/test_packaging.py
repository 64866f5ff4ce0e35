"""The distribution: one import name, nothing generic at the top of site-packages."""

import os
import re
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SUBPACKAGES = ("influence", "descriptions", "planner", "learning", "sim", "cli")


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("wheel")
    # Build from a clean copy: an editable install's egg-info would list files the
    # packaging itself forgets.
    source = tmp_path_factory.mktemp("source") / "sensorplan"
    shutil.copytree(ROOT, source, ignore=shutil.ignore_patterns(
        ".git", ".venv*", "build", "*.egg-info", "__pycache__", ".pytest_cache", ".hypothesis"))
    done = subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "--quiet", "-w", str(out), str(source)],
        capture_output=True, text=True, timeout=600,
    )
    if done.returncode != 0:
        pytest.fail(f"building the wheel failed:\n{done.stderr[-3000:]}")
    return next(out.glob("sensorplan-*.whl"))


@pytest.mark.slow
def test_wheel_installs_only_the_sensorplan_package(wheel):
    names = zipfile.ZipFile(wheel).namelist()
    tops = {n.split("/")[0] for n in names}
    assert {t for t in tops if not t.endswith(".dist-info")} == {"sensorplan"}
    for sub in SUBPACKAGES:
        assert f"sensorplan/{sub}/__init__.py" in names
    # every Python module of the source tree is in the wheel
    for sub in SUBPACKAGES:
        for source in (ROOT / sub).rglob("*.py"):
            assert f"sensorplan/{source.relative_to(ROOT).as_posix()}" in names, source
    entry_points = next(n for n in names if n.endswith("entry_points.txt"))
    assert "sensorplan = sensorplan.cli.console:run" in zipfile.ZipFile(wheel).read(entry_points).decode()


@pytest.mark.slow
def test_wheel_imports_under_one_name(wheel, tmp_path):
    zipfile.ZipFile(wheel).extractall(tmp_path)
    code = "import sensorplan.influence, sensorplan.cli.main as m; print(sensorplan.influence.__file__)"
    env = {**os.environ, "PYTHONPATH": str(tmp_path)}
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip().startswith(str(tmp_path))


def test_readme_quick_start_is_two_commands_and_ci_runs_the_second():
    readme = (ROOT / "README.md").read_text()
    section = readme.split("## Quick start", 1)[1].split("\n## ", 1)[0]
    commands = re.findall(r"```(?:sh|bash|console)?\n(.*?)```", section, flags=re.S)
    lines = [line for block in commands for line in block.strip().splitlines()]
    assert len(lines) == 2
    install_and_run, install_and_test = lines
    assert "sensorplan " in install_and_run
    assert "[test]" in install_and_test and "pytest" in install_and_test
    assert install_and_test in (ROOT / ".ci" / "run").read_text()
