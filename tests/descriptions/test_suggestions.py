"""'Did you mean': the index finds what difflib finds over every name, and one check suggests a few only."""

import difflib

import pytest
from hypothesis import given, strategies as st

from sensorplan.descriptions.errors import DescriptionError
from sensorplan.descriptions.loader import load
from sensorplan.descriptions.suggestions import MAX_SUGGESTED, Suggestions, nearest
from support.large_sets import many_unknown_states

NAMES = st.text(alphabet="abcdez_019", min_size=1, max_size=12)


@given(NAMES, st.lists(NAMES, max_size=40), st.sampled_from([0.5, 0.6, 0.8]))
def test_the_index_suggests_what_difflib_would_over_every_known_name(name, known, cutoff):
    close = difflib.get_close_matches(name, list(dict.fromkeys(known)), n=1, cutoff=cutoff)
    # Only names that cannot reach the cutoff are left out, so the best is the same one.
    assert nearest(name, known, cutoff) == (close[0] if close else None)


def test_one_check_suggests_for_the_first_few_unknown_names_only():
    s = Suggestions([f"state{i}" for i in range(100)])
    hints = [s.hint(f"state{i}x") for i in range(100)]
    assert all(hints[:MAX_SUGGESTED]) and not any(hints[MAX_SUGGESTED:])


def test_unknown_states_are_each_a_problem_and_the_first_few_have_a_suggestion(tmp_path):
    with pytest.raises(DescriptionError) as raised:
        load(many_unknown_states(tmp_path, 300))
    listed = [p for p in raised.value.problems if "which is not one of the task's world states" in p.message]
    assert len(listed) == 300
    assert sum("did you mean" in p.message for p in listed) == MAX_SUGGESTED
    assert "'z0x', which is not one of the task's world states; did you mean z0?" in listed[0].message


def test_a_check_of_thousands_of_unknown_states_names_each_and_suggests_for_the_first_few(tmp_path):
    from support.large_sets import unknown_states_only

    with pytest.raises(DescriptionError) as raised:
        load(unknown_states_only(tmp_path, 2000))
    listed = [p for p in raised.value.problems if "which is not one of the task's world states" in p.message]
    assert sum("did you mean" in p.message for p in listed) == MAX_SUGGESTED
    assert len(raised.value.problems) >= 100  # the message lists 100, then says how many more
