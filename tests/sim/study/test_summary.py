"""Wilson intervals, Table 7.2-style cells and Sobol' indices from a study's rows."""

import math

import pytest
from hypothesis import given, strategies as st

from sensorplan.sim.study.design import StudyDesign
from sensorplan.sim.study.summary import cells, wilson


@pytest.mark.parametrize("k, n, low, high", [
    (9, 10, 0.5958, 0.9821),   # Wilson (1927), as tabulated by Newcombe (1998), table I
    (0, 10, 0.0, 0.2775),
    (10, 10, 0.7225, 1.0),
    (81, 263, 0.2553, 0.3662),  # Newcombe (1998), example (i)
])
def test_the_wilson_interval_gives_the_published_values(k, n, low, high):
    lo, hi = wilson(k, n)
    assert (round(lo, 4), round(hi, 4)) == (low, high)


@given(st.integers(1, 10_000).flatmap(lambda n: st.tuples(st.integers(0, n), st.just(n))))
def test_the_wilson_interval_holds_the_rate_and_stays_in_0_1(case):
    k, n = case
    lo, hi = wilson(k, n)
    assert 0.0 <= lo <= k / n <= hi <= 1.0
    # by brute force: the bounds are where the score statistic equals 1.96
    for bound in (lo, hi):
        if 0.0 < bound < 1.0:
            z = abs(k / n - bound) / math.sqrt(bound * (1 - bound) / n)
            assert z == pytest.approx(1.959963984540054, rel=1e-6)


def test_cells_give_the_most_frequent_sequence_ties_to_the_first_in_order():
    design = StudyDesign("model", (5.0,), (0.05,), 4, 0)
    rows = [{"beta": 5.0, "uncertainty": 0.05, "right": r, "actions": a, "actuator_action": "abort",
             "sensing_time": t} for r, a, t in ((True, "pinger", 1.0), (True, "pinger,beta_est", 2.0),
                                                (False, "pinger,beta_est", 3.0), (True, "pinger", 2.0))]
    (cell,) = cells(rows, design)
    assert (cell.episodes, cell.right, cell.sequence, cell.sequence_count) == (4, 3, "pinger", 2)
    assert cell.sensing_time == 2.0 and (cell.low, cell.high) == wilson(3, 4)


_ROW = st.fixed_dictionaries({
    "beta": st.sampled_from([5.0, 45.0, 90.0]), "uncertainty": st.sampled_from([0.05, 0.4]),
    "right": st.booleans(), "actions": st.sampled_from(["", "pinger", "pinger,beta_est", "finder", "beta_est,finder",
                                                         "camera,lidar", "lidar,camera,pinger"]),
    "actuator_action": st.sampled_from(["go", "abort"]), "sensing_time": st.floats(0, 200)})


def _by_hand(rows, b, u):
    """The cell as one would count it row by row."""
    from collections import Counter

    mine = [r for r in rows if (r["beta"], r["uncertainty"]) == (b, u)]
    sequences = Counter(r["actions"] for r in mine)
    actions = Counter(r["actuator_action"] for r in mine)
    sequence, count = min(sequences.items(), key=lambda kv: (-kv[1], kv[0]), default=("", 0))
    action = min(actions.items(), key=lambda kv: (-kv[1], kv[0]), default=("", 0))[0]
    times = [r["sensing_time"] for r in mine]
    return (len(mine), sum(r["right"] for r in mine), sequence, count, action,
            sum(times) / len(times) if times else None)


@given(st.lists(_ROW, max_size=60))
def test_cells_grouped_in_columns_are_what_counting_row_by_row_gives(rows):
    design = StudyDesign("model", (5.0, 45.0, 90.0), (0.05, 0.4), 1, 0)
    for cell in cells(rows, design):
        n, right, sequence, count, action, time = _by_hand(rows, cell.beta, cell.uncertainty)
        assert (cell.episodes, cell.right, cell.sequence, cell.sequence_count, cell.actuator_action) == \
            (n, right, sequence, count, action)
        assert (math.isnan(cell.sensing_time) if time is None else cell.sensing_time == pytest.approx(time))
        first, first_count, chosen = _modules_by_hand(rows, cell.beta, cell.uncertainty)
        assert (cell.first, cell.first_count, dict(cell.chosen)) == (first, first_count, pytest.approx(chosen))


def _modules_by_hand(rows, b, u):
    """The module granted first most often (ties: the first in order, none counted as ''), and each module's
    share of the episodes that granted it, counted row by row."""
    from collections import Counter

    mine = [r["actions"].split(",") if r["actions"] else [] for r in rows if (r["beta"], r["uncertainty"]) == (b, u)]
    firsts = Counter(a[0] if a else "" for a in mine)
    first, count = min(firsts.items(), key=lambda kv: (-kv[1], kv[0]), default=("", 0))
    shares = Counter(m for a in mine for m in set(a))
    return first, count if first else 0, {m: k / len(mine) for m, k in shares.items()}


@given(st.lists(st.fixed_dictionaries({
    "utility": st.floats(-200, 200), "delta": st.sampled_from([0.5, 1.0, 2.0]), "sensing_cost": st.floats(0, 50),
    "right": st.booleans(), "actions": st.sampled_from(["", "a", "a,b"]), "actuator_action": st.sampled_from(["x", "y"]),
    "sensing_time": st.floats(0, 10)}), max_size=40))
def test_a_task_summary_in_columns_is_what_counting_row_by_row_gives(rows):
    from collections import Counter

    from sensorplan.sim.study.task_study import net_value, summarise

    s = summarise(rows)
    net = [net_value(r) for r in rows]
    assert s.episodes == len(rows) and s.right == sum(r["right"] for r in rows)
    if rows:
        assert s.mean == pytest.approx(sum(net) / len(net), abs=1e-9)
        sequences = Counter(r["actions"] for r in rows)
        assert (s.sequence, s.sequence_count) == min(sequences.items(), key=lambda kv: (-kv[1], kv[0]))
    else:
        assert math.isnan(s.mean) and s.sequence == ""
