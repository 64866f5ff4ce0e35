"""Learning while working: the fractional update against brute force, forgetting, convergence and tracking of a
table that changes, the learned tables as the planner reads them, and the state file round trip."""

import itertools
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sensorplan.descriptions import load_library
from sensorplan.descriptions.compile import State, TaskCompiler
from sensorplan.descriptions.model import Request
from sensorplan.learning.bins import Bins
from sensorplan.learning.learner import LearnError
from sensorplan.learning.online import Observed, Tracking, observed, start
from sensorplan.learning.tables import ModelTable, with_learned
from sensorplan.learning.tracking_file import read_tracking, tracking_text

FACTORY = load_library("factory")
TASK = "inspect_machine"
COMPILER = TaskCompiler(FACTORY, TASK)
STATES = ("machine_ok", "machine_worn", "machine_broken")
PRIOR = np.array([0.6, 0.3, 0.1])
#: The realised utility of each action in each state (the task's U table): what an outcome reveals.
UTILITY = {"run": (100.0, 40.0, -200.0), "service": (60.0, 80.0, -50.0), "replace": (20.0, 20.0, 50.0)}


def _table(t: Tracking, model: str) -> np.ndarray:
    return next(m for m in t.models if m.shape.model == model).table.values


def _brute_posterior(t: Tracking, reports, action=None, utility=None) -> np.ndarray:
    """P(machine | reports, outcome) by enumeration over the three states, from the tracked tables."""
    post = PRIOR.copy()
    for model, report, _ in reports:
        m = next(m for m in t.models if m.shape.model == model)
        post = post * _table(t, model)[m.shape.reports.index(report)]
    if action is not None:
        post = post * np.array([u == utility for u in UTILITY[action]], dtype=float)
    return post / post.sum()


REPORTS = {"thermo": ("runs_hot", "runs_cool"), "vibration": ("smooth", "rough", "shaking"),
           "inspector": ("looks_fine", "looks_cracked")}


@st.composite
def episodes(draw):
    reports = draw(st.lists(st.sampled_from([(m, r) for m, rs in REPORTS.items() for r in rs]), min_size=1,
                            max_size=4))
    outcome = draw(st.one_of(st.none(), st.tuples(st.sampled_from(sorted(UTILITY)), st.integers(0, 2))))
    return [(m, r, {}) for m, r in reports], outcome


@given(episodes(), st.floats(0.5, 1.0), st.floats(0.5, 50.0))
@settings(max_examples=60, deadline=None)
def test_an_episode_adds_each_report_s_posterior_to_its_cells_as_brute_force_gives_it(episode, forget, strength):
    reports, outcome = episode
    t = start(FACTORY, TASK, {}, strength, forget)
    action, utility = (outcome[0], UTILITY[outcome[0]][outcome[1]]) if outcome else ("nothing", math.nan)
    after = observed(t, COMPILER, Observed(tuple(reports), action, utility))
    post = _brute_posterior(t, reports, *((action, utility) if outcome else ()))
    for before, now in zip(t.models, after.models):
        x_of = [before.shape.reports.index(r) for m, r, _ in reports if m == before.shape.model]
        weight = len(x_of) * post
        added = np.zeros_like(before.counts)
        for x in x_of:
            added[x] += post
        np.testing.assert_allclose(now.seen, before.seen * forget ** weight + weight, atol=1e-12)
        np.testing.assert_allclose(now.counts, before.counts * forget ** weight[None] + added, atol=1e-12)
    assert after.episodes == 1


def test_an_episode_without_reports_only_ages_the_robot():
    t = start(FACTORY, TASK, {})
    after = observed(t, COMPILER, Observed((), "run", 100.0))
    assert after.episodes == 1
    assert all(np.array_equal(a.counts, b.counts) for a, b in zip(t.models, after.models))


def _episode(rng, true_thermo, reveal=True):
    z = rng.choice(3, p=PRIOR)
    x = rng.choice(2, p=true_thermo[:, z])
    return Observed((("thermo", REPORTS["thermo"][x], {}),), "run" if reveal else "nothing",
                    UTILITY["run"][z] if reveal else math.nan)


def test_with_the_outcome_revealing_the_truth_the_tables_converge_to_the_true_ones():
    truth = np.array([[0.3, 0.7, 0.95], [0.7, 0.3, 0.05]])
    rng = np.random.default_rng(4)
    t = start(FACTORY, TASK, {}, strength=10.0)
    for _ in range(6000):
        t = observed(t, COMPILER, _episode(rng, truth))
    # Each column is Beta-distributed around the truth; 6000 episodes hold about 3600, 1800 and 600 reports.
    np.testing.assert_allclose(_table(t, "thermo"), truth, atol=0.03)


def test_forgetting_follows_a_sensor_whose_table_changes_and_no_forgetting_lags_behind():
    before = np.array([[0.1, 0.5, 0.9], [0.9, 0.5, 0.1]])
    worn = np.full((2, 3), 0.5)
    errors = {}
    for forget in (1.0, 0.97):
        rng = np.random.default_rng(11)
        t = start(FACTORY, TASK, {}, strength=10.0, forget=forget)
        for k in range(3000):
            t = observed(t, COMPILER, _episode(rng, before if k < 1500 else worn))
        errors[forget] = float(np.max(np.abs(_table(t, "thermo") - worn)))
    assert errors[0.97] < 0.12 < errors[1.0]


def test_a_cell_the_episodes_never_reached_keeps_its_starting_table_even_with_forgetting():
    t = start(FACTORY, TASK, {}, strength=10.0, forget=0.9)
    for _ in range(50):  # every machine revealed to be fine: the other columns receive nothing
        t = observed(t, COMPILER, Observed((("thermo", "runs_cool", {}),), "run", 100.0))
    table = _table(t, "thermo")
    np.testing.assert_allclose(table[:, 1:], [[0.5, 0.9], [0.5, 0.1]])
    assert 0.95 < table[1, 0] < 0.96  # runs_hot's count faded to 0.005: Jeffreys' (0.005 + 0.5) / (10 + 1)


def test_a_learned_zero_is_smoothed_so_that_no_report_becomes_impossible():
    t = start(FACTORY, TASK, {}, strength=0.001, forget=0.5)
    for _ in range(40):
        t = observed(t, COMPILER, Observed((("thermo", "runs_cool", {}),), "run", 100.0))
    counts = t.models[0].counts[:, 0]
    assert counts[0] < 1e-12  # the counts' mean would give runs_hot all but probability 0 ...
    table = _table(t, "thermo")[:, 0]
    np.testing.assert_allclose(table, (counts + 0.5) / (counts.sum() + 1.0))  # ... the planner's is Jeffreys'
    assert table[0] > 0.01


def test_learning_never_reads_the_truth_only_what_the_episode_showed():
    t = start(FACTORY, TASK, {})
    shown = Observed((("vibration", "rough", {}),), "replace", 20.0)  # replace pays 20 when fine or worn
    after = observed(t, COMPILER, shown)
    added = after.models[1].counts - t.models[1].counts
    post = _brute_posterior(t, shown.reports, "replace", 20.0)
    assert post[2] == 0.0 and 0 < post[0] < 1
    np.testing.assert_allclose(added[1], post)


def test_a_table_that_reads_a_state_variable_must_be_binned_and_the_bins_give_a_table_per_bin():
    door = load_library("door")
    with pytest.raises(LearnError, match=r"finder_sonars's table reads the state variable uncertainty; bin it"):
        start(door, "door_traverser", {"uncertainty": 0.1, "heading_uncertainty": 2.0})
    bins = (Bins.parse("uncertainty=0.1,0.3"), Bins.parse("heading_uncertainty=2"))
    t = start(door, "door_traverser", {}, strength=10.0, bins=bins)
    finder = t.models[0]
    assert finder.counts.shape == (2, 2, 3, 2)
    compiler = TaskCompiler(door, "door_traverser")
    for k, u in enumerate((0.1, 0.2, 0.3)):
        files = compiler.compile(State({"uncertainty": u, "heading_uncertainty": 2.0}),
                                 [Request("finder_sonars", {"sonars": 1.0})]).problem.sensing[0].likelihood
        np.testing.assert_allclose(finder.table.values[..., k, 0], files)


@pytest.mark.parametrize("bad", [{"forget": 0.0}, {"forget": 1.5}, {"forget": math.nan}, {"strength": 0.0},
                                 {"strength": -1.0}])
def test_a_forgetting_outside_0_1_or_a_strength_not_above_0_is_refused(bad):
    with pytest.raises(LearnError, match="--forget|--prior-strength"):
        start(FACTORY, TASK, {}, **bad)


def test_the_planner_reads_the_learned_tables_exactly_in_every_bin():
    door = load_library("door")
    bins = (Bins.parse("uncertainty=0.1,0.3"), Bins.parse("heading_uncertainty=2"))
    t = start(door, "door_traverser", {}, bins=bins)
    rng = np.random.default_rng(0)
    tables = []
    for m in t.models:
        values = rng.dirichlet(np.ones(m.counts.shape[0]), size=m.counts.shape[1:])
        tables.append(ModelTable(m.shape, m.bins, np.moveaxis(values, -1, 0)))
    compiler = TaskCompiler(with_learned(door, tables), "door_traverser")
    for table in tables:
        sensor = "linestriper" if "linestriper" in table.shape.model else "sonars"
        for (k, u), (j, h) in itertools.product(enumerate((0.05, 0.2, 0.9)), enumerate((1.0, 3.0))):
            got = compiler.compile(State({"uncertainty": u, "heading_uncertainty": h}),
                                   [Request(table.shape.model, {sensor: 1.0})]).problem.sensing[0].likelihood
            np.testing.assert_allclose(got, table.values[..., k, j], rtol=0, atol=1e-15)  # columns renormalised


def test_the_state_file_gives_back_the_same_counts_to_the_last_bit(tmp_path):
    rng = np.random.default_rng(2)
    t = start(FACTORY, TASK, {}, 0.5, 0.93)
    for _ in range(30):
        t = observed(t, COMPILER, _episode(rng, np.array([[0.2, 0.6, 0.8], [0.8, 0.4, 0.2]]), reveal=False))
    path = tmp_path / "state.json"
    path.write_text(tracking_text(t))
    back = read_tracking(path, FACTORY, TASK, [m.shape for m in t.models], ())
    assert (back.task, back.files, back.episodes, back.strength, back.forget) == (TASK, FACTORY.digest, 30, 0.5, 0.93)
    for a, b in zip(t.models, back.models):
        assert np.array_equal(a.counts, b.counts) and np.array_equal(a.seen, b.seen)


def test_a_report_is_learned_in_its_grant_s_bin_under_the_prior_of_that_state_and_the_evidence():
    from sensorplan.influence.sensing import Finding

    door = load_library("door")
    bins = (Bins.parse("uncertainty=0.1,0.3"), Bins.parse("heading_uncertainty=2"))
    t = start(door, "door_traverser", {}, bins=bins)
    compiler = TaskCompiler(door, "door_traverser")
    state = {"uncertainty": 0.4, "heading_uncertainty": 1.5}  # the third uncertainty bin, the first heading bin
    evidence = (Finding("seen", ("pos",), np.array([0.5, 1.0])),)
    shown = Observed((("nobody", "anything", state), ("finder_sonars", "pos_ok", state)), "nothing", math.nan)
    after = observed(t, compiler, shown, evidence)
    beliefs = compiler.compile(State(state), ()).priors
    finder = t.models[0]
    prior = np.array([beliefs[z] for z in finder.shape.states[0]])
    post = prior * np.array([0.5, 1.0]) * finder.table.values[0, :, 2, 0]
    post /= post.sum()
    added = after.models[0].counts - finder.counts
    np.testing.assert_allclose(added[0, :, 2, 0], post, atol=1e-12)
    assert np.count_nonzero(added) == 2  # that cell's column, nowhere else
    np.testing.assert_allclose(after.models[0].seen[:, 2, 0], post, atol=1e-12)


@pytest.mark.parametrize("report", ["shut", "up"])
def test_a_report_about_two_variables_of_a_network_adds_their_joint_posterior_on_the_table_s_axes(report):
    night = load_library("night_door")
    compiler = TaskCompiler(night, "night_door")
    t = start(night, "night_door", {}, strength=10.0)
    model = next(m for m in t.models if len(m.shape.variables) == 2)
    after = observed(t, compiler, Observed(((model.shape.model, report, {}),), "nothing", math.nan))
    added = next(m for m in after.models if m.shape.model == model.shape.model).counts - model.counts
    x = model.shape.reports.index(report)
    assert added[x].sum() == pytest.approx(1.0) and not np.any(np.delete(added, x, axis=0))
    # Each variable's share is its posterior given the report, as the planner's own belief update has it.
    action = compiler.compile(State(), [Request(model.shape.model, {"linestriper": 1.0})]).problem.sensing[0]
    beliefs = compiler.compile(State({}, {}, (action.finding(report),)), ()).priors
    for axis, (variable, states) in enumerate(zip(model.shape.variables, model.shape.states)):
        marginal = added[x].sum(axis=1 - axis)
        np.testing.assert_allclose(marginal, [beliefs[z] for z in states], atol=1e-12)
