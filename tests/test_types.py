"""The package type-checks clean under mypy, as installed under its one import name."""

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("influence", "descriptions", "planner", "learning", "sim", "cli")


@pytest.mark.slow
def test_mypy_finds_no_errors_in_the_package(tmp_path):
    # The repository's folders are the subpackages of ``sensorplan``; mypy is shown them under that name.
    package = tmp_path / "sensorplan"
    package.mkdir()
    for name in PACKAGES:
        (package / name).symlink_to(ROOT / name, target_is_directory=True)
    result = subprocess.run([sys.executable, "-m", "mypy", "--config-file", str(ROOT / "pyproject.toml"),
                             "--cache-dir", str(tmp_path / "cache"), "-p", "sensorplan"],
                            capture_output=True, text=True, env={"MYPYPATH": str(tmp_path), "PATH": ""},
                            cwd=tmp_path, timeout=600)
    assert result.returncode == 0, result.stdout + result.stderr
    assert "Success: no issues found" in result.stdout
