"""Learned tables against known truth: pgmpy's estimates are the counts' formulas, the error falls as 1/sqrt(n),
the intervals cover the truth 95 % of the time, EM recovers the tables from reports alone up to label swap,
and a study of the model world gives back the files' own tables."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sensorplan.descriptions.loader import library_files, load
from sensorplan.learning import Method, learn
from sensorplan.learning.estimate import estimate
from sensorplan.learning.samples import Runs, reports_table, runs_table

TRUE = np.array([[0.8, 0.25], [0.2, 0.75]])  # P(x | z) of a two-report model, columns z


@settings(max_examples=30, deadline=None)
@given(st.lists(st.integers(0, 50), min_size=6, max_size=6), st.floats(0.5, 50.0))
def test_pgmpy_gives_the_counts_frequencies_and_the_dirichlet_posterior_mean(raw, strength):
    counts = np.array(raw, float).reshape(3, 2)
    prior = np.array([[0.2, 0.5], [0.3, 0.25], [0.5, 0.25]])
    mle = estimate(counts, prior, Method.MLE, 1.0)
    seen = counts.sum(axis=0) > 0
    expected = np.where(seen, counts / np.maximum(counts.sum(axis=0), 1), prior)
    fine = seen & ~mle.smoothed
    assert np.allclose(mle.table[:, fine], expected[:, fine], atol=1e-12)
    assert np.allclose(mle.table[:, ~seen], prior[:, ~seen])
    bayes = estimate(counts, prior, Method.BAYES, strength)
    posterior = (counts + strength * prior) / (counts.sum(axis=0) + strength)
    assert np.allclose(bayes.table, posterior, atol=1e-12)
    assert np.all(bayes.low <= bayes.table + 1e-12) and np.all(bayes.table <= bayes.high + 1e-12)


def test_a_zero_is_smoothed_and_said_so():
    e = estimate(np.array([[5.0], [0.0]]), np.full((2, 1), 0.5), Method.MLE, 1.0)
    assert e.smoothed.tolist() == [True] and e.table[:, 0] == pytest.approx([5.5 / 6, 0.5 / 6])


def _draws(rng, n, repetitions):
    """Counts of each report in ``repetitions`` independent data sets of n runs per true state."""
    out = np.zeros((2, 2, repetitions))
    for z in range(2):
        out[:, z, :] = rng.multinomial(n, TRUE[:, z], size=repetitions).T
    return out


def test_the_error_falls_as_one_over_the_square_root_of_n():
    rng = np.random.default_rng(1)
    rmse = []
    for n in (100, 400, 1600):
        counts = _draws(rng, n, 400)
        table = estimate(counts, np.full(counts.shape, 0.5), Method.MLE, 1.0).table
        rmse.append(float(np.sqrt(np.mean((table - TRUE[..., None]) ** 2))))
    ratios = [rmse[0] / rmse[1], rmse[1] / rmse[2]]
    assert all(1.75 < r < 2.3 for r in ratios), ratios  # 4x the runs: half the error


def test_the_intervals_from_a_uniform_prior_cover_the_truth_95_percent_of_the_time():
    rng = np.random.default_rng(2)
    counts = _draws(rng, 150, 1000)
    # A uniform prior is Dirichlet(1, 1): bayes with equivalent sample size |X| = 2 centred on 1/2.
    e = estimate(counts, np.full(counts.shape, 0.5), Method.BAYES, 2.0)
    covered = (e.low <= TRUE[..., None]) & (TRUE[..., None] <= e.high)
    rates = covered.mean(axis=-1)
    assert np.all(np.abs(rates - 0.95) <= 0.03), rates


FACTORY = [str(p) for p in library_files("factory")]

#: A coin, and three witnesses who each say heads or tails: the latent class model EM identifies up to swap.
COIN = """
%aa bet_heads bet_tails
%ws heads tails
%r says_h says_t sees_h sees_t hears_h hears_t
%%
sensor "eye" { 3 "stime" }
task "coin" {
    modules { ann bob cy }
    actuator_actions { bet_heads bet_tails }
    world_states { heads tails }
    delta = "0.01"
    utilities {
        U( bet_heads , heads ) = "1"   U( bet_heads , tails ) = "0"
        U( bet_tails , heads ) = "0"   U( bet_tails , tails ) = "1"
    }
    priors { P( heads ) = "0.65"  P( tails ) = "0.35" }
}
mmodel "ann" { reports { says_h says_t } asks { eye = 1 } world_states { heads tails }
    probs { P( says_h | heads ) = "0.85" P( says_t | heads ) = "0.15" P( says_h | tails ) = "0.2" P( says_t | tails ) = "0.8" } }
mmodel "bob" { reports { sees_h sees_t } asks { eye = 1 } world_states { heads tails }
    probs { P( sees_h | heads ) = "0.7" P( sees_t | heads ) = "0.3" P( sees_h | tails ) = "0.1" P( sees_t | tails ) = "0.9" } }
mmodel "cy" { reports { hears_h hears_t } asks { eye = 1 } world_states { heads tails }
    probs { P( hears_h | heads ) = "0.9" P( hears_t | heads ) = "0.1" P( hears_h | tails ) = "0.3" P( hears_t | tails ) = "0.7" } }
"""


def _coin(tmp_path):
    path = tmp_path / "coin.desc"
    path.write_text(COIN)
    return load([path])


def _witnessed(rng, n, descriptions, task="coin", models=("ann", "bob", "cy"), prior=(0.65, 0.35)):
    """Runs in which every model reported, drawn from the files' own tables, the truth hidden, no outcome."""
    from sensorplan.descriptions.compile import TaskCompiler
    from sensorplan.learning.learner import _shapes, current_table

    compiler = TaskCompiler(descriptions, task)
    shapes = _shapes(compiler, descriptions, list(models))
    tables = {s.model: current_table(compiler, descriptions, s, {}) for s in shapes}
    truth = rng.choice(len(prior), size=n, p=np.array(prior))
    reports = []
    for s in shapes:
        cumulative = np.cumsum(tables[s.model][:, truth], axis=0)
        drawn = (rng.random(n)[None, :] > cumulative).sum(axis=0)
        reports += [{"run": k, "model": s.model, "report": s.reports[x], "state": {}} for k, x in enumerate(drawn)]
    outcomes = runs_table([{"run": k, "actuator_action": "-", "utility": float("nan"), "truth": None}
                           for k in range(n)])
    return Runs(task, descriptions.digest, "drawn", reports_table(reports), outcomes), tables


def _swapped_error(learned, truth):
    import itertools

    states = next(iter(truth.values())).shape[1]
    return min(max(float(np.max(np.abs(m.estimate.table[:, list(p)] - truth[m.shape.model])))
                   for m in learned.models) for p in itertools.permutations(range(states)))


@pytest.mark.slow
def test_em_recovers_the_tables_from_three_testimonies_alone_up_to_label_swap(tmp_path):
    d = _coin(tmp_path)
    errors = {}
    for n in (500, 2000, 8000):
        rng = np.random.default_rng(n)
        runs, truth = _witnessed(rng, n, d)
        start = {m: np.array([[0.6, 0.45], [0.4, 0.55]]) for m in truth}
        learned = learn(d, "coin", runs, Method.EM, outcome=False, start=start)
        assert learned.converged
        errors[n] = _swapped_error(learned, truth)
    # How many runs EM needs, from three looks at a coin each: with 8,000 every entry is within 0.03 of the
    # truth (under one labelling of the states), and the error falls with the runs.
    assert errors[8000] < 0.03 and errors[8000] < errors[500], errors


def test_em_never_lowers_the_likelihood(tmp_path):
    from sensorplan.descriptions.compile import TaskCompiler
    from sensorplan.learning import em
    import sensorplan.learning.learner as learn_module

    d = _coin(tmp_path)
    runs, _ = _witnessed(np.random.default_rng(4), 3000, d)
    compiler = TaskCompiler(d, "coin")
    shapes = learn_module._shapes(compiler, d, ["ann", "bob", "cy"])
    coded = [learn_module._coded(runs, s, (), []) for s in shapes]
    starts = [np.array([[0.6, 0.45], [0.4, 0.55]]) for _ in shapes]
    fit = em.expected_counts(compiler, runs, shapes, coded, (), starts, outcome=False)
    steps = np.diff(fit.log_likelihood)
    assert len(steps) > 5 and np.all(steps >= -1e-7)


@pytest.mark.slow
def test_a_study_of_the_model_world_gives_back_the_files_tables_and_em_with_the_outcome_agrees_with_the_truth(
        tmp_path):
    from sensorplan.sim.study.runs import study_runs
    from sensorplan.sim.study.store import ResultStore
    from sensorplan.sim.study.task_study import TaskStudy

    d = load(FACTORY)
    requests = tuple(d.models[m].default_request() for m in ("thermo", "vibration", "inspector"))
    study = TaskStudy("inspect_machine", requests, runs=3000, seed=7)
    rows = study.rows(list(study.episodes()), d, "auto")
    store = ResultStore(tmp_path / "s", study, d.digest)
    store.open()
    store.append(rows)
    store.append(rows[:500])  # a resumed study's chunk that holds rows again: each counts once
    runs = study_runs(tmp_path / "s")
    assert runs.count == 3000 and runs.reports.num_rows == sum(len(r["reports"]) for r in rows)
    mle = learn(d, "inspect_machine", runs, Method.MLE)
    inside = total = 0
    for m in mle.models:
        seen = ~m.estimate.empty
        ok = (m.estimate.low <= m.prior + 1e-12) & (m.prior <= m.estimate.high + 1e-12)
        inside += int(ok[:, seen].sum())
        total += int(seen.sum() * ok.shape[0])
    assert total > 0 and inside >= 0.85 * total, (inside, total)
    # Without the truth, from the reports and what each outcome revealed, EM comes within 0.03 of it.
    em_fit = learn(d, "inspect_machine", runs, Method.EM)
    for a, b in zip(mle.models, em_fit.models):
        assert np.allclose(a.estimate.table, b.estimate.table, atol=0.03)
