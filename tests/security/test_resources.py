"""Nothing hangs and nothing eats the machine: limits on files, expressions and messages."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

from sensorplan.cli.main import main
from sensorplan.descriptions.errors import DescriptionError
from sensorplan.descriptions.limits import MAX_EXPRESSION_CHARS, MAX_EXPRESSION_DEPTH, MAX_FILE_BYTES
from sensorplan.descriptions.loader import load
from support.large_sets import many_models, many_states


def _sensor(tmp_path: Path, cost: str, declare: str = "") -> Path:
    path = tmp_path / "s.desc"
    path.write_text(f'{declare}%%\nsensor "s" {{ 1 "{cost}" }}\n')
    return path


def _check(capsys, *paths) -> tuple[int, str]:
    code = main(["check", *map(str, paths)])
    return code, capsys.readouterr().err


@pytest.mark.parametrize("cost", [
    "floor(9)**floor(9)**floor(9)",
    "(True+True)**round(1e10)",
    "ceil(2.5)**ceil(2.5)**ceil(2.5)**ceil(2.5)**ceil(2.5)",
    "((1<2)+(1<2))**((1<2)+(1<2))**((1<2)+(1<2))**((1<2)+(1<2))**((1<2)+(1<2))**((1<2)+(1<2))",
    "abs(-2)**abs(-2)**abs(-2)**abs(-2)**abs(-2)**abs(-2)",
    "((not 0) + (not 0))**99999999999",
])
def test_integer_towers_overflow_at_their_place_at_once(tmp_path, capsys, cost):
    code, err = _check(capsys, _sensor(tmp_path, cost))
    assert code == 2
    assert err.startswith(f"{tmp_path / 's.desc'}:2:17: evaluating ")
    assert "OverflowError" in err


@pytest.mark.parametrize("source, value", [
    ("round(2.567, 2)", 2.57), ("floor(2.5)", 2.0), ("ceil(2.5)", 3.0), ("(1 < 2) + (2 < 3)", 2.0),
    ("not 0", 1.0), ("True + True", 2.0), ("abs(-3)", 3.0), ("max(1, 2)", 2.0),
])
def test_every_value_is_a_float(source, value):
    from sensorplan.descriptions.expressions import compile_expression
    from sensorplan.descriptions.model import Expression, Location

    result = compile_expression(Expression(source, Location("f.desc", 1, 1))).evaluate({})
    assert type(result) is float and result == value


@pytest.mark.parametrize("cost, message", [
    ("-" * 1000 + "1", f"nested more than {MAX_EXPRESSION_DEPTH} levels deep"),
    ("abs(" * 70 + "1" + ")" * 70, "nested"),
    ("1+" * 5000 + "1", f"is 10001 characters long; at most {MAX_EXPRESSION_CHARS} are allowed"),
    ("not " * 100000 + "1", "is 400001 characters long"),
    ("1+" * 2000 + "1", f"nested more than {MAX_EXPRESSION_DEPTH} levels deep"),
    ("not " * 1000 + "1", "nested"),
])
def test_deep_or_long_expressions_are_refused_with_their_place(tmp_path, capsys, cost, message):
    code, err = _check(capsys, _sensor(tmp_path, cost))
    assert code == 2, err
    assert err.startswith(f"{tmp_path / 's.desc'}:2:")
    assert message in err and "Traceback" not in err and len(err) < 500


def test_a_message_never_embeds_a_huge_value(tmp_path, capsys):
    code, err = _check(capsys, _sensor(tmp_path, "L1 * round(1e8)", "%r L1\n"))
    assert code == 2 and len(err) < 400
    code, err = _check(capsys, _sensor(tmp_path, "x" * 4000 + " +"))
    assert code == 2 and len(err) < 400 and "(4002 characters)" in err


def test_a_file_over_the_size_limit_is_refused_before_it_is_read(tmp_path, capsys):
    big = tmp_path / "big.desc"
    with open(big, "wb") as f:
        f.truncate(MAX_FILE_BYTES + 1)  # sparse: nothing to read in
    code, err = _check(capsys, big)
    assert code == 2
    assert err == f"{big}: is {MAX_FILE_BYTES + 1} bytes; description files are limited to {MAX_FILE_BYTES} bytes (16 MiB)\n"


def test_a_fifo_is_refused_without_waiting_for_a_writer(tmp_path, capsys):
    fifo = tmp_path / "pipe.desc"
    os.mkfifo(fifo)
    code, err = _check(capsys, fifo)
    assert code == 2 and err == f"{fifo}: is a FIFO (named pipe); expected a regular description file\n"


@pytest.mark.parametrize("device", ["/dev/zero", "/dev/null", "/dev/urandom"])
def test_devices_are_refused_not_read(capsys, device):
    if not Path(device).exists():
        pytest.skip(f"{device} is not on this machine")
    code, err = _check(capsys, device)
    assert code == 2 and err == f"{device}: is a device; expected a regular description file\n"


def test_a_proc_file_is_read_within_the_limit(capsys):
    code, err = _check(capsys, "/proc/self/status")
    assert code == 2 and err.startswith("/proc/self/status:1:")


def test_many_problems_are_listed_up_to_a_limit(tmp_path):
    lines = "".join(f'sensor "s{i}" {{ 0 "stime" }}\n' for i in range(500))
    path = tmp_path / "many.desc"
    path.write_text("%%\n" + lines)
    with pytest.raises(DescriptionError) as info:
        load([path])
    assert len(info.value.problems) == 500
    text = str(info.value).splitlines()
    assert len(text) == 101 and text[-1] == "... and 400 more problems"


def _check_in_a_process(paths, timeout=60.0):
    return subprocess.run([sys.executable, "-m", "sensorplan.cli", "check", *map(str, paths)],
                          capture_output=True, text=True, timeout=timeout)


def test_ten_thousand_states_check_in_linear_time(tmp_path):
    done = _check_in_a_process(many_states(tmp_path, 10_000))
    assert done.returncode == 0, done.stderr
    assert "task t: variables z = {z0, z1" in done.stdout


def test_three_thousand_models_of_their_own_variables_check_in_linear_time(tmp_path):
    done = _check_in_a_process(many_models(tmp_path, 3_000))
    assert done.returncode == 0, done.stderr
    assert done.stdout.count("v2999 = {v2999_a, v2999_b}") == 1
