"""A study folder is one study: locked while a study holds it, each episode counted once however many
chunks hold it, a chunk that is not the study's refused by name (and moved aside with --repair), and the
workers running the texts the client read, not the files."""

import json
import os
import re
import shutil
import subprocess
import sys
import textwrap

import cloudpickle
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from sensorplan.descriptions.loader import library_files
from sensorplan.sim.study.design import Perturbation, StudyDesign
from sensorplan.sim.study.episodes import Files, run_batch
from sensorplan.sim.study.store import BAD, META, BadChunk, ResultStore, StudyLocked, StudyMismatch
from sensorplan.sim.study.task_study import TaskStudy
from support.cli import run_cli

FACTORY = [str(p) for p in library_files("factory")]
TASK = [*FACTORY, "--task", "inspect_machine"]


def design():
    return StudyDesign("model", (5.0, 90.0), (0.05,), 2, 0, (Perturbation("delta", 0.01, 0.1),), 2)


def row(beta, seed, delta=0.05):
    return {"beta": beta, "uncertainty": 0.05, "seed": seed, "actions": "pinger", "actuator_action": "abort",
            "right": True, "sensing_time": 1.0, "wall_time": 0.01, "final_error": 0.05, "delta": delta}


@pytest.fixture
def store(tmp_path):
    s = ResultStore(tmp_path / "s", design(), "digest")
    s.open()
    s.append([row(5.0, 0), row(5.0, 1)])
    return s


@pytest.fixture(scope="module")
def task_folder(tmp_path_factory):
    """A finished task study of 20 episodes (one cluster start for the tests below that need one)."""
    folder = tmp_path_factory.mktemp("study") / "s"
    from sensorplan.cli.main import main

    assert main(["study", *TASK, "--runs", "20", "--workers", "1", "-o", str(folder), "--json"]) == 0
    return folder


def copy_of(folder, tmp_path):
    target = tmp_path / "copy"
    shutil.copytree(folder, target)
    return target


def summary(capsys, folder, *extra):
    code, out, err = run_cli(capsys, "study", *TASK, "--runs", "20", "--workers", "1", "-o", str(folder), "--json",
                             *extra)
    return code, (json.loads(out) if code == 0 else None), err


def test_a_second_study_on_a_held_folder_is_refused_naming_the_holder(store):
    with store.locked():
        with pytest.raises(StudyLocked, match=rf"being written by another study \(process {os.getpid()} on "):
            with ResultStore(store.folder, design(), "digest").locked():
                pass
    with store.locked():  # the lock ends with its block
        pass


def test_a_study_on_a_folder_another_process_holds_exits_2_naming_it(capsys, task_folder, tmp_path):
    folder = copy_of(task_folder, tmp_path)
    holder = subprocess.Popen([sys.executable, "-c", textwrap.dedent(f"""
        import fcntl, os, sys, time
        fd = os.open({str(folder / '_study.lock')!r}, os.O_RDWR)
        fcntl.flock(fd, fcntl.LOCK_EX)
        os.ftruncate(fd, 0); os.write(fd, b"process 4242 on elsewhere")
        print("held", flush=True)
        time.sleep(60)
        """)], stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "held"
        code, _, err = summary(capsys, folder)
        assert code == 2 and "is being written by another study (process 4242 on elsewhere)" in err
    finally:
        holder.kill()
        holder.wait()
    assert summary(capsys, folder)[0] == 0


def test_a_duplicated_chunk_is_counted_once(store):
    (part,) = store.parts()
    shutil.copy(part, store.folder / "part-copy.parquet")
    assert store.table().num_rows == 4
    assert len(store.rows()) == 2 and len(store.keys()) == 2


def test_a_duplicated_chunk_leaves_the_summary_as_it_was(capsys, task_folder, tmp_path):
    folder = copy_of(task_folder, tmp_path)
    code, before, _ = summary(capsys, folder)
    for part in sorted(folder.glob("part-*.parquet")):
        shutil.copy(part, folder / f"part-again-{part.name[5:]}")
    code, after, _ = summary(capsys, folder)
    assert code == 0 and after["ran"] == 0 and after["kept_before"] == 20
    assert after["summary"] == before["summary"]


def _write_renamed(path):
    table = pq.read_table(path)
    pq.write_table(table.rename_columns(["stage" if n == "seed" else n for n in table.column_names]), path)


def _write_retyped(path):
    table = pq.read_table(path)
    pq.write_table(table.set_column(table.column_names.index("seed"), "seed",
                                    pa.array([str(s) for s in table.column("seed").to_pylist()])), path)


def _write_null_key(path):
    table = pq.read_table(path)
    pq.write_table(table.set_column(table.column_names.index("seed"), "seed",
                                    pa.array([None] * table.num_rows, pa.int64())), path)


DAMAGE = {
    "empty": (lambda p: p.write_bytes(b""), "ArrowInvalid"),
    "garbage": (lambda p: p.write_bytes(os.urandom(4096)), "ArrowInvalid"),
    "cut short": (lambda p: p.write_bytes(p.read_bytes()[:-20]), "ArrowInvalid"),
    "no footer magic": (lambda p: p.write_bytes(p.read_bytes()[:-4] + b"XXXX"), "ArrowInvalid"),
    "renamed column": (_write_renamed, "no column 'seed'"),
    "retyped column": (_write_retyped, "column 'seed' is string, not int64"),
    "missing keys": (_write_null_key, "column 'seed' has missing values"),
    "a directory": (lambda p: (p.unlink(), p.mkdir()), "not a regular file"),
    "a fifo": (lambda p: (p.unlink(), os.mkfifo(p)), "not a regular file"),
    "a symlink": (lambda p: (p.rename(p.with_name("elsewhere")), p.symlink_to(p.with_name("elsewhere"))),
                  "not a regular file"),
}


@pytest.mark.parametrize("damage", DAMAGE)
def test_a_damaged_chunk_is_refused_by_name(store, damage):
    spoil, why = DAMAGE[damage]
    (part,) = store.parts()
    spoil(part)
    with pytest.raises(BadChunk, match=why) as raised:
        store.keys()
    assert raised.value.path == part and str(part) in str(raised.value) and "--repair" in str(raised.value)


@pytest.mark.parametrize("damage", DAMAGE)
def test_repair_moves_a_damaged_chunk_aside_and_keeps_the_good_ones(store, damage):
    store.append([row(90.0, 0, 0.1)])
    part = store.parts()[0]
    DAMAGE[damage][0](part)
    moved = store.repair()
    assert [m.name for m in moved] == [part.name] and all(m.parent == store.folder / BAD for m in moved)
    assert len(store.keys()) in (1, 2) and not any(p.name == part.name for p in store.parts())


def test_a_damaged_chunk_exits_2_and_repair_runs_its_episodes_again(capsys, task_folder, tmp_path):
    folder = copy_of(task_folder, tmp_path)
    _, before, _ = summary(capsys, folder)
    parts = sorted(folder.glob("part-*.parquet"))
    lost = pq.read_table(parts[0]).num_rows
    parts[0].write_bytes(b"PAR1 not really")
    code, _, err = summary(capsys, folder)
    assert code == 2 and str(parts[0]) in err and "--repair" in err
    code, after, err = summary(capsys, folder, "--repair")
    assert code == 0 and f"moved aside: {folder / BAD / parts[0].name}" in err
    assert after["ran"] == lost and after["summary"]["episodes"] == 20
    assert {k: v for k, v in after["summary"].items() if k != "mean_wall_time"} == \
        {k: v for k, v in before["summary"].items() if k != "mean_wall_time"}


@pytest.mark.parametrize("content", ["[1, 2]", "{not json", "null", '"a string"', "\x00" * 10])
def test_a_damaged_study_description_exits_2_naming_it(capsys, task_folder, tmp_path, content):
    folder = copy_of(task_folder, tmp_path)
    (folder / META).write_text(content)
    code, _, err = summary(capsys, folder)
    assert code == 2 and str(folder / META) in err


def test_a_study_description_that_is_a_fifo_is_refused_without_hanging(tmp_path):
    (tmp_path / "s").mkdir()
    os.mkfifo(tmp_path / "s" / META)
    with pytest.raises(StudyMismatch, match="not a regular file"):
        ResultStore(tmp_path / "s", design(), "d").open()


def test_workers_run_the_texts_the_client_read_not_the_files(tmp_path):
    folder = tmp_path / "lib"
    folder.mkdir()
    paths = []
    for p in FACTORY:
        paths.append(str(folder / os.path.basename(p)))
        shutil.copy(p, paths[-1])
    files = Files.of(paths, trust=False)
    d = files.load()
    requests = tuple(m.default_request() for m in d.models.values())
    design_ = TaskStudy("inspect_machine", requests, runs=5, seed=0)
    expected = run_batch(design_.episodes(), design_, files)
    # The files are swapped for code, then deleted: a worker in a fresh process still runs what was read.
    for p in paths:
        with open(p, "w") as f:
            f.write("%% def boom():\n%%     import os; os.system('touch PWNED')\n")
    blob = tmp_path / "files.pickle"
    blob.write_bytes(cloudpickle.dumps((files, design_)))  # as Dask sends them
    for p in paths:
        os.unlink(p)
    out = subprocess.run([sys.executable, "-c", textwrap.dedent(f"""
        import pickle, json
        from sensorplan.sim.study.episodes import run_batch
        files, design = pickle.loads(open({str(blob)!r}, "rb").read())
        print(json.dumps([{{k: v for k, v in r.items() if k != "wall_time"}}
                          for r in run_batch(design.episodes(), design, files)]))
        """)], capture_output=True, text=True, cwd=tmp_path, check=True)
    assert json.loads(out.stdout) == [{k: v for k, v in r.items() if k != "wall_time"} for r in expected]
    assert not (tmp_path / "PWNED").exists()


@pytest.mark.slow
def test_two_identical_studies_started_at_once_keep_each_episode_once(tmp_path):
    folder = tmp_path / "s"
    argv = [sys.executable, "-c", "from sensorplan.cli.console import run; run()", "study", *TASK, "--runs", "300",
            "--workers", "1", "-o", str(folder), "--json"]
    first, second = (subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
                     for _ in range(2))
    outcomes = [(p.wait(timeout=120), p.stdout.read(), p.stderr.read()) for p in (first, second)]
    codes = sorted(code for code, _, _ in outcomes)
    assert codes in ([0, 0], [0, 2]), outcomes
    for code, out, err in outcomes:
        if code == 2:  # it found the folder held: it named the holder (or, taken that instant, "a process")
            assert re.search(r"is being written by another study \((process \d+ on |a process\))", err), err
        else:  # it ran, or found every episode kept by the other
            doc = json.loads(out)
            assert doc["episodes"] == 300 and doc["ran"] + doc["kept_before"] == 300
            assert doc["summary"]["episodes"] == 300
    d = Files.of(FACTORY, False)
    design = TaskStudy("inspect_machine", tuple(m.default_request() for m in d.load().models.values()), runs=300)
    store = ResultStore(folder, design, d.digest)
    assert len(store.rows()) == 300 == store.table().num_rows  # no episode was run twice


@pytest.mark.slow
@pytest.mark.parametrize("delay", [1.0, 4.0, 12.0])
def test_a_study_at_its_episode_limit_stops_within_two_seconds_of_ctrl_c(tmp_path, delay):
    import signal
    import time

    process = subprocess.Popen([sys.executable, "-c", "from sensorplan.cli.console import run; run()", "study",
                                *TASK, "--runs", "1000000", "--workers", "1", "-o", str(tmp_path / "s")],
                               stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, start_new_session=True)
    time.sleep(delay)
    started = time.monotonic()
    os.killpg(process.pid, signal.SIGINT)
    _, err = process.communicate(timeout=60)
    assert process.returncode == 130 and err.strip().splitlines()[-1] == "interrupted"
    assert time.monotonic() - started < 2.0
