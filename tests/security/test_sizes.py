"""Exact computations are sized before they start: only what was asked is computed, and too much is refused."""

import json
import math
import time

import numpy as np
import pytest

from sensorplan.cli.main import main
from sensorplan.influence import ChanceVariable, SensingProblem, TooLarge, myopic_tree, solve
from sensorplan.influence.limits import MAX_PICTURE_NODES, MAX_TABLE_ENTRIES, MAX_TREE_NODES
from sensorplan.influence.engines import evpi
from support.large_sets import many_models
from support.wide_trees import wide_tree


def _binary_problem(k: int) -> SensingProblem:
    variables = tuple(ChanceVariable.root(f"v{i}", ("a", "b"), np.array([0.5, 0.5])) for i in range(k))
    return SensingProblem(variables, ("go", "abort"), {v.name: np.array([[1.0, -1.0], [0.0, 0.0]]) for v in variables})


def test_voi_in_paper_semantics_never_builds_the_joint_table(tmp_path, capsys):
    files = [str(p) for p in many_models(tmp_path, 30)]
    assert main(["voi", *files, "--task", "t", "--state", "level=0.5", "--semantics", "paper", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["semantics"] == "paper"
    assert doc["evpi"] == pytest.approx(sum(doc["evpi_by_variable"].values()))


def test_the_joint_evpi_of_thirty_binary_variables_is_refused_naming_them_and_the_size(tmp_path, capsys):
    files = [str(p) for p in many_models(tmp_path, 30)]
    assert main(["voi", *files, "--task", "t", "--state", "level=0.5", "--semantics", "joint"]) == 2
    err = capsys.readouterr().err
    assert err == (f"sensorplan voi: the joint EVPI over v0, v1, v2, v3, v4, v5, v6, v7, ... (30 variables) needs "
                   f"{2 * 2**30} table entries; the limit is {MAX_TABLE_ENTRIES}\n")


def test_a_joint_tree_of_sixteen_variables_is_refused_before_it_is_built(tmp_path, capsys):
    files = [str(p) for p in many_models(tmp_path, 16)]
    assert main(["tree", *files, "--task", "t", "--state", "level=0.5", "--semantics", "joint",
                 "--request", "m0:s0=1"]) == 2
    err = capsys.readouterr().err
    assert "the myopic decision tree over v0" in err and f"the limit is {MAX_TREE_NODES}" in err


def test_the_joint_evpi_below_the_limit_is_exact():
    problem = _binary_problem(10)
    # Brute force: knowing every v_i, go pays sum(+-1) and abort 0; acting now pays 0.
    informed = sum(max(sum(1 if (c >> i) & 1 else -1 for i in range(10)), 0) for c in range(2**10)) / 2**10
    assert evpi(problem, semantics="joint") == pytest.approx(informed)


def test_the_api_refuses_oversized_computations_too():
    problem = _binary_problem(24)
    with pytest.raises(TooLarge, match="the joint EVPI over v0"):
        evpi(problem, semantics="joint")
    with pytest.raises(TooLarge, match="the myopic decision tree"):
        myopic_tree(problem)
    assert math.prod([2] * 24) * 2 > MAX_TABLE_ENTRIES


def test_solving_a_diagram_too_large_is_refused():
    from sensorplan.influence import (ChanceVariable, Decision, InfluenceDiagram, UtilityTable, to_influence_diagram,
                                      uninformed)

    # Independent variables are eliminated one at a time: 23 of them are solved at once.
    problem = _binary_problem(23)
    assert solve(to_influence_diagram(problem)).meu == pytest.approx(uninformed(problem)[1])
    # A decision taken knowing 23 reports has a policy over all of them: 2^24 entries.
    reports = [ChanceVariable(f"x{i}", ("a", "b"), (), np.array([0.5, 0.5])) for i in range(23)]
    utilities = [UtilityTable(f"u{i}", ("d", f"x{i}"), np.array([[1.0, 0.0], [0.0, 1.0]])) for i in range(23)]
    diagram = InfluenceDiagram(reports, [Decision("d", ("go", "stay"), tuple(r.name for r in reports))], utilities)
    with pytest.raises(TooLarge, match="solving the influence diagram"):
        solve(diagram)


def test_a_picture_too_large_to_draw_is_refused_before_anything_is_drawn(capsys, tmp_path):
    """A tree of 4,000 leaves: its picture would be 1116 x 297,720 px (332 megapixels, past what Pillow opens,
    and minutes of drawing); text, json, dot and graphml still give it at once."""
    from sensorplan.influence import render
    from sensorplan.influence.limits import MAX_PICTURE_NODES, MAX_PICTURE_PIXELS, TooLarge
    from sensorplan.influence.trees import add_chance, add_decision, add_terminal, new_tree

    tree = wide_tree(40, 100)
    with pytest.raises(TooLarge, match=f"nodes drawn; the limit is {MAX_PICTURE_NODES}"):
        render.draw(tree, tmp_path / "t.png")
    small = new_tree("tall")
    root = add_decision(small, "d")
    c = add_chance(small, "c", root, branch="a")
    for j in range(MAX_PICTURE_NODES - 10):
        add_terminal(small, float(j), c, branch=f"z{j}", probability=1 / (MAX_PICTURE_NODES - 10))
    width, height = render.picture_size(small)
    assert width * height > MAX_PICTURE_PIXELS
    with pytest.raises(TooLarge, match=r"\(\d+ x \d+ px\) needs \d+ pixels; the limit is"):
        render.draw(small, tmp_path / "t.png")
    assert list(tmp_path.iterdir()) == []


def test_a_tree_too_large_to_draw_is_folded_to_fit_or_refused_naming_the_flags_and_formats_that_work(capsys,
                                                                                                  tmp_path):
    from PIL import Image

    files = [str(p) for p in many_models(tmp_path, 11)]
    argv = ["tree", *files, "--task", "t", "--state", "level=0.5", "--semantics", "joint", "--request", "m0:s0=1"]
    started = time.monotonic()
    assert main([*argv, "--format", "png", "-o", str(tmp_path / "fitted.png")]) == 0
    assert max(Image.open(tmp_path / "fitted.png").size) <= 2100 and time.monotonic() - started < 60
    capsys.readouterr()
    started = time.monotonic()
    assert main([*argv, "--collapse-below", "0", "--format", "png", "-o", str(tmp_path / "t.png")]) == 2
    err = capsys.readouterr().err
    assert "--format png: the tree's picture needs" in err and "fold it with --depth K or --collapse-below P" in err
    assert "--format json, dot, graphml or html" in err
    assert not (tmp_path / "t.png").exists() and time.monotonic() - started < 30
    assert main([*argv, "--format", "json"]) == 0
    assert len(json.loads(capsys.readouterr().out)["nodes"]) > MAX_PICTURE_NODES


def test_a_sensitivity_analysis_is_sized_by_a_timed_valuation_before_it_starts():
    from sensorplan.descriptions.compile import compile_task
    from sensorplan.descriptions.loader import load_library
    from sensorplan.planner.sensitivity import MAX_ANALYSIS_SECONDS, VALUATIONS_PER_PARAMETER, check_analysis

    compiled = compile_task(load_library("factory"), "inspect_machine")
    clock = iter([0.0, 0.01])  # a valuation that takes 10 ms
    fits = int(MAX_ANALYSIS_SECONDS / (VALUATIONS_PER_PARAMETER * 0.01))
    assert check_analysis(compiled, fits, timer=lambda: next(clock)) <= MAX_ANALYSIS_SECONDS
    clock = iter([0.0, 0.01])
    with pytest.raises(TooLarge, match=rf"of {fits + 10} parameters \(a valuation of the task takes 10 ms"):
        check_analysis(compiled, fits + 10, timer=lambda: next(clock))


def test_a_sensitivity_analysis_too_long_is_refused_at_once_and_named_parameters_are_analysed(capsys, tmp_path):
    files = [str(p) for p in many_models(tmp_path, 120)]
    argv = ["sensitivity", *files, "--task", "t", "--state", "level=0.5",
            *(a for i in range(120) for a in ("--request", f"m{i}:s0=1"))]
    started = time.monotonic()
    assert main([*argv, "--json"]) == 2
    err = capsys.readouterr().err
    assert "the one-way analysis of 1202 parameters" in err and "--parameter NAME" in err
    assert time.monotonic() - started < 30
    assert main([*argv, "--parameter", "delta", "--parameter", "P(v7_a)", "--json"]) == 0
    assert [p["name"] for p in json.loads(capsys.readouterr().out)["parameters"]] == ["P(v7_a)", "delta"]
    assert main([*argv, "--parameter", "P(v7_x)"]) == 2
    assert "--parameter 'P(v7_x)': no such parameter; did you mean 'P(v7_" in capsys.readouterr().err


def test_a_tree_too_large_for_its_page_is_refused_naming_the_folding_flags_and_nothing_is_written(capsys, tmp_path):
    files = [str(p) for p in many_models(tmp_path, 11)]
    argv = ["tree", *files, "--task", "t", "--state", "level=0.5", "--semantics", "joint", "--request", "m0:s0=1"]
    page = tmp_path / "t.html"
    assert main([*argv, "--format", "html", "-o", str(page)]) == 2
    err = capsys.readouterr().err
    assert "--format html: the tree's page needs" in err and "fold it with --depth K or --collapse-below P" in err
    assert not page.exists()
    assert main([*argv, "--depth", "2", "--format", "html", "-o", str(page)]) == 0 and page.exists()
