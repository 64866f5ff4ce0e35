"""Nothing is lost: outputs are checked first, replaced only when complete, and Ctrl-C stops at once."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from sensorplan.cli.errors import BadInput
from sensorplan.cli.main import main
from sensorplan.cli.outputs import open_output
from sensorplan.descriptions.code import library_root
from sensorplan.descriptions.loader import library_files

DOOR = ["--task", "door_traverser", "--state", "uncertainty=0.1", "--state", "heading_uncertainty=2"]


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def _unwritable(tmp_path):
    yield str(tmp_path), "is a directory"
    yield str(tmp_path / "missing" / "x.out"), "does not exist"
    if Path("/dev/full").exists():
        yield "/dev/full", "is not a regular file"
    yield "/proc/self/sensorplan.out", "cannot be written"


@pytest.mark.parametrize("argv", [
    ["tree", *DOOR, "--format", "json", "-o"],
    ["export", *DOOR, "--format", "xmlbif", "-o"],
    ["calibrate", "finder", "--runs", "2000", "-o"],
    ["door", "--beta", "90", "--uncertainty", "small", "--log"],
    ["sweep", *DOOR[:2], "--var", "uncertainty", "--range", "0:0.5:0.1", "--plot"],
])
def test_an_unwritable_output_is_refused_before_the_work_naming_the_path(tmp_path, capsys, argv):
    for path, why in _unwritable(tmp_path):
        if argv[-1] == "--plot" or argv[0] == "export":
            if path == "/dev/full":
                continue  # a plot's name ends in .png, an export's as its readers want
            target = path if Path(path).is_dir() else path + (".png" if argv[-1] == "--plot" else ".xml")
        else:
            target = path
        started = time.monotonic()
        code, out, err = run(capsys, *argv, target)
        assert code == 2, (target, err)
        assert target in err and "Traceback" not in err
        if argv[-1] != "--plot" or why != "is a directory":  # a folder given as a plot is refused as not a .png
            assert why in err, err
        assert time.monotonic() - started < 30  # the calibration never started


def test_the_shipped_library_cannot_be_written_into(capsys):
    target = library_root() / "door" / "log.desc"
    code, _, err = run(capsys, "door", "--beta", "90", "--uncertainty", "small", "--log", str(target))
    assert code == 2 and "inside the shipped description library" in err
    assert not target.exists()
    assert run(capsys, "check", *map(str, library_files("door")))[0] == 0


def test_a_failed_command_leaves_an_existing_log_as_it_was(tmp_path, capsys):
    log = tmp_path / "existing.jsonl"
    log.write_text('{"t": 0, "event": "old"}\n')
    code, _, _ = run(capsys, "door", "--beta", "90", "--uncertainty", "small", "--log", str(log),
                     "--camera", str(tmp_path / "nowhere" / "c.png"), "--world", "sim")
    assert code == 2
    assert log.read_text() == '{"t": 0, "event": "old"}\n'
    assert sorted(p.name for p in tmp_path.iterdir()) == ["existing.jsonl"]


def test_a_log_is_replaced_only_when_complete(tmp_path, capsys):
    log = tmp_path / "run.jsonl"
    log.write_text("old\n")
    assert run(capsys, "door", "--beta", "90", "--uncertainty", "small", "--log", str(log))[0] == 0
    lines = log.read_text().splitlines()
    assert lines[0].startswith('{"t": 0') and '"tec_done"' in lines[-2] and '"outcome"' in lines[-1]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.jsonl"]


def test_an_output_interrupted_or_failed_half_way_is_never_installed(tmp_path):
    target = tmp_path / "tree.json"
    target.write_text("the old tree")
    for failure in (RuntimeError("disk on fire"), KeyboardInterrupt()):
        with pytest.raises(type(failure)):
            with open_output("-o", target) as temporary:
                temporary.write_text("half a tr")
                raise failure
        assert target.read_text() == "the old tree"
        assert sorted(p.name for p in tmp_path.iterdir()) == ["tree.json"]
    with open_output("-o", target) as temporary:
        temporary.write_text("the new tree")
    assert target.read_text() == "the new tree"


def test_open_output_refuses_with_the_flag_named(tmp_path):
    with pytest.raises(BadInput, match=r"^--plot .*: is a directory"):
        with open_output("--plot", tmp_path):
            pass


def _interrupt(argv, after, tmp_path):
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    process = subprocess.Popen([sys.executable, "-m", "sensorplan.cli", *argv], stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, text=True, env=env, cwd=tmp_path)
    time.sleep(after)
    assert process.poll() is None, "the command ended before it could be interrupted"
    sent = time.monotonic()
    process.send_signal(signal.SIGINT)
    out, err = process.communicate(timeout=30)
    return process.returncode, out, err, time.monotonic() - sent


@pytest.mark.slow
def test_ctrl_c_stops_a_model_world_command_at_once(tmp_path):
    code, out, err, took = _interrupt(["table72", "--runs", "100000"], 2.0, tmp_path)
    assert code == 130 and err.endswith("interrupted\n") and "Traceback" not in err
    assert took < 5.0


@pytest.mark.slow
def test_ctrl_c_stops_a_command_once_pybullet_is_connected(tmp_path):
    code, out, err, took = _interrupt(["calibrate", "finder", "--runs", "2000", "-o", "cal.desc"], 5.0, tmp_path)
    assert code == 130 and err.endswith("interrupted\n") and "Traceback" not in err
    assert took < 5.0
    assert not list(tmp_path.iterdir())  # no half-written description, no temporary file
