"""Chapter 2 end to end: every figure's numbers through the public API."""

import numpy as np
import pytest

from sensorplan.influence import (
    assess,
    decision_tree,
    diagram_evpi,
    diagram_evsi,
    fold_back,
    meu,
    myopic_tree,
    optimal_path,
    propagate_costs,
    solve,
    uninformed,
    values,
)
from sensorplan.influence import examples


def _branch_values(tree, node):
    return {tree.edges[e]["label"]: tree.nodes[e[1]]["value"] for e in tree.out_edges(node)}


def test_fig_2_2_expected_payoffs_are_60_and_206_and_a2_is_chosen():
    tree = examples.two_lotteries_tree()
    assert fold_back(tree) == pytest.approx(206.0)
    assert _branch_values(tree, tree.graph["root"]) == pytest.approx({"a1": 60.0, "a2": 206.0})
    assert optimal_path(tree) == ["a2"]
    diagram = examples.two_lotteries()
    solution = solve(diagram)
    assert solution.meu == pytest.approx(206.0)
    assert solution.action(diagram, "lottery") == "a2"


def test_fig_2_3_folds_back_240_and_254_and_chooses_a4():
    tree = examples.nested_lotteries_tree()
    root_value = fold_back(tree)
    labels = {d["label"]: n for n, d in tree.nodes(data=True)}
    assert tree.nodes[labels["L3"]]["value"] == pytest.approx(240.0)
    assert tree.nodes[labels["L4"]]["value"] == pytest.approx(254.0)
    inner = labels["NN again"]
    assert [tree.edges[e]["label"] for e in tree.out_edges(inner) if tree.edges[e]["optimal"]] == ["a4"]
    assert tree.nodes[inner]["value"] == pytest.approx(254.0)
    # L1 is now worth 0.5 * 254 + 0.5 * 20 = 137, so NN still chooses a2.
    assert tree.nodes[labels["L1"]]["value"] == pytest.approx(137.0)
    assert root_value == pytest.approx(206.0) and optimal_path(tree) == ["a2"]


def test_figs_2_4_and_2_5_ticket_costs_on_branches_or_at_leaves_fold_back_alike():
    on_branches = examples.ticket_costs_tree()
    at_leaves = propagate_costs(on_branches)
    assert fold_back(on_branches) == pytest.approx(106.0)
    assert fold_back(at_leaves) == pytest.approx(106.0)
    leaves = sorted(d["utility"] for _, d in at_leaves.nodes(data=True) if d["kind"] == "terminal")
    assert leaves == [-90.0, 10.0, 90.0, 400.0]
    assert all(c == 0.0 for _, _, c in at_leaves.edges(data="cost"))
    assert optimal_path(on_branches) == optimal_path(at_leaves) == ["a2"]


def test_fig_2_6_perfect_information_is_worth_39_2():
    d = examples.godfather()
    assert d.network.query(["z"], {"lottery": "family"}) == pytest.approx([0.28, 0.72])
    assert meu(d) == pytest.approx(50.0)
    assert solve(d).action(d, "lottery") == "state"
    assert diagram_evpi(d, ["mood"]) == pytest.approx(39.2)
    assert diagram_evsi(d, examples.mr_perfect()) == pytest.approx(39.2)
    tree = examples.information_tree(examples.mr_perfect())
    assert _branch_values(tree, tree.graph["root"]) == pytest.approx({"a_not": 50.0, "a_buy": 89.2})
    assert optimal_path(tree)[0] == "a_buy"


def test_fig_2_7_mr_loose_exact_value_and_the_papers_rounded_77_26():
    d = examples.godfather()
    exact = meu(d) + diagram_evsi(d, examples.mr_loose())
    # Exact from table 2.1: 0.7*0.8*400 - 0.59*... = 77.16, so Mr Loose is worth 27.16.
    assert exact == pytest.approx(77.16, abs=1e-12)
    assert diagram_evsi(d, examples.mr_loose()) == pytest.approx(27.16, abs=1e-12)
    # The paper's 77.26 comes from table 2.2 rounded to two decimals.
    p_report, posterior = values.bayes_rule(np.array([0.7, 0.3]), examples.LOOSE)
    assert np.round(posterior.T, 2) == pytest.approx(examples.LOOSE_POSTERIOR_ROUNDED)
    utility = examples.godfather_problem().utilities["mood"]
    rounded = p_report @ values.report_values(examples.LOOSE_POSTERIOR_ROUNDED.T, utility)
    assert round(float(rounded), 2) == 77.26
    # ... and the posteriors the paper then prints, P(z1 | happy) = 0.38, P(z1 | angry) = 0.136.
    assert 0.4 * examples.LOOSE_POSTERIOR_ROUNDED[0] == pytest.approx([0.38, 0.136])
    tree = examples.information_tree(examples.mr_loose())
    assert _branch_values(tree, tree.graph["root"]) == pytest.approx({"a_not": 50.0, "a_buy": 77.16})


def test_myopic_form_of_the_godfather_gives_the_same_figures():
    problem = examples.godfather_problem()
    assert uninformed(problem) == ("state", pytest.approx(50.0))
    perfect, loose = assess(problem, "perfect"), assess(problem, "loose")
    assert (perfect.eu_informed, perfect.evsi) == (pytest.approx(89.2), pytest.approx(39.2))
    assert (loose.eu_informed, loose.evsi) == (pytest.approx(77.16), pytest.approx(27.16))
    # Buy from Loose rather than Perfect if he is more than 89.2 - 77.16 = 12.04 cheaper.
    assert perfect.eu_informed - loose.eu_informed == pytest.approx(12.04)
    tree = myopic_tree(problem, criterion="cost")
    assert _branch_values(tree, tree.graph["root"]) == pytest.approx({"A0": 50.0, "perfect": 89.2, "loose": 77.16})


def test_full_tree_of_each_chapter_2_diagram_folds_back_to_its_meu():
    d = examples.godfather()
    for diagram in (examples.two_lotteries(), d, d.with_observation(["loose"], extra=[examples.mr_loose()])):
        assert decision_tree(diagram).nodes[0]["value"] == pytest.approx(meu(diagram))


CHAPTER2_TABLE = [  # (figure, quantity, the paper's number, ours: by hand from the paper's tables)
    ("2.2", "EU(a1), lottery L1", 60.0, 60.0),
    ("2.2", "EU(a2), lottery L2", 206.0, 206.0),
    ("2.2", "MEU of the influence diagram", 206.0, 206.0),
    ("2.3", "EU(L3)", 240.0, 240.0),
    ("2.3", "EU(L4), chosen: a4", 254.0, 254.0),
    ("2.3", "EU at the root, still a2", 206.0, 206.0),
    ("2.4", "EU(a1) less the $10 ticket", 50.0, 50.0),
    ("2.4", "EU(a2) less the $100 ticket", 106.0, 106.0),
    ("2.5", "EU with costs moved to the leaves", 106.0, 106.0),
    ("2.6", "P(z1) of the family lottery, mood unknown", 0.28, 0.28),
    ("2.6", "EU(a_not): play without information", 50.0, 50.0),
    ("2.6", "EU(a_buy): buy Mr Perfect's information", 89.2, 89.2),
    ("2.6", "worth of perfect information", 39.2, 39.2),
    ("2.7", "P(happy)", 0.59, 0.59),
    ("2.7", "P(angry)", 0.41, 0.41),
    ("2.7", "P(good | happy), table 2.2", 0.95, 0.56 / 0.59),
    ("2.7", "P(good | angry), table 2.2", 0.34, 0.14 / 0.41),
    ("2.7", "EU buying from Mr Loose, from table 2.2 as printed", 77.26, 77.258),
    ("2.7", "EU buying from Mr Loose, exact from table 2.1", 77.26, 77.16),
    ("2.7", "most worth paying Mr Loose, exact", 27.26, 27.16),
]


def test_chapter2_results_are_the_papers_figures_in_order():
    results = examples.chapter2_results()
    assert [(r.figure, r.quantity, r.paper) for r in results] == [row[:3] for row in CHAPTER2_TABLE]
    assert [r.computed for r in results] == pytest.approx([row[3] for row in CHAPTER2_TABLE], abs=1e-9)
    assert [r.match for r in results] == [True] * 18 + [False] * 2
    assert {r.note for r in results[6:9]} == {"fig. 2.2's EU less the ticket (sec. 2.4)"}
    assert {r.note for r in results[-2:]} == {"the paper rounds table 2.2 to two decimals"}
    assert not any(r.note for r in results[:6] + results[9:18])


def test_chapter2_results_match_the_paper_except_where_it_rounds():
    results = examples.chapter2_results()
    mismatched = {r.quantity for r in results if not r.match}
    assert all("exact" in q for q in mismatched)
    assert all(r.note for r in results if not r.match)


L1_BRANCHES = [("L1", "$100", 0.5, 0.0, "100", "terminal"), ("L1", "$20", 0.5, 0.0, "20", "terminal")]
L2_BRANCHES = [("L2", "$500", 0.4, 0.0, "500", "terminal"), ("L2", "$10", 0.6, 0.0, "10", "terminal")]
FIGURES = {  # (from, branch, probability, cost, to, kind) in depth-first order, as the paper draws them
    "2.2": [("NN", "a1", None, 0.0, "L1", "chance"), *L1_BRANCHES,
            ("NN", "a2", None, 0.0, "L2", "chance"), *L2_BRANCHES],
    "2.3": [("NN", "a1", None, 0.0, "L1", "chance"), ("L1", "upper", 0.5, 0.0, "NN again", "decision"),
            ("NN again", "a3", None, 0.0, "L3", "chance"), ("L3", "$1500", 0.1, 0.0, "1500", "terminal"),
            ("L3", "$100", 0.9, 0.0, "100", "terminal"), ("NN again", "a4", None, 0.0, "L4", "chance"),
            ("L4", "$800", 0.3, 0.0, "800", "terminal"), ("L4", "$20", 0.7, 0.0, "20", "terminal"),
            ("L1", "$20", 0.5, 0.0, "20", "terminal"), ("NN", "a2", None, 0.0, "L2", "chance"), *L2_BRANCHES],
    "2.4": [("NN", "a1", None, 10.0, "L1", "chance"), *L1_BRANCHES,
            ("NN", "a2", None, 100.0, "L2", "chance"), *L2_BRANCHES],
}


@pytest.mark.parametrize("figure", FIGURES)
def test_the_figure_trees_are_drawn_as_the_paper_draws_them(figure):
    import networkx as nx

    tree = examples.figure_tree(figure)
    root = tree.graph["root"]
    assert tree.graph["name"] == f"fig. {figure}"
    assert (tree.nodes[root]["label"], tree.nodes[root]["kind"]) == ("NN", "decision")
    drawn = [(tree.nodes[u]["label"], tree.edges[u, v]["label"], tree.edges[u, v].get("probability"),
              tree.edges[u, v]["cost"], tree.nodes[v]["label"], tree.nodes[v]["kind"]) for u, v in nx.dfs_edges(tree, root)]
    assert drawn == FIGURES[figure]


def test_the_chapter2_diagrams_value_each_choice_as_the_trees_do_and_name_what_the_paper_names():
    from sensorplan.influence import decision_tree

    tree = decision_tree(examples.two_lotteries())
    root = tree.graph["root"]
    eu = {tree.edges[e]["label"]: tree.nodes[e[1]]["value"] for e in tree.out_edges(root)}
    assert eu == pytest.approx({"a1": 60.0, "a2": 206.0})
    assert [u.name for u in examples.two_lotteries().utilities] == ["prize"]
    assert [u.name for u in examples.godfather().utilities] == ["prize"]
    assert examples.mr_perfect().name == "perfect"
    loose = examples.godfather_problem().sensory_action("loose")
    assert loose.reports == ("happy", "angry") and loose.variables == ("mood",)
    informed = examples.information_tree(examples.mr_perfect())
    top = informed.graph["root"]
    assert informed.nodes[top]["label"] == "NN"
    assert sorted(informed.edges[e]["label"] for e in informed.out_edges(top)) == ["a_buy", "a_not"]
