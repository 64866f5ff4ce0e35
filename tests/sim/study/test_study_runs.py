"""sensorplan study end to end: on a 2-worker LocalCluster and an existing cluster, killed and resumed,
interrupted with Ctrl-C, the same rows for any number of workers, and Sobol' indices that find the
parameter that decides the outcome."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pyarrow.dataset as ds
import pytest

from sensorplan.cli.main import main
from sensorplan.sim.door import UNCERTAINTY, run_door

COLUMNS = ["beta", "uncertainty", "seed", "actions", "actuator_action", "right", "sensing_time", "wall_time",
           "final_error", "truth", "utility", "reports"]
SENSORPLAN = [sys.executable, "-m", "sensorplan.cli"]


def study(capsys, *argv):
    code = main(["study", *argv, "--json"])
    out, err = capsys.readouterr()
    assert code == 0, err
    return json.loads(out), err


def rows(folder, drop=("wall_time",)):
    table = ds.dataset(str(folder), format="parquet").to_table()
    return sorted(tuple((k, json.dumps(v, sort_keys=True) if k == "reports" else v) for k, v in r.items()
                        if k not in drop) for r in table.to_pylist())


def test_a_small_study_on_a_two_worker_local_cluster_keeps_one_row_per_episode(capsys, tmp_path):
    doc, err = study(capsys, "--beta", "5,90", "--uncertainty", "small,large", "--runs", "3", "--seed", "7",
                     "--workers", "2", "-o", str(tmp_path / "s"))
    assert doc["episodes"] == doc["ran"] == 12 and doc["kept_before"] == 0
    table = ds.dataset(str(tmp_path / "s"), format="parquet").to_table()
    assert table.column_names == COLUMNS and table.num_rows == 12
    assert sorted(set(table.column("seed").to_pylist())) == [7, 8, 9]
    assert "12/12 episodes" in err and "/s" in err and "left" in err
    # Each cell's summary is what the door scenario gives for those seeds, run one by one here.
    for cell in doc["cells"]:
        runs = [run_door(cell["beta"], cell["uncertainty"], "model", 7 + k) for k in range(3)]
        right = sum(r.result.actuator_action == ("go" if cell["beta"] >= 60 else "abort") for r in runs)
        assert cell["right"] == right and cell["episodes"] == 3
        assert cell["sequence"] == runs[0].result.actions or cell["sequence_frequency"] < 1


def test_running_the_same_study_again_runs_nothing_and_a_bigger_one_only_the_new_episodes(capsys, tmp_path):
    folder = str(tmp_path / "s")
    study(capsys, "--beta", "5", "--uncertainty", "small", "--runs", "2", "--workers", "1", "-o", folder)
    again, _ = study(capsys, "--beta", "5", "--uncertainty", "small", "--runs", "2", "--workers", "1", "-o", folder)
    assert again["ran"] == 0 and again["kept_before"] == 2
    bigger, _ = study(capsys, "--beta", "5", "--uncertainty", "small", "--runs", "5", "--workers", "1", "-o", folder)
    assert bigger["ran"] == 3 and len(rows(folder)) == 5


def test_one_and_two_workers_give_the_same_rows(capsys, tmp_path):
    argv = ["--world", "sim", "--beta", "5,90", "--uncertainty", "small,0.3", "--runs", "3", "--seed", "11"]
    study(capsys, *argv, "--workers", "1", "-o", str(tmp_path / "one"))
    study(capsys, *argv, "--workers", "2", "-o", str(tmp_path / "two"))
    assert rows(tmp_path / "one") == rows(tmp_path / "two")
    assert len(rows(tmp_path / "one")) == 12


def test_a_study_on_an_existing_cluster_by_its_scheduler_address(capsys, tmp_path):
    from dask.distributed import LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, dashboard_address=None, processes=True) as cluster:
        doc, _ = study(capsys, "--beta", "45,90", "--uncertainty", "medium", "--runs", "2",
                       "--scheduler", cluster.scheduler_address, "-o", str(tmp_path / "s"))
    assert doc["ran"] == 4 and len(rows(tmp_path / "s")) == 4


def _start(folder, *extra):
    return subprocess.Popen([*SENSORPLAN, "study", "--world", "sim", "--beta", "5,90", "--uncertainty", "large",
                             "--runs", "20", "--workers", "2", "-o", str(folder), *extra],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)


def _wait_for_rows(folder, process, timeout=120):
    started = time.monotonic()
    while time.monotonic() - started < timeout:
        if list(Path(folder).glob("part-*.parquet")):
            return
        assert process.poll() is None, process.communicate()
        time.sleep(0.2)
    raise AssertionError("no rows were written")


@pytest.mark.slow
def test_a_study_killed_during_the_run_keeps_its_rows_and_resumes_without_duplicates(tmp_path):
    folder = tmp_path / "s"
    process = _start(folder)
    _wait_for_rows(folder, process)
    os.killpg(process.pid, signal.SIGKILL)
    process.wait(timeout=30)
    before = rows(folder)
    assert 0 < len(before) < 40
    resumed = subprocess.run([*SENSORPLAN, "study", "--world", "sim", "--beta", "5,90", "--uncertainty", "large",
                              "--runs", "20", "--workers", "2", "-o", str(folder), "--json"],
                             capture_output=True, text=True, timeout=600)
    assert resumed.returncode == 0, resumed.stderr
    doc = json.loads(resumed.stdout)
    assert doc["kept_before"] == len(before) and doc["ran"] == 40 - len(before)
    after = rows(folder)
    keys = [(dict(r)["beta"], dict(r)["seed"]) for r in after]
    assert len(after) == 40 and len(set(keys)) == 40
    assert set(before) <= set(after)
    # The rows are the ones an uninterrupted study gives.
    clean = subprocess.run([*SENSORPLAN, "study", "--world", "sim", "--beta", "5,90", "--uncertainty", "large",
                            "--runs", "20", "--workers", "2", "-o", str(tmp_path / "clean")],
                           capture_output=True, text=True, timeout=600)
    assert clean.returncode == 0 and rows(tmp_path / "clean") == after


@pytest.mark.slow
@pytest.mark.parametrize("stop", [signal.SIGINT, signal.SIGTERM])
def test_ctrl_c_or_sigterm_stops_the_study_cleanly_and_leaves_the_dataset_valid(tmp_path, stop):
    folder = tmp_path / "s"
    process = _start(folder)
    _wait_for_rows(folder, process)
    os.killpg(process.pid, stop)  # a terminal's Ctrl-C, or a job system's kill, reaches the whole group
    out, err = process.communicate(timeout=60)
    assert process.returncode == (130 if stop == signal.SIGINT else 143)
    assert "Traceback" not in err and "Warning" not in err
    assert "stopped:" in err and "run the same command again to resume" in err
    kept = int(err.split("stopped: ")[1].split(" of ")[0])
    assert len(rows(folder)) == kept > 0
    assert not [p for p in folder.iterdir() if p.name.startswith(".")]  # no half-written chunk left behind


def test_sobol_indices_find_the_utility_that_decides_the_action_at_a_closed_door(capsys, tmp_path):
    # At a closed door (beta 5) the robot goes, wrongly, once going at a closed door is worth enough;
    # the linestriper's cost hardly matters.
    doc, _ = study(capsys, "--beta", "5", "--uncertainty", "small", "--perturb", "U(go, door_closed)=-60:30",
                   "--perturb", "cost(linestriper)=0.9:1.1", "--samples", "16", "--workers", "2",
                   "-o", str(tmp_path / "s"), "--plot", str(tmp_path / "s.png"))
    right = doc["sobol"]["right_rate"]
    assert doc["episodes"] == 16 * 4
    assert right["U(go, door_closed)"]["ST"] > 0.5 and right["U(go, door_closed)"]["S1"] > 0.5
    assert abs(right["cost(linestriper)"]["ST"]) < 0.05
    table = ds.dataset(str(tmp_path / "s"), format="parquet").to_table()
    assert table.column_names == [*COLUMNS, "U(go, door_closed)", "cost(linestriper)"]
    assert (tmp_path / "s.png").stat().st_size > 10_000
