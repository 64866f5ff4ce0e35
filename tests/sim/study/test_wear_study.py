"""A thousand episodes with a wearing sensor (sec. 9.2): fixed models, learning with forgetting, and an oracle
that knows the true current tables; and a learning study that resumes as if it had never stopped."""

import json
from pathlib import Path

import numpy as np
import pytest

from sensorplan.cli.main import main
from sensorplan.descriptions.loader import library_files
from sensorplan.sim.study.task_study import net_value, summarise

ROOT = Path(__file__).resolve().parents[3]
#: The README's command of this study, run as written there (its files and outputs put in place): the
#: vibration probe, the sharpest look, wears out over a thousand episodes.
COMMAND = ("study descriptions/library/factory/*.desc --task inspect_machine --runs 1000 --wear vibration:0.001 "
           "--planners fixed,learning,oracle --forget 0.98 --last 200 -o wear --plot wear.png")


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    """The README's study, run once: what it printed, and each planner's rows in seed order."""
    import contextlib
    import io

    import pyarrow.dataset as ds

    folder = tmp_path_factory.mktemp("wear")
    words = COMMAND.split()
    argv = [words[0], *(str(p) for p in library_files("factory")), *words[2:]]
    argv[argv.index("-o") + 1] = str(folder / "wear")
    argv[argv.index("--plot") + 1] = str(folder / "wear.png")
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        assert main(argv) == 0
    rows = {name: sorted(ds.dataset(str(folder / "wear" / name), format="parquet").to_table().to_pylist(),
                         key=lambda r: r["seed"]) for name in ("fixed", "learning", "oracle")}
    return out.getvalue(), rows


@pytest.fixture(scope="module")
def arms(study):
    return study[1]


#: The episodes the planners are judged by: the last 200.
LAST = 200


@pytest.mark.slow
def test_the_readme_shows_what_the_study_prints(study):
    readme = (ROOT / "README.md").read_text()
    assert f"sensorplan {COMMAND}" in readme
    shown = readme.split(f"sensorplan {COMMAND}", 1)[1].split("```", 3)[2]
    lines = [line for line in shown.splitlines() if line.strip()]
    assert len(lines) == 8
    for line in lines:
        assert line in study[0], line


@pytest.mark.slow
def test_learning_with_forgetting_is_within_5_percent_of_the_oracle_over_the_last_200_episodes(arms):
    last = {name: summarise(rows[-LAST:]) for name, rows in arms.items()}
    rate = {name: s.right / s.episodes for name, s in last.items()}
    assert abs(rate["learning"] - rate["oracle"]) <= 0.05 * rate["oracle"]
    assert abs(last["learning"].mean - last["oracle"].mean) <= 0.05 * abs(last["oracle"].mean)
    # The fixed models keep trusting the worn probe, and pay for it.
    assert rate["fixed"] < 0.9 * rate["learning"]
    assert last["fixed"].mean < last["learning"].mean - 5.0


@pytest.mark.slow
def test_the_three_planners_see_the_same_machines_and_differ_only_in_what_they_make_of_them(arms):
    truths = {name: [r["truth"] for r in rows] for name, rows in arms.items()}
    assert truths["fixed"] == truths["learning"] == truths["oracle"]
    # In its first episode the learner plans from the files' tables, exactly as the fixed planner does.
    first = [(r["actions"], r["actuator_action"], r["reports"]) for r in (arms["fixed"][0], arms["learning"][0])]
    assert first[0] == first[1]
    assert np.isfinite([net_value(r) for r in arms["learning"]]).all()


def _rows(folder):
    import pyarrow.dataset as ds

    table = ds.dataset(str(folder), format="parquet").to_table().to_pylist()
    return {r["seed"]: (r["actions"], r["actuator_action"], r["utility"], r["reports"]) for r in table}


@pytest.mark.slow
def test_a_learning_study_grown_or_resumed_gives_the_rows_one_uninterrupted_run_gives(capsys, tmp_path):
    files = [str(p) for p in library_files("factory")]
    common = [*files, "--task", "inspect_machine", "--learn", "--forget", "0.95", "--wear", "vibration:0.004",
              "--json"]
    grown = tmp_path / "grown"
    assert main(["study", *common, "--runs", "150", "-o", str(grown)]) == 0
    first = json.loads(capsys.readouterr().out)
    assert (first["ran"], first["learning"]["forget"], first["wear"]) == (150, 0.95, {"vibration": 0.004})
    assert main(["study", *common, "--runs", "300", "--last", "100", "-o", str(grown)]) == 0
    second = json.loads(capsys.readouterr().out)
    assert (second["ran"], second["kept_before"], second["last"]["episodes"]) == (150, 150, 100)
    whole = tmp_path / "whole"
    assert main(["study", *common, "--runs", "300", "-o", str(whole)]) == 0
    capsys.readouterr()
    assert _rows(grown) == _rows(whole)
    assert len(_rows(whole)) == 300
