"""Sensors that wear: the share of uninformative reports grows linearly with the age, in the model world and in
the pybullet world alike; the oracle's tables are the worn ones; a bad --wear is refused by name."""

import asyncio
import math

import numpy as np
import pytest

from sensorplan.descriptions import load_library
from sensorplan.descriptions.compile import State, TaskCompiler
from sensorplan.descriptions.model import Request
from sensorplan.sim.door import door_episode
from sensorplan.sim.lifelong import Lifelong
from sensorplan.sim.task_episode import run_task
from sensorplan.sim.wear import Wear, check_wear, oracle, wear_rng

FACTORY = load_library("factory")
DOOR = load_library("door")
THERMO = Request("thermo", {"arm": 1.0, "thermometer": 2.0})


def _reports(result):
    return [(r.model, r.report) for c in result.cycles for r in c.reports]


def _expected_worn(seed, models, reports):
    """What a fully worn sensor reports: for each of its reports in turn, one of the model's drawn uniformly from
    the episode's own wear draws."""
    rng = wear_rng(seed)
    out = []
    for model in models:
        rng.random()
        out.append(reports[model][int(rng.integers(len(reports[model])))])
    return out


@pytest.mark.parametrize("seed", range(6))
def test_a_fully_worn_sensor_in_the_model_world_reports_the_wear_s_uniform_draws(seed):
    run = run_task(FACTORY, "inspect_machine", [THERMO], truth={"machine": "machine_ok"}, seed=seed,
                   lifelong=Lifelong(wear=(Wear("thermo", 0.5),), age=2))
    got = _reports(run.result)
    assert [m for m, _ in got] == ["thermo"]
    assert [r for _, r in got] == _expected_worn(seed, ["thermo"], {"thermo": ("runs_hot", "runs_cool")})


@pytest.mark.parametrize("seed", range(3))
def test_a_fully_worn_sensor_in_the_pybullet_world_reports_the_wear_s_uniform_draws(seed):
    wear = (Wear("pinger_sonars", 1.0), Wear("beta_est_linestriper", 1.0))
    episode = asyncio.run(door_episode(90.0, 0.05, "sim", seed, lifelong=Lifelong(wear=wear, age=1)))
    got = _reports(episode.result)
    worn = [(m, r) for m, r in got if m in ("pinger_sonars", "beta_est_linestriper")]
    assert worn, got
    reports = {m: DOOR.models[m].report_names() for m, _ in worn}
    assert [r for _, r in worn] == _expected_worn(seed, [m for m, _ in worn], reports)


def test_a_half_worn_sensor_reports_as_the_mixed_table_says():
    # P(runs_hot | ok) = 0.1 in the files; half worn: 0.5 x 0.1 + 0.5 / 2 = 0.3.
    n = 3000
    hot = sum(_reports(run_task(FACTORY, "inspect_machine", [THERMO], truth={"machine": "machine_ok"}, seed=s,
                                lifelong=Lifelong(wear=(Wear("thermo", 0.01),), age=50)).result)[0][1] == "runs_hot"
              for s in range(n))
    assert abs(hot / n - 0.3) < 4 * math.sqrt(0.3 * 0.7 / n)


def test_an_unworn_sensor_reports_as_without_wear_and_wear_draws_do_not_move_the_world_s():
    for seed in range(10):
        plain = run_task(FACTORY, "inspect_machine", [THERMO], seed=seed)
        young = run_task(FACTORY, "inspect_machine", [THERMO], seed=seed,
                         lifelong=Lifelong(wear=(Wear("thermo", 0.01),), age=0))
        assert _reports(plain.result) == _reports(young.result)
        assert plain.truth == young.truth


@pytest.mark.parametrize("age, fraction", [(0, 0.0), (1, 0.3), (3, 0.9), (4, 1.0), (100, 1.0)])
def test_the_oracle_s_tables_are_the_worn_mixture_in_every_state(age, fraction):
    worn = oracle(DOOR, [Wear("beta_est_linestriper", 0.3)], age)
    files = TaskCompiler(DOOR, "door_traverser")
    known = TaskCompiler(worn, "door_traverser")
    request = [Request("beta_est_linestriper", {"linestriper": 8.0})]
    for u in (0.02, 0.15, 0.4):
        state = State({"uncertainty": u, "heading_uncertainty": 2.0})
        p = files.compile(state, request).problem.sensing[0].likelihood
        q = known.compile(state, request).problem.sensing[0].likelihood
        np.testing.assert_allclose(q, (1 - fraction) * p + fraction / 2, rtol=0, atol=1e-15)


@pytest.mark.parametrize("text, message", [
    ("thermo", "is not MODEL:RATE"), (":0.1", "is not MODEL:RATE"), ("thermo:fast", "'fast' is not a number"),
    ("thermo:-0.1", "is not from 0 to 1"), ("thermo:2", "is not from 0 to 1"), ("thermo:nan", "is not from 0 to 1"),
    ("thermo:inf", "is not from 0 to 1"),
])
def test_a_wear_that_is_not_a_model_and_a_rate_from_0_to_1_is_refused(text, message):
    with pytest.raises(ValueError, match=message):
        Wear.parse(text)


def test_a_worn_model_must_be_one_of_the_task_s_and_named_once():
    with pytest.raises(ValueError, match="no model 'termo'; did you mean thermo"):
        check_wear(FACTORY, "inspect_machine", [Wear("termo", 0.1)])
    with pytest.raises(ValueError, match="worn twice"):
        check_wear(FACTORY, "inspect_machine", [Wear("thermo", 0.1), Wear("thermo", 0.2)])
