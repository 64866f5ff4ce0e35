"""sensorplan study refuses bad flags with exit 2 before any work, naming the flag and what to give."""

import time

import pytest

from sensorplan.cli.main import main

GRID = ["--beta", "5,90", "--uncertainty", "small"]


def run(capsys, *argv):
    code = main(["study", *argv])
    out, err = capsys.readouterr()
    return code, out, err


@pytest.mark.parametrize("argv, message", [
    (["--beta", "200", "--uncertainty", "small"], "--beta '200': a door angle is between 0 and 180 degrees"),
    (["--beta", "five", "--uncertainty", "small"], "--beta 'five'"),
    (["--beta", "5,5", "--uncertainty", "small"], "a value is given twice"),
    (["--beta", "0:90:0", "--uncertainty", "small"], "--beta '0:90:0': expected START:STOP:STEP"),
    (["--beta", "nan", "--uncertainty", "small"], "not a finite number"),
    (["--beta", "5", "--uncertainty", "huge"], "--uncertainty 'huge'"),
    ([*GRID, "--perturb", "delta"], "--perturb 'delta': expected PARAM=LOW:HIGH"),
    ([*GRID, "--perturb", "delta=0.2:0.1"], "LOW must be below HIGH"),
    ([*GRID, "--perturb", "U(go, door_clsoed)=-60:30"], "is not a number of task 'door_traverser'; did you mean "
                                                        "U(go, door_closed)?"),
    ([*GRID, "--perturb", "pinger_sonars: P(shut | door_closed)=0.2:1.5"], "leaves the number's domain ([0, 1])"),
    ([*GRID, "--perturb", "delta=0:0.1"], "leaves the number's domain ((0, inf])"),
    ([*GRID, "--perturb", "cost(vehicle)=-1:2"], "leaves the number's domain"),
    ([*GRID, "--perturb", "delta=0.01:0.1", "--perturb", "delta=0.02:0.2"], "a parameter is named twice"),
    ([*GRID, "--perturb", "delta=0.01:0.1", "--samples", "10"], "--samples 10: Sobol' sampling wants a power of two"),
    ([*GRID, "--samples", "8"], "--samples: the Saltelli samples are of perturbed parameters"),
    ([*GRID, "--workers", "0"], "--workers 0: give 1 to 256 processes"),
    ([*GRID, "--scheduler", "localhost"], "--scheduler 'localhost': expected an address such as tcp://HOST:PORT"),
    ([*GRID, "--workers", "2", "--scheduler", "tcp://h:1"], "not allowed with argument"),
    (["--beta", "0:180:0.01", "--uncertainty", "0:100:0.01", "--runs", "100"], "episodes; at most 1000000"),
    ([*GRID, "--plot", "x.svg"], "--plot x.svg: the plot is a PNG"),
    ([*GRID, "--world", "mars"], "--world 'mars': the door study's worlds are model, sim and corridor"),
    ([*GRID, "--world", "smi"], "did you mean sim?"),
    ([*GRID, "--runs", "0"], "--runs"),
])
def test_bad_flags_are_usage_errors_naming_the_flag(capsys, tmp_path, argv, message):
    started = time.monotonic()
    code, out, err = run(capsys, *argv, "-o", str(tmp_path / "s"))
    assert code == 2 and message in err, err
    assert "Traceback" not in err and not out
    assert not (tmp_path / "s").exists()  # nothing was written
    assert time.monotonic() - started < 10


def test_an_output_that_is_a_file_or_under_a_missing_folder_is_refused(capsys, tmp_path):
    (tmp_path / "file").write_text("x")
    code, _, err = run(capsys, *GRID, "-o", str(tmp_path / "file"))
    assert code == 2 and "is not a folder" in err
    code, _, err = run(capsys, *GRID, "-o", str(tmp_path / "no" / "such"))
    assert code == 2 and "does not exist" in err


def test_a_folder_of_another_study_is_refused_and_left_as_it_was(capsys, tmp_path):
    folder = tmp_path / "s"
    assert main(["study", *GRID, "--workers", "1", "-o", str(folder)]) == 0
    capsys.readouterr()
    before = sorted(p.name for p in folder.iterdir())
    code, _, err = run(capsys, "--world", "sim", *GRID, "-o", str(folder))
    assert code == 2 and "holds another study (its world differs)" in err
    assert sorted(p.name for p in folder.iterdir()) == before


def test_an_unreachable_scheduler_is_a_usage_error_within_seconds(capsys, tmp_path):
    started = time.monotonic()
    code, _, err = run(capsys, *GRID, "--scheduler", "tcp://127.0.0.1:9", "-o", str(tmp_path / "s"))
    assert code == 2 and "--scheduler tcp://127.0.0.1:9: cannot reach the cluster" in err
    assert "Traceback" not in err and time.monotonic() - started < 30


def test_description_files_with_code_need_trust_and_other_tasks_are_refused(capsys, tmp_path):
    from sensorplan.descriptions.loader import library_files

    copies = []
    for p in library_files("door"):
        (tmp_path / p.name).write_text(p.read_text())
        copies.append(str(tmp_path / p.name))
    code, _, err = run(capsys, *copies, *GRID, "-o", str(tmp_path / "s"))
    assert code == 2 and "--trust" in err
    lottery = [str(p) for p in library_files("lottery")]
    code, _, err = run(capsys, *lottery, *GRID, "-o", str(tmp_path / "s"))
    assert code == 2 and "no task named 'door_traverser'" in err


def test_an_empty_output_folder_is_refused_not_taken_as_the_current_one(capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code, _, err = run(capsys, *GRID, "-o", "")
    assert code == 2 and "-o '': give the folder" in err
    assert not list(tmp_path.iterdir())


def test_a_dataset_inside_the_shipped_library_is_refused(capsys):
    from sensorplan.descriptions.code import library_root

    code, _, err = run(capsys, *GRID, "-o", str(library_root() / "door" / "study"))
    assert code == 2 and "is inside the shipped description library" in err
    assert not (library_root() / "door" / "study").exists()
