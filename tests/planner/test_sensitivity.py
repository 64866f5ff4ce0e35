"""One-way sensitivity: exact thresholds, checked by hand on chapter 2 and against a fine scan."""

import json
import math

import numpy as np
import pytest

from sensorplan.cli.main import main
from sensorplan.descriptions import Request, State, compile_task, library_files, load_library, take_report
from sensorplan.descriptions.evidence import virtual_evidence
from sensorplan.planner.sensitivity import _decisions, one_way, parameters, with_parameter

LOTTERY = [str(p) for p in library_files("lottery")]


def analyse(kind, task, state, requests):
    d = load_library(kind)
    c = compile_task(d, task, state, requests)
    tokens = {n: s.tokens for n, s in d.sensors.items()}
    modules = {label: d.models[r.model].module(d.task(task).module_set()) for label, r in c.requests.items()}
    return d, c, tokens, modules, {p.name: p for p in parameters(d, task, c)}


def test_the_chapter_2_thresholds_by_hand():
    d, c, tokens, modules, params = analyse("lottery", "lottery", State(), [])
    good = one_way(d, c, params["P(mood_good)"], tokens, modules)
    assert [(t.decision, t.before, t.after) for t in good.thresholds] == [("act_now", "L1", "L2")]
    assert good.thresholds[0].at == pytest.approx(140 / 196, abs=1e-12)
    family = one_way(d, c, params["U(L2, mood_good)"], tokens, modules)
    assert [t.at for t in family.thresholds] == [pytest.approx(110.0, abs=1e-9)]


def scanned_changes(c, p, tokens, modules, points):
    # The fast engine: the scan's 801 points per parameter; the engines agree elsewhere (test_engines.py).
    states = [_decisions(with_parameter(c, p, t), tokens, modules, c.problem.semantics, "fast") for t in points]
    return [(a, b) for a, b, s, u in zip(points, points[1:], states, states[1:]) if s != u]


CASES = [
    ("lottery", "lottery", State(), [Request("perfect", {"phone": 1.0}), Request("loose", {"phone": 1.0})]),
    ("door", "door_traverser", State({"uncertainty": 0.18, "heading_uncertainty": 2.0}),
     [Request("beta_est_linestriper", {"vehicle": 8, "sonars": 8, "linestriper": 8}),
      Request("finder_sonars", {"vehicle": 100, "sonars": 100}), Request("pinger_sonars", {"sonars": 0.5})]),
    ("night_door", "night_door", State(),
     [Request("clock_watch", {"lights": 0.2}), Request("beta_est_linestriper", {"vehicle": 2.0, "linestriper": 2.0}),
      Request("pinger_sonars", {"sonars": 0.5})]),
]
# The night door again, given virtual evidence on the door and, after it, a report of the clock watch.
_NIGHT = load_library("night_door")
_EVIDENCE = virtual_evidence(_NIGHT.variables(_NIGHT.task("night_door")), "night_door", "door",
                             [("door_open", 0.7), ("door_closed", 0.4)])
CASES.append(("night_door", "night_door",
              take_report(_NIGHT, "night_door", State(findings=(_EVIDENCE,)), "pinger_sonars", "up"),
              [Request("clock_watch", {"lights": 0.2}), Request("beta_est_linestriper",
                                                                 {"vehicle": 2.0, "linestriper": 2.0})]))


@pytest.mark.parametrize("case", range(len(CASES)))
def test_every_change_a_fine_scan_finds_is_a_threshold_and_every_threshold_a_change(case):
    d, c, tokens, modules, params = analyse(*CASES[case])
    for p in params.values():
        result = one_way(d, c, p, tokens, modules, engine="fast")
        low = p.low if math.isfinite(p.low) else p.value - 4 * max(abs(p.value), 1.0)
        high = p.high if math.isfinite(p.high) else p.value + 4 * max(abs(p.value), 1.0)
        points = np.linspace(low + 1e-9, high - 1e-9, 801)
        at = [t.at for t in result.thresholds]
        for a, b in scanned_changes(c, p, tokens, modules, points):
            assert any(a <= t <= b for t in at), (p.name, a, b, at)
        for t in result.thresholds:  # the decision really differs just either side
            eps = 1e-7 * max(1.0, abs(t.at))
            before = _decisions(with_parameter(c, p, t.at - eps), tokens, modules, c.problem.semantics, "fast")
            after = _decisions(with_parameter(c, p, t.at + eps), tokens, modules, c.problem.semantics, "fast")
            assert before[t.decision] == t.before and after[t.decision] == t.after, (p.name, t)


def test_the_json_names_every_parameter_where_it_is_written(capsys, tmp_path):
    plot = tmp_path / "tornado.png"
    assert main(["sensitivity", *LOTTERY, "--task", "lottery", "--request", "loose:phone=1", "--json",
                 "--plot", str(plot)]) == 0
    doc = json.loads(capsys.readouterr().out)
    by_name = {p["name"]: p for p in doc["parameters"]}
    assert {"P(mood_good)", "U(L2, mood_good)", "loose: P(happy | mood_good)", "cost(phone)", "delta"} <= set(by_name)
    good = by_name["P(mood_good)"]
    assert good["file"].endswith("lottery.desc") and good["value"] == 0.7 and not good["evaluated"]
    assert good["act_now_range"] == [0.0, pytest.approx(140 / 196)]
    assert by_name["U(L2, mood_good)"]["act_now_range"] == [None, pytest.approx(110.0)]
    act_now = [t for t in good["thresholds"] if t["decision"] == "act_now"]
    assert act_now == [{"at": pytest.approx(140 / 196), "decision": "act_now", "from": "L1", "to": "L2"}]
    low, high = by_name["loose: P(happy | mood_good)"]["evsi"]["loose"]
    assert low < 27.16 < high
    assert by_name["cost(phone)"]["evaluated"]   # a cost function of stime
    assert plot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize("argv, message", [
    (["--two-way", "P(mood_good)", "U(L2, mood_god)", "--plot", "x.png"], "did you mean 'U(L2, mood_good)'?"),
    (["--two-way", "P(mood_good)", "delta"], "give --plot FILE.png"),
    (["--plot", "x.svg"], "ending in .png"),
    (["--two-way", "delta", "delta", "--plot", "x.png"], "give two different parameters"),
])
def test_bad_sensitivity_command_lines_exit_2(capsys, tmp_path, argv, message):
    argv = [a if a != "x.png" else str(tmp_path / "x.png") for a in argv]
    code = main(["sensitivity", *LOTTERY, "--task", "lottery", *argv])
    err = capsys.readouterr().err
    assert code == 2 and message in err


def test_the_two_way_picture_is_drawn(tmp_path):
    path = tmp_path / "regions.png"
    assert main(["sensitivity", *LOTTERY, "--task", "lottery", "--two-way", "P(mood_good)", "U(L2, mood_good)",
                 "--plot", str(path)]) == 0
    assert path.stat().st_size > 5000


def test_a_networks_parameters_are_its_priors_conditional_priors_utilities_and_tables_over_several_states():
    d, c, tokens, modules, params = analyse(*CASES[2])
    assert {"P(is_night)", "P(door_open | is_night)", "P(door_closed | is_day)", "U(go, pos_wrong)",
            "beta_est_linestriper: P(up | door_open, pos_cor)", "clock_watch: P(night_seen | is_night)", "delta",
            "cost(lights)"} <= set(params)
    assert params["P(door_open | is_night)"].value == pytest.approx(0.2)
    assert params["P(door_open | is_night)"].where.file.endswith("night_door.desc")
    # In joint semantics, reading the clock is worth its cost only while the night is uncertain enough.
    clock = one_way(d, c, params["P(is_night)"], tokens, modules, "joint", "fast")
    assert any(t.decision == "grant:clock_watch" for t in clock.thresholds)


def test_under_evidence_the_thresholds_are_exact_where_the_decisions_change():
    """EU x P(e) is linear in one parameter, so each threshold is where the decision changes, to 1e-7."""
    d, c, tokens, modules, params = analyse(*CASES[3])
    clock = one_way(d, c, params["P(is_night)"], tokens, modules, "joint", "fast")
    assert clock.thresholds
    for t in clock.thresholds:
        eps = 1e-7 * max(1.0, abs(t.at))
        before = _decisions(with_parameter(c, params["P(is_night)"], t.at - eps), tokens, modules, "joint", "fast")
        after = _decisions(with_parameter(c, params["P(is_night)"], t.at + eps), tokens, modules, "joint", "fast")
        assert before[t.decision] != after[t.decision]
