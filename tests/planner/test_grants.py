"""The grant rule: ranking by ratio, Delta, tokens and whole sensor sets (sec. 4.2-4.4)."""

from dataclasses import dataclass

from hypothesis import given
from hypothesis import strategies as st

from sensorplan.planner.grants import Decision, allocate


@dataclass(frozen=True)
class Candidate:
    """A request as the grant rule sees it: its name, ratio (eq. 4.4), sensor set and module."""

    name: str
    ratio: float
    sensors: tuple[str, ...]
    group: str | None = None


def decide(candidates, tokens, delta):
    """The grant rule (:func:`allocate`) on named candidates, one decision each, in the order given."""
    granted, reasons = allocate([c.ratio for c in candidates], [c.sensors for c in candidates], tokens, delta,
                                [c.group for c in candidates])
    return [Decision(c.name, bool(g), cause, taken) for c, g, (cause, taken) in zip(candidates, granted, reasons)]


def granted(decisions):
    return [d.name for d in decisions if d.granted]


def test_one_token_goes_to_the_best_ratio_above_delta():
    c = [Candidate("beta", 0.6, ("sonars",)), Candidate("pinger", 1.5, ("sonars",))]
    d = decide(c, {"sonars": 1}, 0.05)
    assert granted(d) == ["pinger"]
    assert d[0].reason == "sonars taken"


def test_n_tokens_serve_the_n_best_requests():
    c = [Candidate(f"m{i}", r, ("sonars",)) for i, r in enumerate([0.2, 0.9, 0.5, 0.7])]
    assert sorted(granted(decide(c, {"sonars": 3}, 0.05))) == ["m1", "m2", "m3"]


def test_requests_at_or_below_delta_are_not_granted_even_with_free_tokens():
    c = [Candidate("a", 0.05, ("s",)), Candidate("b", 0.04, ("s",))]
    assert [x.reason for x in decide(c, {"s": 5}, 0.05)] == ["below delta", "below delta"]


def test_a_sensor_set_is_granted_whole_or_not_at_all():
    c = [Candidate("finder", 0.9, ("vehicle", "sonars")),
         Candidate("beta", 0.8, ("vehicle", "linestriper")),
         Candidate("striper_only", 0.1, ("linestriper",))]
    d = decide(c, {"vehicle": 1, "sonars": 1, "linestriper": 1}, 0.05)
    assert granted(d) == ["finder", "striper_only"]
    assert d[1].reason == "vehicle taken"


def test_ties_go_to_the_request_listed_first():
    c = [Candidate("first", 1.0, ("s",)), Candidate("second", 1.0, ("s",))]
    assert granted(decide(c, {"s": 1}, 0.0)) == ["first"]


@given(st.lists(st.tuples(st.floats(0, 10), st.sets(st.sampled_from("abc"), min_size=1)), max_size=12),
       st.integers(1, 3), st.floats(0, 5))
def test_granted_requests_never_use_more_tokens_than_exist_and_all_beat_delta(items, tokens, delta):
    c = [Candidate(f"r{i}", r, tuple(sorted(s))) for i, (r, s) in enumerate(items)]
    d = decide(c, {s: tokens for s in "abc"}, delta)
    for s in "abc":
        assert sum(1 for x, cand in zip(d, c) if x.granted and s in cand.sensors) <= tokens
    assert all(cand.ratio > delta for x, cand in zip(d, c) if x.granted)
    # Greedy by ratio: a refused request above Delta found a sensor of its set used up.
    for x, cand in zip(d, c):
        if not x.granted and cand.ratio > delta:
            assert x.reason.endswith("taken")


def test_of_one_modules_sensor_alternatives_only_the_best_is_granted():
    c = [Candidate("beta_est:linestriper", 0.6, ("linestriper",), "beta_est"),
         Candidate("beta_est:stereo", 0.8, ("stereo",), "beta_est"),
         Candidate("pinger", 0.3, ("sonars",), "pinger")]
    d = decide(c, {"linestriper": 1, "stereo": 1, "sonars": 1}, 0.05)
    assert granted(d) == ["beta_est:stereo", "pinger"]
    assert d[0].reason == "alternative granted"


@given(st.lists(st.sampled_from([0.5, 1.0, 2.0]), min_size=1, max_size=200), st.integers(1, 20))
def test_among_many_equal_ratios_the_tokens_go_to_the_first_listed(ratios, tokens):
    """However many ties (a sort that is not stable reorders them past a dozen), the grant rule takes
    the best ratios first and, among equals, the first listed."""
    got, reasons = allocate(ratios, [("s",)] * len(ratios), {"s": tokens}, 0.1)
    assert got.dtype == bool
    expected = sorted(range(len(ratios)), key=lambda i: (-ratios[i], i))[:tokens]
    assert sorted(i for i, g in enumerate(got) if g) == sorted(expected)
    assert allocate([int(2 * r) for r in ratios], [("s",)] * len(ratios), {"s": tokens}, 0.1)[0].tolist() == \
        allocate([2 * r for r in ratios], [("s",)] * len(ratios), {"s": tokens}, 0.1)[0].tolist()
