"""Nothing a user typed or a file is named reaches the terminal as a control sequence: every message escapes
control and format characters (ESC, BEL, a bidirectional override), in usage errors, bad input and file
problems alike."""

import pytest

from sensorplan.cli.errors import printable
from sensorplan.descriptions.loader import library_files
from support.cli import run_cli

LOTTERY = [str(p) for p in library_files("lottery")]
NASTY = "\x1b[31m\x1b]0;owned\x07\u202e"


@pytest.mark.parametrize("argv", [
    ["voi", *LOTTERY, "--task", NASTY],
    ["voi", *LOTTERY, "--task", "lottery", "--request", f"perfect:ph{NASTY}one=1"],
    ["voi", *LOTTERY, "--task", "lottery", "--state", f"{NASTY}=1"],
    ["run", *LOTTERY, "--task", "lottery", "--truth", f"mood={NASTY}"],
    ["study", *LOTTERY, "--task", "lottery", "--runs", "1", "-o", f"/tmp/{NASTY}/x"],
    ["study", *LOTTERY, "--task", "lottery", "--scheduler", f"tcp://{NASTY}:1", "-o", "/tmp/x"],
    ["voi", *LOTTERY, "--task", "lottery", f"--taks{NASTY}"],
    ["voi", *LOTTERY, "--task", "lottery", "--engine", NASTY],
    ["check", f"/tmp/{NASTY}.desc"],
    ["run", *LOTTERY, "--task", "lottery", "--plugin", f"/tmp/{NASTY}.py"],
])
def test_a_control_sequence_in_what_was_given_is_escaped_in_the_message(capsys, argv):
    code, out, err = run_cli(capsys, *argv)
    assert code == 2 and err
    assert not any(c in err + out for c in "\x1b\x07\u202e"), err
    assert "\\x1b" in err


def test_printable_leaves_text_and_layout_alone():
    assert printable("a line\n\tand another: é, ü, 1/3") == "a line\n\tand another: é, ü, 1/3"
    assert printable("\x00\x1b\x7f\u200b\U000e0001") == "\\x00\\x1b\\x7f\\u200b\\U000e0001"
