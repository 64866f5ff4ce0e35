"""The learning state file is untrusted input: what is not one, or is another task's, files', models' or bins',
or holds counts that are not finite and >= 0, is refused by name; only regular files are read, and not too much."""

import json
import os

import pytest

from sensorplan.descriptions import load_library
from sensorplan.learning.bins import Bins
from sensorplan.learning.learner import LearnError
from sensorplan.learning.online import start
from sensorplan.learning.tracking_file import SIZE_LIMIT, read_tracking, tracking_text

FACTORY = load_library("factory")
TASK = "inspect_machine"
FRESH = start(FACTORY, TASK, {})
SHAPES = [m.shape for m in FRESH.models]


def _read(path, bins=()):
    return read_tracking(path, FACTORY, TASK, SHAPES, bins)


def _write(tmp_path, change):
    data = json.loads(tracking_text(FRESH))
    change(data)
    path = tmp_path / "state.json"
    path.write_text(json.dumps(data))
    return path


def _set(path, value):
    def change(data):
        target = data
        for key in path[:-1]:
            target = target[key]
        target[path[-1]] = value
    return change


@pytest.mark.parametrize("change, message", [
    (_set(["kind"], "something else"), "not a learning state file"),
    (_set(["version"], 2), "of version 2"),
    (_set(["task"], "lottery"), "of task 'lottery', not inspect_machine"),
    (_set(["files"], "0" * 64), "other description files"),
    (_set(["prior_strength"], 0), "prior_strength 0 is not > 0"),
    (_set(["prior_strength"], "10"), "prior_strength is not a finite number"),
    (_set(["prior_strength"], 10 ** 400), "prior_strength is not a finite number"),
    (_set(["forget"], 1.5), "forget 1.5 is not in"),
    (_set(["episodes"], -1), "episodes is not a count"),
    (_set(["episodes"], True), "episodes is not a count"),
    (_set(["models"], {}), "models is not a list"),
    (_set(["models"], []), "holds the models"),
    (_set(["surprise"], 1), "unknown field 'surprise'"),
    (_set(["models", 0, "reports"], ["runs_cool", "runs_hot"]), "not the model's in these files"),
    (_set(["models", 0, "bins"], [{"variable": "u", "edges": [1]}]), "learned with --bins u=1"),
    (_set(["models", 0, "counts"], [[1, 2, 3]]), "not an array of the shape"),
    (_set(["models", 0, "counts"], [[1, 2, -3], [1, 1, 1]]), "not finite and >= 0"),
    (_set(["models", 0, "counts"], [[1, 2, "3"], [1, 1, 1]]), "holds str where a number belongs"),
    (_set(["models", 0, "counts"], [[1, 2, True], [1, 1, 1]]), "holds bool where a number belongs"),
    (_set(["models", 0, "counts"], [[1, 2, 10 ** 400], [1, 1, 1]]), "too large for a float"),
    (_set(["models", 0, "counts"], [[0, 2, 3], [0, 1, 1]]), "a cell's counts are all 0"),
    (_set(["models", 0, "seen"], [0, 0]), "seen is not an array"),
    (_set(["models", 0, "extra"], 0), "unknown field 'extra'"),
])
def test_a_state_file_that_is_not_this_task_s_counts_is_refused_by_name(tmp_path, change, message):
    path = _write(tmp_path, change)
    with pytest.raises(LearnError, match=message) as caught:
        _read(path)
    assert str(caught.value).startswith(f"{path}:")


def test_a_file_that_is_not_json_is_refused_at_its_line_and_column(tmp_path):
    path = tmp_path / "state.json"
    path.write_text('{\n "kind": "sensorplan learning state",\n "version": 1,, \n}')
    with pytest.raises(LearnError, match=rf"^{path}:3:15: not a learning state file"):
        _read(path)


@pytest.mark.parametrize("text", ["", "[" * 100_000, "\ufeff{}", "NaN", '"just a string"'])
def test_empty_deeply_nested_or_odd_text_is_refused_without_a_traceback(tmp_path, text):
    path = tmp_path / "state.json"
    path.write_text(text)
    with pytest.raises(LearnError, match="not a learning state file"):
        _read(path)


def test_bytes_that_are_not_utf8_are_refused(tmp_path):
    path = tmp_path / "state.json"
    path.write_bytes(b"\xff\xfe{}")
    with pytest.raises(LearnError, match="not UTF-8"):
        _read(path)


def test_a_huge_file_is_refused_after_reading_no_more_than_the_limit(tmp_path):
    path = tmp_path / "state.json"
    with open(path, "wb") as f:
        f.truncate(SIZE_LIMIT + 10)
    with pytest.raises(LearnError, match="larger than 64 MB"):
        _read(path)


def test_a_folder_a_fifo_and_a_symlink_are_not_read(tmp_path):
    (tmp_path / "folder").mkdir()
    with pytest.raises(LearnError, match="cannot be read|not a regular file"):
        _read(tmp_path / "folder")
    os.mkfifo(tmp_path / "fifo")
    with pytest.raises(LearnError, match="not a regular file"):
        _read(tmp_path / "fifo")
    real = tmp_path / "real.json"
    real.write_text(tracking_text(FRESH))
    (tmp_path / "link.json").symlink_to(real)
    with pytest.raises(LearnError, match="cannot be read"):
        _read(tmp_path / "link.json")


def test_the_bins_must_be_the_ones_the_counts_were_learned_with(tmp_path):
    path = tmp_path / "state.json"
    path.write_text(tracking_text(FRESH))
    with pytest.raises(LearnError, match="learned with --bins none; give the same --bins"):
        _read(path, (Bins.parse("x=1"),))
