"""--depth, --collapse-below and --format html on tree and examples: every format folded alike, bad values refused."""

import json

import networkx as nx
import pytest

from tests.support.cli import run_cli

DOOR = ["--task", "door_traverser", "--state", "uncertainty=0.18", "--state", "heading_uncertainty=2",
        "--request", "pinger_sonars:sonars=1", "--request", "finder_sonars:vehicle=100+sonars=100",
        "--request", "beta_est_linestriper:vehicle=8+sonars=8+linestriper=8"]


@pytest.mark.parametrize("argv, message", [
    (["--depth", "0"], "--depth: 0 is out of range; give a depth from 1"),
    (["--depth", "two"], "--depth: 'two' is not a whole number"),
    (["--depth", "10" * 30], "--depth:"),
    (["--collapse-below", "1"], "--collapse-below: '1' is not a probability in [0, 1)"),
    (["--collapse-below", "nan"], "--collapse-below: 'nan' is not a probability"),
    (["--collapse-below", "-0.01"], "--collapse-below: '-0.01' is not a probability"),
    (["--collapse-below", "5%"], "--collapse-below: '5%' is not a number"),
    (["--format", "html"], "--format html writes a page: give a file with -o FILE.html"),
    (["--format", "html", "-o", "tree.png"], "a html file needs a name ending in .html"),
    (["--format", "htm"], "invalid choice: 'htm'"),
])
def test_a_bad_folding_or_page_flag_is_a_usage_error_naming_it(capsys, tmp_path, monkeypatch, argv, message):
    monkeypatch.chdir(tmp_path)
    code, out, err = run_cli(capsys, "tree", *DOOR, *argv)
    assert code == 2 and message in err and out == ""
    assert not list(tmp_path.iterdir())


@pytest.mark.parametrize("flag", [["--depth", "2"], ["--collapse-below", "0.1"], ["--format", "svg"], ["-o", "x"]])
def test_examples_refuses_tree_flags_without_a_figure(capsys, flag):
    code, _, err = run_cli(capsys, "examples", *flag)
    assert code == 2 and "add --tree FIG" in err


def nodes_of(path, fmt):
    if fmt == "json":
        return nx.node_link_graph(json.loads(path.read_text()), edges="edges").number_of_nodes()
    if fmt == "graphml":
        return nx.read_graphml(path).number_of_nodes()
    if fmt == "dot":
        return nx.DiGraph(nx.nx_pydot.read_dot(path)).number_of_nodes()
    text = path.read_text()
    data = text.split('<script id="tree-data" type="application/json">')[1].split("</script>")[0]
    return len(json.loads(data)["nodes"])


def test_every_format_shows_the_same_folding(capsys, tmp_path):
    from sensorplan.descriptions import Request, State, compile_task, load_library
    from sensorplan.influence import myopic_tree, tree_folding

    counts = {}
    for fmt in ("json", "graphml", "dot", "html"):
        path = tmp_path / f"tree.{fmt}"
        code, _, err = run_cli(capsys, "tree", *DOOR, "--depth", "2", "--collapse-below", "0.3", "--format", fmt,
                               "-o", str(path))
        assert code == 0, err
        counts[fmt] = nodes_of(path, fmt)
    requests = [Request("pinger_sonars", {"sonars": 1}), Request("finder_sonars", {"vehicle": 100, "sonars": 100}),
                Request("beta_est_linestriper", {"vehicle": 8, "sonars": 8, "linestriper": 8})]
    tree = myopic_tree(compile_task(load_library("door"), "door_traverser",
                                    State({"uncertainty": 0.18, "heading_uncertainty": 2.0}), requests).problem)
    expected = tree_folding.fold(tree, 2, 0.3)
    assert set(counts.values()) == {expected.number_of_nodes()} and expected.number_of_nodes() < tree.number_of_nodes()
    code, out, _ = run_cli(capsys, "tree", *DOOR, "--depth", "2", "--collapse-below", "0.3")
    assert code == 0 and expected.graph["folded"] in out and "~>" in out
    svg = tmp_path / "tree.svg"
    assert run_cli(capsys, "tree", *DOOR, "--depth", "2", "--collapse-below", "0.3", "--format", "svg",
                   "-o", str(svg))[0] == 0
    assert expected.graph["folded"] in svg.read_text()


def test_a_picture_is_folded_to_fit_by_default_and_whole_when_asked_not_to_merge(capsys, tmp_path):
    from PIL import Image

    png = tmp_path / "tree.png"
    assert run_cli(capsys, "tree", *DOOR, "--format", "png", "-o", str(png))[0] == 0
    assert max(Image.open(png).size) <= 2100
    whole = tmp_path / "whole.png"
    assert run_cli(capsys, "tree", *DOOR, "--collapse-below", "0", "--format", "png", "-o", str(whole))[0] == 0
    assert max(Image.open(whole).size) > 2100
    text = run_cli(capsys, "tree", *DOOR)[1]
    assert "folded" not in text  # text is never folded unless asked


def test_examples_folds_a_figure_as_asked(capsys, tmp_path):
    code, out, _ = run_cli(capsys, "examples", "--tree", "2.6", "--depth", "1")
    assert code == 0 and "~>" in out and "folded below depth 1" in out
    page = tmp_path / "fig.html"
    code, _, _ = run_cli(capsys, "examples", "--tree", "2.6", "--format", "html", "-o", str(page))
    assert code == 0 and "EU at the root: " in page.read_text()
