"""The restricted evaluator: what expressions can compute, and what they cannot reach."""

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sensorplan.descriptions.errors import DescriptionError, Given
from sensorplan.descriptions.expressions import compile_expression
from sensorplan.descriptions.model import Expression, Location

HERE = Location("f.desc", 4, 10)


def ev(source, variables=None, symbols=(), functions=None, prob=None):
    e = compile_expression(Expression(source, HERE), frozenset(symbols), functions)
    return e.evaluate(variables or {}, prob)


@pytest.mark.parametrize("source, value", [
    ("0.5 * (100 - 10) + 0.5 * (20 - 10)", 50.0),
    ("1 - exp(-0.1**2 / (2 * 0.2**2))", 1 - math.exp(-0.125)),
    ("0.02 if 0.1 <= 0.2 else 0.95", 0.02),
    ("max(0, min(1, 1.7))", 1.0),
    ("piecewise(0.25, 0, 0.02, 0.5, 0.15, 1, 0.6)", 0.085),
    ("piecewise(2, 0, 0.02, 0.5, 0.15, 1, 0.6)", 0.6),
    ("clip(-3, 0, 1) + step(0.3, 0.3)", 1.0),
    ("7 // 2 + 7 % 2", 4.0),
    ("not 0 and 1 or 0", 1.0),
    ("True + False", 1.0),
    ("-(-2) ** 2", -4.0),
])
def test_arithmetic_comparisons_conditionals_and_whitelisted_maths(source, value):
    assert ev(source) == pytest.approx(value)


def test_state_variables_declared_symbols_prob_and_file_functions():
    assert ev("2 * stime", {"stime": 4.0}) == 8.0
    shut = lambda ws, u: 0.95 if ws == "door_closed" or u > 0.2 else 0.02  # noqa: E731
    assert ev("Pbetaest(door_open, uncertainty)", {"uncertainty": 0.1}, {"door_open"}, {"Pbetaest": shut}) == 0.02
    assert ev("80 * prob(door_open)", symbols={"door_open"}, prob={"door_open": 0.25}.__getitem__) == 20.0


def test_names_reports_the_state_variables_an_expression_needs():
    e = compile_expression(Expression("f(door_open) * uncertainty + pi", HERE), frozenset({"door_open"}),
                           {"f": lambda z: 1.0})
    assert e.names == frozenset({"uncertainty", "f"})
    assert not compile_expression(Expression("0.5 * 2", HERE)).names


def test_a_missing_state_variable_says_how_to_give_it_in_the_callers_words():
    with pytest.raises(DescriptionError) as info:
        ev("uncertainty * 2")
    assert str(info.value) == ("f.desc:4:10: 'uncertainty * 2' needs the state variable uncertainty; "
                               "give the state uncertainty=VALUE")
    assert info.value.render({Given.STATE: "--state"}) == (
        "f.desc:4:10: 'uncertainty * 2' needs the state variable uncertainty; give --state uncertainty=VALUE")


@pytest.mark.parametrize("source, message", [
    ("().__class__", "attribute access ('.') is not allowed"),
    ("__import__('os')", "unknown function '__import__'"),
    ("open('x')", "unknown function 'open'"),
    ("[1][0]", "is not allowed"),
    ("(lambda: 1)()", "only named functions can be called"),
    ("lambda: 1", "lambda is not allowed"),
    ("(x := 1)", "assignment (':=') is not allowed"),
    ("'a' + 'b'", "only numbers are allowed as constants"),
    ("1 if 1 in (1,) else 0", "'is' and 'in' are not allowed"),
    ("max(*(1, 2))", "plain arguments only"),
    ("exp(x=1)", "plain arguments only"),
    ("_secret", "names starting with '_' are not allowed"),
    ("", "empty expression"),
    ("1 +", "invalid expression"),
])
def test_expressions_cannot_reach_python_beyond_the_whitelist(source, message):
    with pytest.raises(DescriptionError, match=message.replace("(", r"\(").replace(")", r"\)")
                       .replace("[", r"\[").replace("*", r"\*")):
        ev(source)


@pytest.mark.parametrize("source, message", [
    ("0.1if 1 else 0.2", "invalid expression '0.1if 1 else 0.2': invalid decimal literal"),
    ("1or 2", "invalid expression '1or 2': invalid decimal literal"),
    ("0x1for 2", "invalid expression '0x1for 2': invalid hexadecimal literal"),
])
def test_what_python_would_only_warn_of_is_refused_at_its_place_and_nothing_is_printed(source, message):
    import warnings

    with warnings.catch_warnings(record=True) as caught, pytest.raises(DescriptionError, match=message) as error:
        warnings.simplefilter("always")
        ev(source)
    assert caught == [] and str(error.value).startswith("f.desc:4:")


def test_huge_powers_overflow_at_once_instead_of_hanging():
    with pytest.raises(DescriptionError, match="OverflowError"):
        ev("9 ** 9 ** 9")


@pytest.mark.parametrize("source, message", [
    ("1 / 0", "ZeroDivisionError"),
    ("log(-1)", "ValueError"),
    ("inf", "expected a finite number"),
    ("prob(door_open)", r"prob\(\) cannot be used here"),
])
def test_evaluation_failures_are_reported_at_the_expression(source, message):
    with pytest.raises(DescriptionError, match=message) as info:
        ev(source, symbols={"door_open"})
    assert str(info.value).startswith("f.desc:4:10: ")


def test_a_file_function_returning_a_non_number_is_refused():
    with pytest.raises(DescriptionError, match="expected a finite number"):
        ev("f()", functions={"f": lambda: "oops"})


@settings(max_examples=300, deadline=None)
@given(st.text(alphabet=st.sampled_from(list("abcdefxyz_0123456789.()+-*/%<>=!, '\"[]{}:;@~^&|\\\n")), max_size=40))
def test_arbitrary_text_is_either_a_number_or_a_description_error(source):
    try:
        value = ev(source, {"x": 1.0, "y": 2.0})
    except DescriptionError as exc:
        assert str(exc).startswith("f.desc:")
    else:
        assert math.isfinite(value)


def test_a_group_of_one_files_expressions_evaluates_as_each_alone():
    from sensorplan.descriptions.expressions import evaluate_group

    functions = {"f": lambda u: 0.5 * u}
    sources = ["0.2 + level", "f(level)", "1 - f(level)", "0.3"]
    exprs = [compile_expression(Expression(src, Location("m.desc", 5, 3 + 10 * i)), frozenset(), functions)
             for i, src in enumerate(sources)]
    group = evaluate_group(exprs)
    env = {"level": 0.4}
    assert group(env) == [e.evaluate_in(env) for e in exprs] == pytest.approx([0.6, 0.2, 0.8, 0.3])
    with pytest.raises(DescriptionError) as info:  # a failure still names its own expression's place
        group({})
    assert str(info.value).startswith("m.desc:5:3: '0.2 + level' needs the state variable level")


def test_a_variable_beyond_the_read_bound_is_evaluated_with_every_step_checked():
    from sensorplan.descriptions.expressions import READ_BOUND

    e = compile_expression(Expression("min(x * x, 1) + 0.5", Location("m.desc", 3, 9)))
    assert e.compiled[2]  # bounded: evaluated as written while x is within the bound
    assert e.evaluate({"x": 0.5}) == 0.75 and e.evaluate({"x": READ_BOUND}) == 1.5
    with pytest.raises(DescriptionError, match=r"m.desc:3:13: 'x \* x' gives inf"):
        e.evaluate({"x": 1e200})  # beyond it, the step that overflows is found


@given(st.floats(-1e6, 1e6), st.sampled_from(["0.8 - 0.1 * x", "clip(x / 3, -1, 1) * 2", "1 if x > 2 else -x",
                                              "max(abs(x), 0.5) * 1e-3", "sqrt(abs(x)) + sin(x)"]))
def test_an_expression_gives_the_same_value_evaluated_as_written_or_checked_step_by_step(x, source):
    import ast

    from sensorplan.descriptions.expressions import namespace

    e = compile_expression(Expression(source, Location("m.desc", 1, 1)))
    plain, checked = e.compiled[0], e.compiled[4]()
    assert e.compiled[2]
    values = [eval(compile(ast.fix_missing_locations(ast.Expression(body)), "<t>", "eval"), namespace(), {"x": x})
              for body in (plain, checked)]
    assert values[0] == values[1] == e.evaluate({"x": x})
