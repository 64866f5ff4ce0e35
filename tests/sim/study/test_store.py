"""The Parquet dataset: chunks written whole, keys read back, another study refused."""

import json

import pyarrow.dataset as ds
import pytest

from sensorplan.sim.study.design import Perturbation, StudyDesign, episode_key
from sensorplan.sim.study.store import META, ResultStore, StudyMismatch


def design(world="model", delta=True):
    return StudyDesign(world, (5.0, 90.0), (0.05,), 2, 0, (Perturbation("delta", 0.01, 0.1),) if delta else (), 2)


def row(beta, seed, delta=0.05):
    return {"beta": beta, "uncertainty": 0.05, "seed": seed, "actions": "pinger", "actuator_action": "abort",
            "right": True, "sensing_time": 1.0, "wall_time": 0.01, "final_error": 0.05, "delta": delta}


def test_rows_come_back_with_their_keys_and_pyarrow_reads_the_folder(tmp_path):
    store = ResultStore(tmp_path / "s", design(), "digest")
    store.open()
    store.append([row(5.0, 0), row(5.0, 1)])
    store.append([row(90.0, 0, 0.1)])
    assert store.keys() == {episode_key("model", "digest", 5.0, 0.05, 0, [0.05]),
                            episode_key("model", "digest", 5.0, 0.05, 1, [0.05]),
                            episode_key("model", "digest", 90.0, 0.05, 0, [0.1])}
    table = ds.dataset(str(tmp_path / "s"), format="parquet").to_table()
    assert table.num_rows == 3
    assert table.column_names == ["beta", "uncertainty", "seed", "actions", "actuator_action", "right",
                                  "sensing_time", "wall_time", "final_error", "truth", "utility", "reports", "delta"]


def test_a_chunk_half_written_when_killed_is_not_read(tmp_path):
    store = ResultStore(tmp_path / "s", design(delta=False), "digest")
    store.open()
    store.append([{k: v for k, v in row(5.0, 0).items() if k != "delta"}])
    (tmp_path / "s" / ".part-dead.parquet.tmp").write_bytes(b"PAR1 half a file")
    assert len(store.keys()) == 1
    assert ds.dataset(str(tmp_path / "s"), format="parquet").to_table().num_rows == 1


@pytest.mark.parametrize("world, digest, parameters, what", [
    ("sim", "digest", True, "world"), ("model", "other", True, "files"),
    ("model", "digest", False, "parameters")])
def test_a_folder_of_another_study_is_refused_naming_what_differs(tmp_path, world, digest, parameters, what):
    ResultStore(tmp_path / "s", design(), "digest").open()
    with pytest.raises(StudyMismatch, match=f"holds another study \\(its {what} differs\\)"):
        ResultStore(tmp_path / "s", design(world, parameters), digest).open()


def test_a_damaged_or_missing_description_of_the_study_is_refused(tmp_path):
    ResultStore(tmp_path / "s", design(delta=False), "d").open()
    (tmp_path / "s" / META).write_text("{not json")
    with pytest.raises(StudyMismatch, match="cannot be read"):
        ResultStore(tmp_path / "s", design(delta=False), "d").open()
    (tmp_path / "t").mkdir()
    (tmp_path / "t" / "part-x.parquet").write_bytes(b"")
    with pytest.raises(StudyMismatch, match="holds rows without"):
        ResultStore(tmp_path / "t", design(delta=False), "d").open()


def test_a_chunk_that_cannot_be_written_is_an_error_that_leaves_the_chunks_before(tmp_path):
    import shutil

    from sensorplan.sim.study.store import StoreError

    store = ResultStore(tmp_path / "s", design(), "d")
    store.open()
    store.append([row(5.0, 0)])
    moved = tmp_path / "kept"
    shutil.move(str(tmp_path / "s"), moved)  # the folder is gone, as on a lost disk
    with pytest.raises(StoreError, match="cannot write a chunk of 1 rows"):
        store.append([row(5.0, 1)])
    assert ds.dataset(str(moved), format="parquet").to_table().num_rows == 1
