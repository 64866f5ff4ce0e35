"""The tornado: each EVSI's exact swing over the range, ranked by it, and a picture whose every text fits."""

import numpy as np
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.text import Text

from sensorplan.descriptions import Request, State
from sensorplan.influence import engines
from sensorplan.planner.sensitivity import Kind, one_way, with_parameter
from sensorplan.planner.sensitivity_plots import tornado_figure
from tests.planner.test_sensitivity import analyse

REQUESTS = [Request("perfect", {"phone": 1}), Request("loose", {"phone": 1})]


def lottery():
    d, c, tokens, modules, params = analyse("lottery", "lottery", State(), REQUESTS)
    results = [one_way(d, c, p, tokens, modules) for p in params.values()]
    valued = engines.valuation(c.problem)
    now = {c.requests[n].model: float(e) for n, e in zip(valued.names, valued.evsi)}
    return c, params, results, now


def test_the_swing_is_the_least_and_most_evsi_over_the_range_as_a_fine_scan_finds_them():
    c, params, results, _ = lottery()
    by_name = {r.parameter.name: r for r in results}
    for name in ("P(mood_good)", "U(L2, mood_good)", "loose: P(angry | mood_bad)", "U(L1, mood_bad)"):
        p = params[name]
        grid = np.linspace(0.9 * p.value, 1.1 * p.value, 2001)
        scan = np.array([engines.valuation(with_parameter(c, p, t).problem).evsi for t in grid])
        for i, label in enumerate(c.problem.sensing):
            model = c.requests[label.name].model
            swing = by_name[name].swing[model]
            step = float(np.max(np.abs(np.diff(scan[:, i])))) + 1e-12  # how far a scan can miss a peak
            assert scan[:, i].max() <= swing.most + 1e-9 and swing.most - scan[:, i].max() <= step
            assert scan[:, i].min() >= swing.least - 1e-9 and scan[:, i].min() - swing.least <= step
            rising, falling = np.all(np.diff(scan[:, i]) >= -1e-9), np.all(np.diff(scan[:, i]) <= 1e-9)
            assert swing.monotone == bool(rising or falling), (name, model)


def test_p_good_moves_both_evsis_most_though_both_ends_fall_and_is_marked_not_monotone():
    _, _, results, now = lottery()
    good = next(r for r in results if r.parameter.name == "P(mood_good)")
    for model in ("loose", "perfect"):
        low, high = good.evsi[model]
        assert low < now[model] and high < now[model] and not good.swing[model].monotone
    fig = tornado_figure(results, now)
    loose = next(ax for ax in fig.axes if ax.get_title(loc="left").startswith("EVSI of loose"))
    labels = [t.get_text() for t in loose.get_yticklabels()]
    assert labels[-1] == "P(mood_good) *"  # the top row: it moves the EVSI most over the range
    changes = [next(r for r in results if r.parameter.name == text.rstrip(" *")).swing["loose"].change(now["loose"])
               for text in labels]
    assert changes == sorted(changes)


def test_costs_and_delta_are_left_out_and_counted():
    _, _, results, now = lottery()
    fig = tornado_figure(results, now)
    fixed = sum(r.parameter.kind in (Kind.COST, Kind.DELTA) for r in results)
    assert fixed >= 2
    for ax in fig.axes:
        labels = {t.get_text() for t in ax.get_yticklabels()}
        assert not {n for n in labels if n.startswith(("cost(", "delta"))}
        assert f"left out: {fixed} costs and Delta" in ax.get_xlabel()


def test_a_panel_of_a_model_worth_nothing_is_one_line():
    d, c, tokens, modules, params = analyse("lottery", "lottery", State(), [Request("loose", {"phone": 1})])
    results = [one_way(d, c, p, tokens, modules) for p in params.values()]
    zero = [type(r)(r.parameter, r.thresholds, {"loose": (0.0, 0.0)},
                    {"loose": type(r.swing["loose"])(0.0, 0.0, True)}) for r in results]
    fig = tornado_figure(zero, {"loose": 0.0})
    (ax,) = fig.axes
    assert not ax.axison and [t.get_text().splitlines()[0] for t in ax.texts] == [
        "EVSI of loose is 0 for every parameter over -10 % .. +10 %"]


def test_no_text_of_a_tornado_is_cut_off():
    _, _, results, now = lottery()
    fig = tornado_figure(results, now)
    FigureCanvasAgg(fig).draw()
    renderer = fig.canvas.get_renderer()
    frame = fig.bbox
    def drawn(t):  # a tick label is drawn only while its tick is in view
        for ax in fig.axes:
            for labels, low_high, index in ((ax.get_xticklabels(), ax.get_xlim(), 0),
                                            (ax.get_yticklabels(), ax.get_ylim(), 1)):
                if t in labels:
                    low, high = sorted(low_high)
                    return low <= t.get_position()[index] <= high
        return True

    texts = [t for t in fig.findobj(Text) if t.get_visible() and t.get_text().strip() and drawn(t)]
    assert len(texts) > 20
    for t in texts:
        box = t.get_window_extent(renderer)
        assert box.x0 >= frame.x0 - 0.5 and box.x1 <= frame.x1 + 0.5, t.get_text()
        assert box.y0 >= frame.y0 - 0.5 and box.y1 <= frame.y1 + 0.5, t.get_text()


def test_the_json_gives_each_evsis_swing(capsys):
    import json

    from sensorplan.cli.main import main
    from tests.planner.test_sensitivity import LOTTERY

    assert main(["sensitivity", *LOTTERY, "--task", "lottery", "--request", "loose:phone=1", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    good = next(p for p in doc["parameters"] if p["name"] == "P(mood_good)")
    swing = good["evsi_swing"]["loose"]
    assert swing["monotone"] is False and swing["most"] > 27.16 > max(good["evsi"]["loose"])
    assert swing["least"] == pytest.approx(min(good["evsi"]["loose"]))


def shoelace(shape):
    x, y = shape[:, 0], shape[:, 1]
    return 0.5 * abs(float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))))


def test_the_two_way_regions_tile_the_picture_and_their_borders_are_where_the_actions_tie():
    from sensorplan.planner.sensitivity_plots import _span, regions

    c, params, _, _ = lottery()
    first, second = params["P(mood_good)"], params["U(L2, mood_good)"]
    found = regions(c, first, second)
    assert set(found) == {"L1", "L2"} and all(len(shapes) == 1 for shapes in found.values())
    (x0, x1), (y0, y1) = _span(first), _span(second)
    assert sum(shoelace(s) for shapes in found.values() for s in shapes) == pytest.approx((x1 - x0) * (y1 - y0))
    border = [(x, y) for x, y in found["L2"][0] if y0 < y < y1]
    assert len(border) > 50
    for x, y in border:
        values = engines.action_values(with_parameter(with_parameter(c, first, x), second, y).problem)
        assert values[0] == pytest.approx(values[1], abs=1e-9)


def test_the_two_way_picture_is_vector_polygons_each_labelled_with_its_action():
    from sensorplan.planner.sensitivity_plots import two_way_figure

    c, params, _, _ = lottery()
    fig = two_way_figure(c, params["P(mood_good)"], params["U(L2, mood_good)"])
    (ax,) = fig.axes
    assert ax.get_images() == []
    assert sorted(p.get_gid() for p in ax.patches) == ["region:L1", "region:L2"]
    assert sorted(t.get_text() for t in ax.texts if t.get_gid() == "label") == ["L1", "L2"]
