"""Hostile files and output paths: a name that would drive the terminal, a byte-order mark, UTF-16, an empty
output path and an output inside the installed package each get one clear verdict (exit 2, or read as meant),
and nothing is written where it must not be."""

import pytest

from sensorplan.cli.main import main
from sensorplan.cli.outputs import package_folders

SENSOR = '%% sensor "arm" { 1 "stime" }\n'


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    assert "Traceback" not in err
    return code, out, err


@pytest.mark.parametrize("name, char", [
    ("ar\x1b[31mm", "U+001B"),          # a terminal colour escape
    ("arm\x07", "U+0007"),              # the bell
    ("arm\u202egnp.exe", "U+202E"),     # a right-to-left override
    ("a\u200brm", "U+200B"),            # a zero-width space
])
def test_a_name_with_a_control_character_is_refused_at_its_place_and_printed_escaped(capsys, tmp_path, name, char):
    path = tmp_path / "s.desc"
    path.write_text(SENSOR.replace('"arm"', f'"{name}"'), encoding="utf-8")
    code, out, err = run(capsys, "check", str(path))
    assert code == 2 and out == ""
    assert f"{path}:1:11: the name " in err and f"holds the control character {char}" in err
    assert not any(c in err for c in name if not c.isprintable())


def test_a_utf8_byte_order_mark_is_read_past(capsys, tmp_path):
    path = tmp_path / "s.desc"
    path.write_bytes(b"\xef\xbb\xbf" + SENSOR.encode())
    assert run(capsys, "check", str(path))[:2] == (0, f"{path}: ok (1 sensor)\n")


@pytest.mark.parametrize("codec", ["utf-16", "utf-16-le", "utf-16-be"])
def test_utf16_text_is_refused_with_what_to_do(capsys, tmp_path, codec):
    path = tmp_path / "s.desc"
    data = SENSOR.encode(codec)
    if codec != "utf-16":  # the byte-order mark is what tells UTF-16; without it the bytes are not UTF-8
        data = ("\ufeff" + SENSOR).encode(codec)
    path.write_bytes(data)
    code, _, err = run(capsys, "check", str(path))
    assert code == 2 and err.strip() == f"{path}:1:1: the file is UTF-16 text; save it as UTF-8"


@pytest.mark.parametrize("argv, flag", [
    (["tree", "--task", "door_traverser", "-o"], "-o/--output"),
    (["export", "--task", "door_traverser", "--format", "bif", "-o"], "-o/--output"),
    (["door", "--beta", "90", "--uncertainty", "small", "--log"], "--log"),
    (["door", "--beta", "90", "--uncertainty", "small", "--world", "sim", "--snapshot"], "--snapshot"),
    (["sweep", "--task", "door_traverser", "--var", "uncertainty", "--range", "0:1:0.5", "--plot"], "--plot"),
])
@pytest.mark.parametrize("empty", ["", "   "])
def test_an_empty_output_path_is_a_usage_error_never_stdout(capsys, argv, flag, empty):
    code, out, err = run(capsys, *argv, empty)
    assert code == 2 and out == ""
    assert f"argument {flag}: give a file name, not an empty one" in err


def test_no_command_writes_into_the_installed_package(capsys):
    folders = package_folders()
    assert {f.name for f in folders} >= {"influence", "descriptions", "planner", "learning", "sim", "cli"}
    for folder in folders:
        target = folder / "overwritten.py"
        code, out, err = run(capsys, "export", "--task", "door_traverser", "--format", "bif", "-o", str(target))
        assert code == 2 and "is inside the installed sensorplan package; write somewhere else" in err
        assert not target.exists()
    target = folders[0] / "__init__.py"
    before = target.read_bytes()
    code, _, err = run(capsys, "door", "--beta", "90", "--uncertainty", "small", "--log", str(target))
    assert code == 2 and target.read_bytes() == before
