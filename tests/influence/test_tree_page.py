"""A tree's HTML page: self-contained, safe with any label, and working in a real headless Chromium."""

import json
import os
import re
import shutil
import sys
import time
from html.parser import HTMLParser
from pathlib import Path

import pytest

from sensorplan.influence import fold_back, render, tree_page
from sensorplan.influence.examples import figure_tree
from sensorplan.influence.limits import MAX_PAGE_NODES, TooLarge
from sensorplan.influence.trees import add_chance, add_decision, add_terminal, new_tree
from support.wide_trees import wide_tree

CHROMIUM, DRIVER = shutil.which("chromium"), shutil.which("chromedriver")


class Parts(HTMLParser):
    """Every element's tag and attributes, and each script's text."""

    def __init__(self):
        super().__init__()
        self.tags, self.scripts, self._in_script = [], [], None

    def handle_starttag(self, tag, attrs):
        self.tags.append((tag, dict(attrs)))
        if tag == "script":
            self._in_script = dict(attrs)
            self.scripts.append([dict(attrs), ""])

    def handle_endtag(self, tag):
        if tag == "script":
            self._in_script = None

    def handle_data(self, data):
        if self._in_script is not None:
            self.scripts[-1][1] += data


def parts(page):
    parser = Parts()
    parser.feed(page)
    return parser


def test_the_page_fetches_nothing_and_says_so_in_its_security_policy():
    page = tree_page.page(figure_tree("2.6"))
    found = parts(page)
    assert not [attrs for _, attrs in found.tags if "src" in attrs or "href" in attrs]
    assert [tag for tag, _ in found.tags].count("link") == 0
    policy = next(attrs["content"] for tag, attrs in found.tags if attrs.get("http-equiv") == "Content-Security-Policy")
    assert "default-src 'none'" in policy
    assert not re.search(r"https?://[^\s\"']*\.(js|css)", page)


def test_the_pages_data_holds_every_node_with_its_numbers():
    tree = figure_tree("2.6")
    found = parts(tree_page.page(tree))
    data = json.loads(next(text for attrs, text in found.scripts if attrs.get("id") == "tree-data"))
    assert len(data["nodes"]) == tree.number_of_nodes() and data["root"] == tree.graph["root"]
    by_id = {n["id"]: n for n in data["nodes"]}
    for node, attributes in tree.nodes(data=True):
        assert by_id[node]["eu"] == f"{attributes['value']:.6g}"
        assert by_id[node]["kind"] == attributes["kind"]
    for u, v, attributes in tree.edges(data=True):
        assert by_id[v]["parent"] == u and by_id[v]["optimal"] == attributes.get("optimal")
        if "probability" in attributes:
            assert by_id[v]["p"] == f"{attributes['probability']:.6g}"
            assert f"P = {attributes['probability']:.6g}" in by_id[v]["title"]


@pytest.mark.parametrize("label", ["</script><script>alert(1)</script>", "<!-- x", "\u2028 & <b>", "\"'`"])
def test_a_hostile_label_stays_data(label):
    tree = new_tree(label)
    root = add_decision(tree, label)
    chance = add_chance(tree, label, root, branch=label)
    add_terminal(tree, 1.0, chance, branch=label, probability=1.0)
    fold_back(tree)
    page = tree_page.page(tree)
    found = parts(page)
    assert len(found.scripts) == 3  # the library, the data, the page's script: none injected
    data = json.loads(next(text for attrs, text in found.scripts if attrs.get("id") == "tree-data"))
    assert {n["branch"] for n in data["nodes"]} == {"", label}
    assert f"<title>{label}" not in page


def test_a_page_of_more_nodes_than_its_limit_is_refused_before_it_is_built():
    tree = new_tree()
    root = add_chance(tree, "many")
    for k in range(MAX_PAGE_NODES):
        add_terminal(tree, 1.0, root, branch=str(k), probability=1.0 / MAX_PAGE_NODES)
    with pytest.raises(TooLarge, match="the tree's page"):
        tree_page.page(tree)


@pytest.fixture
def browser():
    if not (CHROMIUM and DRIVER):
        missing = "the system's Chromium and ChromeDriver are not installed (.ci/run installs them)"
        if os.environ.get("SENSORPLAN_BROWSER_TESTS") == "required":
            pytest.fail(missing)
        pytest.skip(missing)
    sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "tools"))
    from gallery import chromium

    driver = chromium()
    yield driver
    driver.quit()


def shown(driver):
    return int(driver.find_element("id", "status").get_attribute("data-shown"))


def click_node(driver, node):
    from selenium.webdriver.common.action_chains import ActionChains

    where = driver.execute_script("return window.sensorplanTree.position(arguments[0])", node)
    canvas = driver.find_element("css selector", "#tree canvas")
    box = canvas.rect
    ActionChains(driver).move_to_element_with_offset(canvas, where["x"] - box["width"] / 2,
                                                     where["y"] - box["height"] / 2).click().perform()


def wait_for(condition, seconds=10.0):
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        if condition():
            return True
        time.sleep(0.05)
    return condition()


def test_in_chromium_the_page_loads_offline_shows_the_root_eu_and_a_click_folds_and_unfolds(browser, tmp_path):
    from sensorplan.descriptions import Request, State, compile_task, load_library
    from sensorplan.influence import myopic_tree

    problem = compile_task(load_library("clinic"), "clinic", State({}),
                           [Request("xray_film", {"xray_machine": 1}), Request("interview_nurse", {"nurse": 5})]).problem
    tree = myopic_tree(problem)
    path = tmp_path / "tree.html"
    path.write_text(tree_page.page(tree), encoding="utf-8")
    browser.get(path.as_uri())
    assert wait_for(lambda: browser.execute_script("return !!window.sensorplanTree"))
    root_eu = tree.nodes[tree.graph["root"]]["value"]
    assert f"EU at the root: {root_eu:.6g}" in browser.find_element("id", "root-eu").text
    assert shown(browser) == tree.number_of_nodes()
    fetched = browser.execute_script("return performance.getEntriesByType('resource').map(e => e.name)")
    assert fetched == []
    request = next(v for _, v, d in tree.out_edges(tree.graph["root"], data=True) if d.get("optimal"))
    below = len(__import__("networkx").descendants(tree, request))
    click_node(browser, request)
    assert wait_for(lambda: shown(browser) == tree.number_of_nodes() - below)
    link = browser.find_element("css selector", "#selected a")
    assert link.get_attribute("href").endswith(f"#node-{request}")
    assert "selected" in browser.find_element("id", f"node-{request}").get_attribute("class")
    click_node(browser, request)
    assert wait_for(lambda: shown(browser) == tree.number_of_nodes())
    errors = [e for e in browser.get_log("browser") if e["level"] == "SEVERE"]
    assert errors == []


def test_in_chromium_a_large_tree_opens_folded_to_a_few_hundred_nodes(browser, tmp_path):
    tree = wide_tree(30, 20)
    path = tmp_path / "wide.html"
    path.write_text(tree_page.page(tree), encoding="utf-8")
    browser.get(path.as_uri())
    assert wait_for(lambda: browser.execute_script("return !!window.sensorplanTree"))
    assert shown(browser) == 31  # the root and its 30 chance nodes, each folded
    assert render.fitted(tree).graph["folded"]  # the picture of it folds too
