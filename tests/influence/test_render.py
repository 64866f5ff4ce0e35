"""Outlines and pictures of decision trees."""

import shutil
import xml.etree.ElementTree as ET

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sensorplan.influence import render
from sensorplan.influence.examples import figure_tree


def test_outline_shows_values_optimal_branches_and_probability_times_utility():
    text = render.outline(figure_tree("2.3"))
    lines = text.splitlines()
    assert lines[0] == "[] NN  EU=206"
    assert any(line.strip().startswith("*-a4") and "EU=254" in line for line in lines)
    assert any("-$1500  p=0.1  -> U=1500  p*U=150" in line for line in lines)
    assert [line.strip().split()[0] for line in lines if line.strip().startswith("*-")] == ["*-a4", "*-a2"]
    assert "-0" not in text.replace("-0.", "")


def test_outline_of_myopic_tree_shows_ratios_and_delta():
    from sensorplan.influence import myopic_tree
    from sensorplan.influence.examples import godfather_problem

    text = render.outline(myopic_tree(godfather_problem()))
    assert text.splitlines()[0] == "[] sensory action  EU=89.2  ratio=39.2 (delta=0)"
    assert "*-perfect  cost=1  ratio=39.2" in text
    assert "-loose  cost=1  ratio=27.16" in text


@pytest.mark.parametrize("fmt", ["png", "svg"])
def test_matplotlib_draws_a_valid_picture_without_graphviz(fmt, tmp_path):
    path = tmp_path / f"tree.{fmt}"
    assert render.draw(figure_tree("2.7"), path, engine="matplotlib") == "matplotlib"
    data = path.read_bytes()
    if fmt == "png":
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000
    else:
        root = ET.fromstring(data)
        assert root.tag.endswith("svg")


def test_auto_engine_uses_dot_only_when_installed(tmp_path):
    engine = render.draw(figure_tree("2.2"), tmp_path / "t.png")
    assert engine == ("dot" if shutil.which("dot") else "matplotlib")


def test_dot_engine_without_graphviz_and_unknown_suffix_are_refused(tmp_path):
    if shutil.which("dot") is None:
        with pytest.raises(ValueError, match="not installed"):
            render.draw(figure_tree("2.2"), tmp_path / "t.png", engine="dot")
    with pytest.raises(ValueError, match="png or .svg"):
        render.draw(figure_tree("2.2"), tmp_path / "t.gif")


def _door_tree():
    from sensorplan.descriptions import Request, State, compile_task, load_library
    from sensorplan.influence import myopic_tree

    requests = [Request("pinger_sonars", {"sonars": 1}), Request("finder_sonars", {"vehicle": 100, "sonars": 100}),
                Request("beta_est_linestriper", {"vehicle": 8, "sonars": 8, "linestriper": 8})]
    return myopic_tree(compile_task(load_library("door"), "door_traverser", State({"uncertainty": 0.18, "heading_uncertainty": 2.0}),
                                    requests).problem)


def _plans_tree():
    from sensorplan.descriptions import Request, State, compile_task, load_library
    from sensorplan.influence.lookahead import myopic_plan, optimal_plan, plans_tree

    requests = [Request("pinger_sonars", {"sonars": 1}), Request("finder_sonars", {"vehicle": 100, "sonars": 100}),
                Request("beta_est_linestriper", {"vehicle": 8, "sonars": 8, "linestriper": 8})]
    problem = compile_task(load_library("door"), "door_traverser",
                           State({"uncertainty": 0.18, "heading_uncertainty": 2.0}), requests).problem
    return plans_tree(optimal_plan(problem), myopic_plan(problem), "plans")


@pytest.mark.parametrize("which", ["2.2", "2.3", "2.4", "2.5", "2.6", "2.7", "door", "door folded", "plans"])
def test_no_text_of_a_tree_picture_overlaps_another(which):
    import itertools

    from matplotlib.backends.backend_agg import FigureCanvasAgg

    makers = {"door": _door_tree, "door folded": lambda: render.fitted(_door_tree()), "plans": _plans_tree}
    tree = makers[which]() if which in makers else figure_tree(which)
    fig = render.figure(tree)
    FigureCanvasAgg(fig).draw()
    renderer = fig.canvas.get_renderer()
    boxes = [(t.get_text(), t.get_window_extent(renderer)) for t in fig.axes[0].texts]
    assert len(boxes) == 2 * tree.number_of_nodes() - 1  # a label per node, a caption per branch
    clashes = [(a, b) for (a, box_a), (b, box_b) in itertools.combinations(boxes, 2) if box_a.overlaps(box_b)]
    assert clashes == []


def test_an_svg_picture_keeps_its_text_as_text(tmp_path):
    path = tmp_path / "door.svg"
    render.draw(_door_tree(), path, engine="matplotlib")
    texts = "".join("".join(e.itertext()) for e in ET.parse(path).iter() if e.tag.endswith("text"))
    for label in ("sensory action", "pinger_sonars:sonars=1", "actuator action", "EU=1.5"):
        assert label in texts


FIG_2_4_OUTLINE = """\
[] NN  EU=106
   -a1  cost=10  () L1  EU=60
     -$100  p=0.5  -> U=100  p*U=50
     -$20  p=0.5  -> U=20  p*U=10
  *-a2  cost=100  () L2  EU=206
     -$500  p=0.4  -> U=500  p*U=200
     -$10  p=0.6  -> U=10  p*U=6
"""

BASIC_LEGEND = [
    "legend:",
    "  []  a decision: the branch marked * is taken (the Bayes decision rule, eq. 2.4-2.5)",
    "  ()  a chance node: its EU is the mean of its branches weighted by their p (eq. 2.3)",
    "  ->  a leaf: U is its utility, p*U what it adds to the EU above it",
]
RATIO_LEGEND = [
    "  at the sensory-action root each request scores its ratio EVSI / cost (eq. 4.4) and A0, acting",
    "  now, scores Delta (eq. 4.3); the best score is taken, so a request is chosen when its ratio",
    "  beats Delta, and the root's EU is the chosen branch's",
]
PAPER_LEGEND = [
    "  paper semantics: a request's branch is valued over its own variable only (fig. 4.4), so its",
    "  EU is not on the scale of A0's EU over all variables; compare ratios (--semantics joint",
    "  values every branch over all variables)",
]


def test_fig_2_4_outlines_with_the_tickets_on_their_branches_and_the_bayes_choice_starred():
    from sensorplan.influence import examples, fold_back

    tree = examples.ticket_costs_tree()
    fold_back(tree)
    assert render.outline(tree) == FIG_2_4_OUTLINE


@pytest.mark.parametrize("semantics", ["paper", "joint"])
def test_the_legend_explains_the_ratio_rule_on_a_myopic_tree_and_paper_semantics_where_it_applies(semantics):
    from sensorplan.influence import myopic_tree
    from sensorplan.influence.examples import godfather_problem

    assert render.legend(figure_tree("2.2")).splitlines() == BASIC_LEGEND
    tree = myopic_tree(godfather_problem(), semantics)
    expected = BASIC_LEGEND + RATIO_LEGEND + (PAPER_LEGEND if semantics == "paper" else [])
    assert render.legend(tree) == "\n".join(expected) + "\n"
    lines = render.outline(tree).splitlines()
    assert "   -A0  ratio=0  [] actuator action  EU=50" in lines
    assert "     -happy  p=0.59  [] actuator action  EU=96.0339" in lines  # 106 P(good | happy) - 90 P(bad | happy)
    assert "         -good  p=0.949153  -> U=106  p*U=100.61" in lines


@settings(max_examples=200, deadline=None)
@given(st.lists(st.sampled_from(["ab", "pinger_sonars:sonars=1", "+", ", ", " ", "x" * 30, "door"]), max_size=12),
       st.integers(5, 40))
def test_a_caption_wraps_only_after_a_plus_a_comma_or_a_space_and_loses_nothing(pieces, width):
    text = "".join(pieces)
    lines = render._wrapped(text, width)
    assert all(line and line == line.strip() for line in lines)
    at = 0
    for line in lines:  # each line is the text's next piece, after the spaces at a break
        while text[at] == " ":
            at += 1
        assert text.startswith(line, at)
        at += len(line)
        assert at == len(text) or line.endswith(("+", ",")) or text[at] == " "
    assert text[at:].strip() == ""
    for line in lines:  # a line runs over only when one piece alone is longer
        assert len(line) <= width or not any(mark in line[:-1] for mark in "+, ")


def test_a_picture_caption_is_the_wrapped_label_over_its_numbers():
    assert render._wrapped("pinger_sonars:sonars=1+vehicle=100, beta_est", 26) == [
        "pinger_sonars:sonars=1+", "vehicle=100, beta_est"]
    assert render._wrapped("abab+ ab", 5) == ["abab+", "ab"]
    assert render._picture_caption({"label": "good", "probability": 0.70001, "cost": 2.5}) == "good\np=0.7  cost=2.5"
    assert render._picture_caption({"label": "a1"}) == "a1"
    assert render._picture_caption({"label": "a1", "score": 39.2}) == "a1\nratio=39.2"


def test_a_tree_picture_puts_leaves_one_apart_and_each_parent_midway_between_its_outer_children():
    tree = figure_tree("2.3")
    position = render._layout(tree)
    root = tree.graph["root"]
    assert position[root][0] == 0.0
    leaves = [n for n in tree if tree.out_degree(n) == 0]
    assert sorted(-position[n][1] for n in leaves) == [float(k) for k in range(len(leaves))]
    for node in tree:
        children = list(tree.successors(node))
        for child in children:
            assert position[child][0] == position[node][0] + 1.0
        if children:
            assert position[node][1] == (position[children[0]][1] + position[children[-1]][1]) / 2


def test_a_tree_picture_draws_the_chosen_branches_bold_the_others_grey_and_every_node_where_it_stands():
    from matplotlib.colors import to_rgba

    tree = figure_tree("2.3")
    fig = render.figure(tree)
    (ax,) = fig.axes
    position = render._layout(tree)
    lines = ax.lines
    assert len(lines) == tree.number_of_edges()
    for line, (u, v, e) in zip(lines, tree.edges(data=True)):
        (x0, y0), (x1, y1) = position[u], position[v]
        assert list(line.get_xdata()) == [x0, x0 + 0.25, x1] and list(line.get_ydata()) == [y0, y1, y1]
        if e.get("optimal"):
            assert (line.get_linewidth(), to_rgba(line.get_color())) == (2.2, to_rgba("black"))
        elif e.get("optimal") is False:
            assert (line.get_linewidth(), to_rgba(line.get_color())) == (0.9, to_rgba("0.65"))
        else:  # a chance branch: thin and black
            assert (line.get_linewidth(), to_rgba(line.get_color())) == (0.9, to_rgba("black"))
    assert sum(line.get_linewidth() == 2.2 for line in lines) == 2  # a4 under L1, a2 at the root
    captions = {t.get_text() for t in ax.texts if t.get_gid() == "node"}
    assert {"NN  EU=206", "L3  EU=240", "NN again  EU=254", "1500"} <= captions
    assert ax.get_xlim() == (-0.8, max(x for x, _ in position.values()) + 0.8)
    width, height = fig.get_size_inches()
    leaves = sum(tree.out_degree(n) == 0 for n in tree)
    depth = max(x for x, _ in position.values()) + 1  # five columns: NN, L1, NN again, L3, the leaves
    assert depth == 5 and (width, height) == pytest.approx((2.6 * depth + 1.5, 0.62 * leaves + 1.0))


def caption(fig):
    from matplotlib.text import Text

    return next(a for a in fig.axes[0].get_children() if isinstance(a, Text) and a.get_gid() == "caption")


@pytest.mark.parametrize("which", ["plans", "door folded"])
def test_a_pictures_title_lies_inside_the_picture(which):
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    tree = _plans_tree() if which == "plans" else render.fitted(_door_tree())
    fig = render.figure(tree)
    FigureCanvasAgg(fig).draw()
    renderer = fig.canvas.get_renderer()
    title = caption(fig)
    box, frame = title.get_window_extent(renderer), fig.bbox
    assert title.get_text() and box.x0 >= frame.x0 and box.x1 <= frame.x1 and box.y1 <= frame.y1


def test_a_plans_picture_names_the_action_or_request_at_every_node_and_titles_the_gap():
    tree = _plans_tree()
    fig = render.figure(tree)
    texts = [t.get_text() for t in fig.axes[0].texts if t.get_gid() == "node"]
    leaves = [n for n in tree if tree.out_degree(n) == 0]
    assert sum(t.startswith("act ") for t in texts) == len(leaves)
    inner = [d for n, d in tree.nodes(data=True) if tree.out_degree(n) and n != tree.graph["root"]]
    assert all(d["label"].startswith("sense ") for d in inner if d["kind"] == "chance")
    assert "gap" in caption(fig).get_text() and "optimal" in caption(fig).get_text()
