"""The command line: exit status, --json documents, tree output and error messages."""

import json
import shutil
import subprocess
import sys

import networkx as nx
import pytest

from sensorplan.cli.main import main


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_help_exits_zero_and_lists_the_commands(capsys):
    code, out, _ = run(capsys, "--help")
    assert code == 0 and "examples" in out


def test_missing_or_unknown_command_is_a_usage_error(capsys):
    assert run(capsys)[0] == 2
    code, _, err = run(capsys, "frobnicate")
    assert code == 2 and "invalid choice" in err


def test_examples_table_shows_paper_and_computed_values(capsys):
    code, out, _ = run(capsys, "examples")
    assert code == 0
    row = next(line for line in out.splitlines() if "worth of perfect information" in line)
    assert row.split()[-3:] == ["39.2", "39.2000", "yes"]
    assert "77.1600  no" in out


def test_examples_json_is_one_document_with_every_figure(capsys):
    code, out, _ = run(capsys, "examples", "--json")
    assert code == 0
    doc = json.loads(out)
    assert {r["figure"] for r in doc["results"]} == {"2.2", "2.3", "2.4", "2.5", "2.6", "2.7"}
    loose = next(r for r in doc["results"] if r["quantity"].startswith("most worth paying Mr Loose"))
    assert loose["computed"] == pytest.approx(27.16) and loose["paper"] == 27.26 and not loose["match"]


@pytest.mark.parametrize("fmt", ["json", "graphml", "dot", "svg", "png"])
def test_examples_tree_writes_each_format_to_a_file(capsys, tmp_path, fmt):
    path = tmp_path / f"t.{fmt}"
    code, out, _ = run(capsys, "examples", "--tree", "2.6", "--format", fmt, "-o", str(path))
    assert code == 0 and out == "" and path.stat().st_size > 0
    if fmt == "json":
        tree = nx.node_link_graph(json.loads(path.read_text()), edges="edges")
        assert tree.nodes[tree.graph["root"]]["value"] == pytest.approx(89.2)
    if fmt == "graphml":
        assert nx.read_graphml(path, node_type=int).number_of_nodes() > 10


def test_examples_tree_text_goes_to_stdout(capsys):
    code, out, _ = run(capsys, "examples", "--tree", "2.2")
    assert code == 0 and out.splitlines()[0] == "[] NN  EU=206"


def test_picture_without_output_file_is_bad_input(capsys, tmp_path):
    code, out, err = run(capsys, "examples", "--tree", "2.2", "--format", "png")
    assert code == 2 and out == ""
    assert err.strip() == "sensorplan examples: --format png draws a picture: give a file with -o FILE.png"
    code, _, err = run(capsys, "examples", "--tree", "2.2", "--format", "png", "-o", str(tmp_path / "t.svg"))
    assert code == 2 and "ending in .png" in err
    code, _, err = run(capsys, "examples", "--tree", "2.2", "-o", str(tmp_path / "missing" / "t.txt"))
    assert code == 2 and "does not exist" in err


def test_internal_failure_exits_one_without_a_traceback(capsys, monkeypatch):
    def broken():
        raise RuntimeError("the engine fell over")

    from sensorplan.influence import examples

    monkeypatch.setattr(examples, "chapter2_results", broken)
    code, _, err = run(capsys, "examples")
    assert code == 1
    assert "internal error: RuntimeError: the engine fell over" in err
    assert "Traceback" not in err


def test_console_script_runs_as_installed():
    exe = shutil.which("sensorplan") or pytest.skip("console script not on PATH")
    done = subprocess.run([exe, "examples", "--json"], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert json.loads(done.stdout)["results"]
    module = subprocess.run([sys.executable, "-m", "sensorplan.cli", "--help"], capture_output=True, text=True)
    assert module.returncode == 0 and "examples" in module.stdout


def test_version_prints_the_installed_version_on_stdout_and_exits_0(capsys):
    from importlib.metadata import version

    assert main(["--version"]) == 0
    out, err = capsys.readouterr()
    assert out == f"sensorplan {version('sensorplan')}\n" and err == ""


@pytest.mark.parametrize("signalled, code, said", [(True, 130, "interrupted"), (False, 1, "internal error: ImportError")])
def test_an_error_an_interrupt_caused_is_the_interrupt_and_any_other_is_internal(capsys, monkeypatch, signalled,
                                                                                 code, said):
    import signal

    from sensorplan.cli import console, run_command

    def broken(args):
        if signalled:  # Ctrl-C inside a C extension's import comes out as an ImportError
            console.RECEIVED.append(signal.SIGINT)
        raise ImportError("PyCapsule_Import could not import module 'datetime'")

    monkeypatch.setattr(run_command, "run", broken)
    before = len(console.RECEIVED)
    try:
        assert main(["run", "--task", "door_traverser"]) == code
    finally:
        del console.RECEIVED[before:]
    err = capsys.readouterr().err
    assert said in err and "Traceback" not in err
    assert ("internal error" in err) is not signalled
