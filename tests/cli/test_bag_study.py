"""The door study of the bag of tricks: module sets and the hand rules on the same episodes, side by side."""

import json

import pyarrow.parquet as pq
import pytest

from support.cli import run_cli as run

GRID = ["--beta", "5,90", "--uncertainty", "small,large", "--runs", "2", "--seed", "3", "--workers", "1"]


def rows(folder):
    table = pq.read_table(folder).to_pylist()
    return sorted(((r["beta"], r["uncertainty"], r["seed"], r["actions"], r["actuator_action"], r["right"])
                   for r in table))


@pytest.mark.slow
def test_the_bag_study_compares_planners_on_the_same_episodes_each_in_its_folder(capsys, tmp_path):
    out = tmp_path / "s"
    code, text, err = run(capsys, "study", "--world", "sim", *GRID, "--planners", "paper,bag,without-camera,rules",
                          "-o", str(out), "--plot", str(tmp_path / "first.png"), "--json")
    assert code == 0, err
    doc = json.loads(text)
    assert [p["planner"] for p in doc["planners"]] == ["paper", "bag", "without-camera", "rules"]
    by = {p["planner"]: p for p in doc["planners"]}
    assert all(p["episodes"] == 8 and len(p["cells"]) == 4 for p in by.values())
    # The paper's three in the bag's task are the paper's door study, episode for episode.
    code, _, err = run(capsys, "study", "--world", "sim", *GRID, "-o", str(tmp_path / "door"), "--json")
    assert code == 0, err
    assert rows(out / "paper") == rows(tmp_path / "door")
    # The bag uses its modules; removing the camera removes it; the rules use only the paper's three.
    assert by["bag"]["modules_chosen"]["camera"] == 1.0 and "camera" not in by["without-camera"]["modules_chosen"]
    assert set(by["rules"]["modules_chosen"]) <= {"finder", "beta_est", "pinger"}
    cells = {(c["beta"], c["uncertainty"]): c for c in by["rules"]["cells"]}
    assert cells[(5.0, 0.05)]["sequence"] == ["pinger"]                       # close: the pinger decides
    assert cells[(90.0, 0.4)]["sequence"][0] == "finder"                      # far: the finder first
    assert all(c["first_module"] == "camera" for c in by["bag"]["cells"])     # the cheapest look, best ratio
    assert doc["comparison"]["at_least_as_right_in_every_cell"] is True
    assert doc["comparison"]["sensing_time_lower"] is True
    assert (tmp_path / "first.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.slow
def test_a_bag_study_resumes_from_its_folders_and_prints_its_table(capsys, tmp_path):
    argv = ["study", "--world", "model", "--beta", "5,90", "--uncertainty", "small", "--runs", "3", "--workers", "1",
            "--planners", "paper,rules", "-o", str(tmp_path / "s")]
    code, first, _ = run(capsys, *argv)
    assert code == 0
    code, again, _ = run(capsys, *argv, "--json")
    doc = json.loads(again)
    assert code == 0 and all(p["ran"] == 0 and p["kept_before"] == 6 for p in doc["planners"])
    assert first.startswith("study: the door with a bag of tricks, model world, 2 planners on the same 6 episodes")
    assert "per cell: right-action rate [Wilson 95%] and mean sensing time" in first
    assert "paper: the share of each cell's episodes that granted each module" in first


@pytest.mark.parametrize("argv, message", [
    (["--planners", "paper,fixed"], "a task's planners (fixed, learning, oracle) and the bag's are compared in "
                                    "studies of their own"),
    (["--planners", "bag,bag"], "a planner is named twice"),
    (["--planners", "withot-lidar"], "did you mean without-lidar?"),
    (["--planners", "bag"], "--planners bag: the bag's camera, laser scanner and touch probe read the pybullet "
                            "world's sensors; give --world sim"),
    (["--planners", "fixed,learning"], "are a task's planners (with --task NAME)"),
])
def test_bad_bag_planners_are_usage_errors(capsys, tmp_path, argv, message):
    code, out, err = run(capsys, "study", "--world", "model", "--beta", "5", "--uncertainty", "small", *argv,
                         "-o", str(tmp_path / "s"))
    assert code == 2 and message in err, err
    assert not (tmp_path / "s" / "bag").exists()


def test_the_bag_planners_are_the_door_studys_not_a_tasks(capsys, tmp_path):
    from sensorplan.descriptions.loader import library_files

    factory = [str(p) for p in library_files("factory")]
    code, _, err = run(capsys, "study", *factory, "--task", "inspect_machine", "--planners", "paper,bag",
                       "-o", str(tmp_path / "s"))
    assert code == 2 and "are the door's bag of tricks, compared in the door study" in err
