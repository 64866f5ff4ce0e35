"""sensorplan study --task: any task in its model world on Dask, resumed, summed up beside lookahead, and its
bad input refused before any work."""

import json
import time

import pyarrow.dataset as ds
import pytest

from sensorplan.cli.main import main
from sensorplan.descriptions.loader import library_files

FACTORY = [str(p) for p in library_files("factory")]
LOTTERY = [str(p) for p in library_files("lottery")]
TASK = [*FACTORY, "--task", "inspect_machine"]


def run(capsys, *argv):
    code = main(["study", *argv])
    out, err = capsys.readouterr()
    return code, out, err


@pytest.mark.slow
def test_a_task_study_on_two_workers_keeps_its_rows_resumes_and_sums_up_beside_lookahead(capsys, tmp_path):
    folder = tmp_path / "s"
    code, out, err = run(capsys, *TASK, "--runs", "300", "--seed", "1200000", "--workers", "2", "-o", str(folder),
                         "--json")
    assert code == 0, err
    doc = json.loads(out)
    assert (doc["task"], doc["world"], doc["episodes"], doc["ran"], doc["kept_before"]) == (
        "inspect_machine", "model", 300, 300, 0)
    table = ds.dataset(str(folder), format="parquet").to_table()
    assert table.column_names == ["seed", "truth", "actions", "actuator_action", "utility", "sensing_cost", "delta",
                                  "clairvoyant_utility", "right", "sensing_time", "wall_time", "reports"]
    assert table.num_rows == 300 and sorted(table.column("seed").to_pylist()) == list(range(1200000, 1200300))
    summary = doc["summary"]
    net = [u - d * c for u, d, c in zip(*(table.column(n).to_pylist() for n in ("utility", "delta",
                                                                               "sensing_cost")))]
    assert summary["mean_net_value"] == pytest.approx(sum(net) / len(net))
    assert summary["lookahead"]["myopic"] == pytest.approx(72.036)
    low, high = summary["ci_95"]
    assert summary["lookahead"]["myopic_inside"] == (low <= 72.036 <= high)
    # The same command again runs nothing; more runs run only the new ones.
    code, out, _ = run(capsys, *TASK, "--runs", "300", "--seed", "1200000", "--workers", "1", "-o", str(folder),
                       "--json")
    assert code == 0 and json.loads(out)["ran"] == 0
    code, out, _ = run(capsys, *TASK, "--runs", "310", "--seed", "1200000", "--workers", "1", "-o", str(folder))
    assert code == 0 and "310 episodes (10 run now, 300 kept before)" in out
    assert "lookahead from the task's start (horizon 3): myopic 72.036" in out


def test_a_task_study_with_a_truth_and_a_perturbation_says_what_it_compares_and_draws_its_plot(capsys, tmp_path):
    code, out, err = run(capsys, *TASK, "--truth", "machine=machine_broken", "--runs", "4", "--workers", "1",
                         "--perturb", "U(run, machine_broken)=-300:0", "--samples", "2", "-o", str(tmp_path / "s"),
                         "--plot", str(tmp_path / "p.png"))
    assert code == 0, err
    assert "truth: machine=machine_broken, the rest drawn" in out
    assert "lookahead: not compared: the truth is fixed (--truth)" in out
    assert "Sobol' indices over 6 Saltelli points (K = 2)" in out and "S1 net_value" in out
    assert (tmp_path / "p.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    rows = ds.dataset(str(tmp_path / "s"), format="parquet").to_table()
    assert set(rows.column("truth").to_pylist()) == {"machine=machine_broken"}
    # With one parameter a Saltelli sample's AB points are its B points: 4 distinct points of 4 runs.
    assert rows.column_names[-1] == "U(run, machine_broken)" and rows.num_rows == 16


def test_a_folder_of_another_task_study_or_of_the_door_is_refused_naming_what_differs(capsys, tmp_path):
    folder = tmp_path / "s"
    assert run(capsys, *TASK, "--runs", "2", "--workers", "1", "-o", str(folder))[0] == 0
    code, _, err = run(capsys, *TASK, "--truth", "machine=machine_ok", "--runs", "2", "--workers", "1",
                       "-o", str(folder))
    assert code == 2 and "holds another study (its truth differs)" in err
    code, _, err = run(capsys, "--beta", "5", "--uncertainty", "small", "--workers", "1", "-o", str(folder))
    assert code == 2 and "holds another study (its files and task and requests and truth and state differ)" in err


@pytest.mark.parametrize("argv, message", [
    ([*TASK, "--beta", "5"], "--beta: is the door study's; a study of task 'inspect_machine' takes --truth"),
    ([*TASK, "--world", "sim"], "--world sim: the pybullet world is the door's"),
    (["--truth", "machine=machine_ok", "--beta", "5", "--uncertainty", "small"], "--truth: is for a study of a task"),
    (["--beta", "5"], "the door study needs --uncertainty (e.g. --beta 5,90 --uncertainty small), or give --task"),
    ([], "the door study needs --beta and --uncertainty"),
    ([*TASK, "--truth", "machien=machine_ok"], "has no variable 'machien'; did you mean machine?"),
    ([*TASK, "--truth", "machine=machine_brokn"], "'machine_brokn' is not a state of machine; did you mean "
                                                 "machine_broken?"),
    ([*TASK, "--truth", "machine"], "expected VAR=STATE"),
    ([*TASK, "--request", "thermo:arm=1+thermometr=2"], "thermometr"),
    ([*TASK, "--request", "thremo:arm=1"], "no mmodel named 'thremo'"),
    ([*TASK, "--state", "machine_ok=0.5"], "--state machine_ok: a belief in a world state"),
    ([*TASK, "--perturb", "U(run, machine_brokn)=-300:0"], "did you mean U(run, machine_broken)?"),
    ([*FACTORY, "--task", "inspect_machien"], "no task named 'inspect_machien'"),
    ([*TASK, "--runs", "1000001"], "--runs"),
    ([*TASK, "--request", "thermo:arm=1e400"], "not a finite number"),
    ([*TASK, "--truth", "x" * 100_000 + "=y"], "has no variable"),
])
def test_bad_task_study_flags_are_usage_errors_before_any_work(capsys, tmp_path, argv, message):
    started = time.monotonic()
    code, out, err = run(capsys, *argv, "-o", str(tmp_path / "s"))
    assert code == 2 and message in err, err
    assert "Traceback" not in err and not out and len(err) < 2000
    assert not (tmp_path / "s").exists()
    assert time.monotonic() - started < 10


def test_a_truth_the_priors_rule_out_is_refused_before_a_cluster_starts(capsys, tmp_path):
    files = []
    for path in library_files("lottery"):
        text = path.read_text().replace('P( mood_good ) = "0.7"', 'P( mood_good ) = "1.0"')
        files.append(str(tmp_path / path.name))
        (tmp_path / path.name).write_text(text.replace('P( mood_bad )  = "0.3"', 'P( mood_bad )  = "0.0"'))
    code, _, err = run(capsys, *files, "--task", "lottery", "--truth", "mood=mood_bad", "-o", str(tmp_path / "s"))
    assert code == 2 and "--truth: the task's priors give the truth mood=mood_bad probability 0" in err
    assert not (tmp_path / "s").exists()
