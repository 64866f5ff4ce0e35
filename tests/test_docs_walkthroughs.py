"""docs/write-a-module.md and docs/write-a-world.md run as written: their files are written out, their
commands run, and every line of output they show is in what the commands print."""

import re
import shlex
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
FILE = re.compile(r"<!-- file: (\S+) -->\n```python\n(.*?)```", re.S)
CONSOLE = re.compile(r"```console\n(.*?)```", re.S)


def _sessions(text: str) -> list[tuple[str, list[str]]]:
    """Each ``$ command`` of the console blocks, with the output lines shown under it."""
    out: list[tuple[str, list[str]]] = []
    for block in CONSOLE.findall(text):
        for line in block.splitlines():
            if line.startswith("$ "):
                out.append((line[2:], []))
            elif out and line.strip():
                out[-1][1].append(line)
    return out


@pytest.mark.slow
@pytest.mark.parametrize("doc", ["write-a-module.md", "write-a-world.md"])
def test_a_walkthrough_runs_as_written(doc, tmp_path):
    text = (ROOT / "docs" / doc).read_text()
    files = FILE.findall(text)
    assert files, "the walk-through shows its code as files"
    for name, code in files:
        (tmp_path / name).write_text(code)
    shutil.copytree(ROOT / "descriptions" / "library" / "factory", tmp_path / "descriptions" / "library" / "factory")
    sessions = _sessions(text)
    assert sessions and all(command.startswith("sensorplan ") for command, _ in sessions)
    for command, shown in sessions:
        words = shlex.split(command)[1:]
        argv = [w for word in words for w in (sorted(str(p.relative_to(tmp_path)) for p in tmp_path.glob(word))
                                              if "*" in word else [word])]
        done = subprocess.run([sys.executable, "-m", "sensorplan.cli", *argv], cwd=tmp_path, capture_output=True,
                              text=True, timeout=300)
        printed = (done.stdout + done.stderr).replace(f"{tmp_path}/", "")
        assert done.returncode == 0 and "Traceback" not in printed, (command, printed)
        for line in shown:
            assert line in printed, (command, line, printed)
