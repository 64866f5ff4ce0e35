"""Variables blocks, conditional priors and models about several variables: accepted, or refused at FILE:LINE:COL."""

import pytest

from sensorplan.descriptions.compile import State, compile_task
from sensorplan.descriptions.errors import DescriptionError
from sensorplan.descriptions.loader import library_files, load, load_library
from sensorplan.descriptions.model import Request

NIGHT = {p.name: p.read_text() for p in library_files("night_door")}


def load_changed(tmp_path, file, old, new, count=1):
    """The night_door library with ``old`` replaced by ``new`` in ``file``."""
    assert NIGHT[file].count(old) >= 1, old
    for name, text in NIGHT.items():
        (tmp_path / name).write_text(text.replace(old, new, count) if name == file else text)
    return load(sorted(tmp_path.glob("*.desc")))


def problems(tmp_path, file, old, new, count=1):
    with pytest.raises(DescriptionError) as caught:
        load_changed(tmp_path, file, old, new, count)
    return [str(p).replace(f"{tmp_path}/", "") for p in caught.value.problems]


def line_of(file, text):
    """1-based line of ``text`` in a library file (after the change, if it moves lines)."""
    return next(i for i, line in enumerate(NIGHT[file].splitlines(), 1) if text in line)


def test_the_night_door_library_declares_three_variables_with_the_door_depending_on_the_time():
    d = load_library("night_door")
    grouping = d.variables(d.task("night_door"))
    assert [(v.name, v.states) for v in grouping.variables] == [
        ("time", ("is_night", "is_day")), ("door", ("door_open", "door_closed")), ("pos", ("pos_cor", "pos_wrong"))]
    assert grouping.parents == {"time": (), "door": ("time",), "pos": ()}
    assert {m: tuple(v.name for v in vs) for m, vs in grouping.testifies.items()} == {
        "clock_watch": ("time",), "beta_est_linestriper": ("door", "pos"), "pinger_sonars": ("door",)}
    assert grouping.networked


def test_todays_files_keep_the_papers_structure():
    for kind, task in (("door", "door_traverser"), ("lottery", "lottery")):
        d = load_library(kind)
        assert not d.variables(d.task(task)).networked


def test_a_missing_parent_combination_is_named_at_the_variables_first_entry(tmp_path):
    found = problems(tmp_path, "night_door.desc", '        P( door_closed | is_day ) = "0.25"\n', "")
    row = line_of("night_door.desc", "P( door_open | is_night )")
    assert found == [f"night_door.desc:{row}:38: task 'night_door': the conditional priors of variable 'door' given "
                     "time are incomplete; they need 4 entries and have 3; missing P( door_closed | is_day )"]


def test_a_conditional_column_must_sum_to_one(tmp_path):
    found = problems(tmp_path, "night_door.desc", 'P( door_closed | is_day ) = "0.25"',
                     'P( door_closed | is_day ) = "0.5"')
    row = line_of("night_door.desc", "P( door_open | is_day )")
    assert found == [f"night_door.desc:{row}:36: task 'night_door': P( door | is_day ) sums to 1.25; expected 1"]


def test_a_cycle_of_parents_is_refused_naming_it(tmp_path):
    found = problems(tmp_path, "night_door.desc", '''        P( is_night ) = "0.35"
        P( is_day ) = "0.65"''', '''        P( is_night | door_open ) = "0.3"
        P( is_day | door_open ) = "0.7"
        P( is_night | door_closed ) = "0.4"
        P( is_day | door_closed ) = "0.6"''')
    assert len(found) == 1
    assert "the conditional priors make a cycle" in found[0]
    assert "time -> door -> time" in found[0] or "door -> time -> door" in found[0]
    assert found[0].startswith("night_door.desc:")


def test_a_state_in_two_variables_is_refused_where_it_is_listed_again(tmp_path):
    found = problems(tmp_path, "night_door.desc", "pos { pos_cor pos_wrong }", "pos { pos_cor pos_wrong is_day }")
    row = line_of("night_door.desc", "pos { pos_cor pos_wrong }")
    assert found == [f"night_door.desc:{row}:33: task 'night_door': world state 'is_day' is in two variables, 'time' "
                     "and 'pos'; a state two variables share is named VAR = STATE wherever it is used"]


def test_an_unknown_state_in_a_variable_gets_a_suggestion(tmp_path):
    found = problems(tmp_path, "night_door.desc", "door { door_open door_closed }", "door { door_open door_clsoed }")
    row = line_of("night_door.desc", "door { door_open door_closed }")
    assert (f"night_door.desc:{row}:26: task 'night_door': variable 'door' lists 'door_clsoed', which is not one of "
            "the task's world states; did you mean door_closed?") in found
    assert any("world state 'door_closed' is in no variable" in p for p in found)


def test_an_unknown_conditioning_state_gets_a_suggestion(tmp_path):
    found = problems(tmp_path, "night_door.desc", "P( door_open | is_night )", "P( door_open | is_nite )")
    row = line_of("night_door.desc", "P( door_open | is_night )")
    assert f"night_door.desc:{row}:24: P( door_open | is_nite ): 'is_nite' is not a world state of task " \
           "'night_door'; did you mean is_night?" in found


def test_entries_of_one_variable_must_name_the_same_parents(tmp_path):
    found = problems(tmp_path, "night_door.desc", '''        P( door_open | is_day ) = "0.75"
        P( door_closed | is_day ) = "0.25"''', '''        P( door_open | pos_cor ) = "0.75"
        P( door_closed | pos_cor ) = "0.25"''')
    assert any("conditions on pos, but the entry at night_door.desc:" in p and "on time" in p for p in found)


def test_a_variable_cannot_condition_on_itself_nor_on_two_states_of_one_parent(tmp_path):
    assert any("is a state of 'door' itself" in p
               for p in problems(tmp_path, "night_door.desc", "P( door_open | is_night )", "P( door_open | door_closed )"))
    assert any("is a second state of variable 'time'" in p
               for p in problems(tmp_path / ".." / tmp_path.name, "night_door.desc", "P( door_open | is_night )",
                                 "P( door_open | is_night , is_day )"))


def test_plain_and_conditional_priors_of_one_variable_are_refused(tmp_path):
    found = problems(tmp_path, "night_door.desc", '        P( pos_cor ) = "0.8"\n',
                     '        P( pos_cor ) = "0.8"\n        P( door_open ) = "0.5"\n')
    assert any("variable 'door' has the plain prior P( door_open ) and the conditional one" in p for p in found)


def test_a_model_must_list_all_the_states_of_each_variable_it_reports_on(tmp_path):
    found = problems(tmp_path, "modules.desc", "world_states { door_open door_closed pos_cor pos_wrong }",
                     "world_states { door_open door_closed pos_cor }")
    assert any("mmodel 'beta_est_linestriper' lists some states of variable 'pos' but not pos_wrong" in p
               for p in found)


def test_a_table_over_two_variables_needs_one_state_of_each_in_order(tmp_path):
    found = problems(tmp_path, "modules.desc", "P( shut | door_open , pos_cor )", "P( shut | pos_cor , door_open )")
    assert any("mmodel 'beta_est_linestriper' reports on door, pos; write each entry P( shut | <door> , <pos> )" in p
               for p in found)


def test_a_missing_entry_of_a_table_over_two_variables_is_named(tmp_path):
    found = problems(tmp_path, "modules.desc", '        P( up | door_closed , pos_wrong ) = "0.5"\n', "")
    assert any("mmodel 'beta_est_linestriper': the probability table is incomplete; it needs 8 entries and has 7; missing "
               "P( up | door_closed , pos_wrong )" in p for p in found)


def test_a_column_over_two_variables_must_sum_to_one(tmp_path):
    found = problems(tmp_path, "modules.desc", 'P( up | door_open , pos_cor ) = "0.95"',
                     'P( up | door_open , pos_cor ) = "0.9"')
    assert any("P( . | door_open , pos_cor ) sums to 0.95" in p for p in found)


def test_a_one_variable_model_written_over_two_is_refused(tmp_path):
    found = problems(tmp_path, "modules.desc", "P( shut | door_closed ) = \"0.4\"",
                     "P( shut | door_closed , pos_cor ) = \"0.4\"")
    assert any("mmodel 'pinger_sonars'" in p for p in found)


def test_a_variable_declared_twice_is_refused(tmp_path):
    found = problems(tmp_path, "night_door.desc", "pos { pos_cor pos_wrong }",
                     "pos { pos_cor pos_wrong }\n        pos { }")
    assert any("variable 'pos' is declared twice" in p for p in found)


HIDDEN = [("%ws pos_cor pos_wrong door_open door_closed is_night is_day",
           "%ws pos_cor pos_wrong door_open door_closed is_night is_day storm calm"),
          ("world_states { pos_cor pos_wrong door_open door_closed is_night is_day }",
           "world_states { pos_cor pos_wrong door_open door_closed is_night is_day storm calm }"),
          ("        pos { pos_cor pos_wrong }", "        pos { pos_cor pos_wrong }\n        weather { storm calm }"),
          ('        P( pos_cor ) = "0.8"', '        P( pos_cor ) = "0.8"\n        P( storm ) = "0.1"\n'
                                          '        P( calm ) = "0.9"')]


def write_hidden(tmp_path, extra=()):
    text = NIGHT["night_door.desc"]
    for old, new in [*HIDDEN, *extra]:
        text = text.replace(old, new)
    for name, t in NIGHT.items():
        (tmp_path / name).write_text(text if name == "night_door.desc" else t)
    return load(sorted(tmp_path.glob("*.desc")))


def test_a_hidden_variable_in_no_utility_and_no_model_changes_no_value(tmp_path):
    requests = [Request("clock_watch", {"lights": 0.2}), Request("pinger_sonars", {"sonars": 0.5})]
    plain = compile_task(load_library("night_door"), "night_door", State(), requests)
    hidden = compile_task(write_hidden(tmp_path), "night_door", State(), requests)
    assert [v.name for v in hidden.grouping.variables] == ["time", "door", "pos", "weather"]
    from sensorplan.influence.engines import valuation
    for semantics in ("paper", "joint"):
        a = valuation(plain.problem, semantics)
        b = valuation(hidden.problem, semantics)
        assert b.evsi.tolist() == pytest.approx(a.evsi.tolist(), abs=1e-12)
    assert hidden.priors["storm"] == pytest.approx(0.1)


def test_utilities_for_part_of_a_variable_are_incomplete(tmp_path):
    with pytest.raises(DescriptionError, match=r"the utility table is incomplete; missing U\( go , calm \), "
                                               r"U\( abort , storm \), U\( abort , calm \)"):
        write_hidden(tmp_path, [('U( go , pos_cor ) = "20.0"', 'U( go , pos_cor ) = "20.0"\n U( go , storm ) = "1"')])


def test_beliefs_of_a_variable_with_parents_are_refused_and_of_a_root_accepted():
    d = load_library("night_door")
    with pytest.raises(DescriptionError, match="variable 'door' has the parents time"):
        compile_task(d, "night_door", State(beliefs={"door_open": 0.9, "door_closed": 0.1}))
    compiled = compile_task(d, "night_door", State(beliefs={"is_night": 1.0, "is_day": 0.0}))
    assert compiled.priors["door_open"] == pytest.approx(0.2)


def test_a_conditional_prior_read_from_the_state_is_checked_when_evaluated(tmp_path):
    d = load_changed(tmp_path, "night_door.desc", 'P( door_open | is_night ) = "0.2"',
                     'P( door_open | is_night ) = "level"')
    with pytest.raises(DescriptionError) as caught:
        compile_task(d, "night_door", State({"level": 0.5}), [Request("pinger_sonars", {"sonars": 1.0})])
    row = line_of("night_door.desc", "P( door_open | is_night )")
    assert str(caught.value).replace(f"{tmp_path}/", "") == (f"night_door.desc:{row}:38: task 'night_door': P( door | is_night ) sums to 1.3 "
                                 "at level=0.5; expected 1")


def test_a_variable_with_thirty_parents_and_few_entries_is_refused_at_once(tmp_path):
    import time

    from support.wide_tasks import wide_task

    text = wide_task({f"p{i}": [f"p{i}_a", f"p{i}_b"] for i in range(30)},
                     {z: "0.5" for i in range(30) for z in (f"p{i}_a", f"p{i}_b")}, [f"p{i}_a" for i in range(30)],
                     with_model=True)
    (tmp_path / "t.desc").write_text(text)
    started = time.monotonic()
    with pytest.raises(DescriptionError, match=r"the conditional priors of variable 'x' given p0, p1, .* are "
                                               r"incomplete; they need 2147483648 entries and have 2; missing "
                                               r"P\( x_yes \| p0_a , .* p29_b \), .*, \.\.\.$") as caught:
        load([tmp_path / "t.desc"])
    assert len(str(caught.value)) < 1000
    assert time.monotonic() - started < 10


def test_findings_impossible_together_are_refused_naming_the_reports():
    import numpy as np

    from sensorplan.influence.sensing import Finding

    never = Finding("pinger_sonars: never", ("door",), np.zeros(2))
    with pytest.raises(DescriptionError, match="^report: the reports taken in are impossible together"):
        compile_task(load_library("night_door"), "night_door", State(findings=(never,)))
    with pytest.raises(DescriptionError, match="^report: the finding 'pinger_sonars: never' does not fit"):
        compile_task(load_library("night_door"), "night_door",
                     State(findings=(Finding("pinger_sonars: never", ("door",), np.zeros(3)),)))
