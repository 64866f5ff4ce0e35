"""The junction tree's pair marginals and beliefs against the dense joint, pgmpy's elimination, and pyAgrum."""

import itertools

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from sensorplan.descriptions.networks import read_network
from sensorplan.influence import engines, junction
from sensorplan.influence.chance import ChanceVariable
from sensorplan.influence.limits import TooLarge
from sensorplan.influence.sensing import Finding, SensingProblem, SensoryAction
from support.random_networks import random_variables


def enumerated(variables, findings):
    """The whole joint by enumeration, times the findings."""
    cards = [v.card for v in variables]
    index = {v.name: k for k, v in enumerate(variables)}
    joint = np.zeros(cards)
    for combo in itertools.product(*(range(c) for c in cards)):
        p = 1.0
        for v in variables:
            p *= v.cpt[(combo[index[v.name]], *(combo[index[q]] for q in v.parents))]
        for f in findings:
            p *= f.likelihood[tuple(combo[index[n]] for n in f.variables)]
        joint[combo] = p
    return joint, index


@settings(max_examples=80, deadline=None)
@given(st.integers(0, 10**6), st.integers(0, 10**6))
def test_pair_marginals_and_beliefs_match_enumeration(seed, hypothesis_seed):
    variables = random_variables(seed)
    rng = np.random.default_rng(hypothesis_seed)
    h = variables[int(rng.integers(len(variables)))].name
    seen = [variables[int(k)] for k in rng.integers(len(variables), size=int(rng.integers(0, 3)))]
    findings = tuple(Finding(f"f{k}", (v.name,), rng.random(v.card) * 0.98 + 0.01) for k, v in enumerate(seen))
    joint, index = enumerated(variables, findings)
    tree = junction.build(variables)
    pairs = junction.pair_marginals(tree, variables, h, findings)
    for v in variables:
        keep = tuple(sorted({index[v.name], index[h]}))
        expected = joint.sum(axis=tuple(k for k in range(joint.ndim) if k not in keep))
        if v.name == h:
            expected = np.diag(expected)
        elif index[v.name] > index[h]:
            expected = expected.T
        np.testing.assert_allclose(pairs[v.name], expected, rtol=1e-10, atol=1e-15)
    beliefs, p_e = junction.marginals(tree, variables, findings)
    assert p_e == pytest.approx(joint.sum(), rel=1e-12)
    for v in variables:
        expected = joint.sum(axis=tuple(k for k in range(joint.ndim) if k != index[v.name])) / joint.sum()
        np.testing.assert_allclose(beliefs[v.name], expected, rtol=1e-10, atol=1e-15)


def test_a_subtree_without_findings_whose_tables_sum_out_sends_no_collect_message():
    """b's children c and d each sum their own table out: their messages to b's clique would be all 1."""
    a = ChanceVariable.root("a", ("0", "1"), np.array([0.3, 0.7]))
    b = ChanceVariable("b", ("0", "1"), ("a",), np.array([[0.9, 0.2], [0.1, 0.8]]))
    c = ChanceVariable("c", ("0", "1"), ("b",), np.array([[0.6, 0.1], [0.4, 0.9]]))
    d = ChanceVariable("d", ("0", "1", "2"), ("b",), np.array([[0.5, 0.2], [0.3, 0.3], [0.2, 0.5]]))
    variables = (a, b, c, d)
    tree = junction.build(variables)
    home = tree.holder
    collect = {(home["c"], home["a"]), (home["d"], home["a"])}
    assert not collect & set(junction.calibrated(tree, variables, "a").messages)
    seen = Finding("f", ("c",), np.array([0.9, 0.3]))
    sent = set(junction.calibrated(tree, variables, "a", (seen,)).messages)
    assert (home["c"], home["a"]) in sent and (home["d"], home["a"]) not in sent
    pairs = junction.pair_marginals(tree, variables, "a", (seen,))
    joint, index = enumerated(variables, (seen,))
    np.testing.assert_allclose(pairs["d"], joint.sum(axis=(1, 2)).T, rtol=1e-12)


def test_every_tree_has_the_running_intersection_property():
    for name in ("alarm", "hailfinder", "andes", "pathfinder"):
        variables = [ChanceVariable(v.name, v.states, v.parents, v.cpt)
                     for v in read_network(f"bnlearn:{name}", ".", True).variables]
        tree = junction.build(variables)
        for v in variables:  # the cliques holding a variable are connected in the tree
            holding = {k for k, c in enumerate(tree.cliques) if v.name in c}
            start = next(iter(holding))
            reached, stack = {start}, [start]
            while stack:
                for k in tree.neighbours[stack.pop()]:
                    if k in holding and k not in reached:
                        reached.add(k)
                        stack.append(k)
            assert reached == holding, (name, v.name)


@pytest.mark.parametrize("name", ["alarm", "hepar2"])
def test_the_fast_engine_values_a_large_network_as_pgmpys_elimination_does(name):
    rng = np.random.default_rng(1)
    variables = tuple(ChanceVariable(v.name, v.states, v.parents, v.cpt)
                      for v in read_network(f"bnlearn:{name}", ".", True).variables)
    hypothesis = variables[len(variables) // 2]
    utility = rng.normal(0, 10, size=(3, hypothesis.card))
    chosen = [variables[k] for k in rng.choice(len(variables), size=6, replace=False) if variables[k] is not hypothesis]
    sensing = tuple(SensoryAction(f"see_{v.name}", v.name, v.states, np.eye(v.card)) for v in chosen)
    evidence = Finding("e", (variables[0].name,), np.linspace(0.2, 1.0, variables[0].card))
    problem = SensingProblem(variables, ("a", "b", "c"), {hypothesis.name: utility}, sensing, findings=(evidence,))
    fast, pgmpy = engines.valuation(problem, engine="fast"), engines.valuation(problem, engine="pgmpy")
    np.testing.assert_allclose(fast.evsi, pgmpy.evsi, atol=1e-9)
    assert engines.evpi(problem, engine="fast") == pytest.approx(engines.evpi(problem, engine="pgmpy"), abs=1e-9)
    for v, p in engines.beliefs(problem, "fast").items():
        np.testing.assert_allclose(p, engines.beliefs(problem, "pgmpy")[v], atol=1e-12)


def test_a_finding_about_variables_no_family_joins_is_held_by_one_clique():
    variables = random_variables(3)
    a, b = variables[0], variables[-1]
    finding = Finding("both", (a.name, b.name), np.full((a.card, b.card), 0.5))
    tree = junction.build(variables, [finding.variables])
    beliefs, p_e = junction.marginals(tree, variables, (finding,))
    joint, _ = enumerated(variables, (finding,))
    assert p_e == pytest.approx(joint.sum(), rel=1e-12)


def test_a_tree_is_built_once_per_structure_whatever_the_tables():
    import numpy as np

    from sensorplan.influence.chance import ChanceVariable
    from sensorplan.influence.junction import build

    def network(p):
        a = ChanceVariable.root("a", ("x", "y"), np.array([p, 1 - p]))
        b = ChanceVariable("b", ("x", "y"), ("a",), np.array([[p, 0.5], [1 - p, 0.5]]))
        c = ChanceVariable("c", ("x", "y", "z"), ("b",), np.full((3, 2), 1 / 3))
        return a, b, c

    first = build(network(0.3))
    assert build(network(0.9)) is first                       # other tables, the same structure
    assert build(network(0.3), [("a", "c")]) is not first     # a finding about a and c: one clique holds both
    assert any({"a", "c"} <= set(c) for c in build(network(0.3), [("a", "c")]).cliques)
    with pytest.raises(TypeError):
        first.home["a"] = 0                                   # a kept tree is read only


@settings(max_examples=80, deadline=None)
@given(st.integers(0, 10**6), st.integers(0, 10**6), st.integers(1, 5))
def test_pair_marginals_in_slices_of_the_hypothesis_are_those_of_one_calibration(seed, hypothesis_seed, slice_size):
    """Where the cliques with every state of H would pass the limit, H's states are taken some at a time, with
    the tables cut to them (findings on H among them): the pairs come out the same."""
    variables = random_variables(seed)
    rng = np.random.default_rng(hypothesis_seed)
    hypothesis = variables[int(rng.integers(len(variables)))]
    seen = [variables[int(k)] for k in rng.integers(len(variables), size=int(rng.integers(0, 3)))] + [hypothesis]
    findings = tuple(Finding(f"f{k}", (v.name,), rng.random(v.card) * 0.98 + 0.01) for k, v in enumerate(seen))
    tree = junction.build(variables)
    whole = junction.pair_marginals(tree, variables, hypothesis.name, findings)
    one, names = junction.per_state_entries(tree, hypothesis.name)
    assert hypothesis.name in names
    sliced = junction.pair_marginals(tree, variables, hypothesis.name, findings, limit=one * slice_size)
    assert sliced.keys() == whole.keys()
    for name, table in whole.items():
        np.testing.assert_allclose(sliced[name], table, rtol=1e-12, atol=1e-16)
    joint, index = enumerated(variables, findings)
    assert sliced[hypothesis.name].sum() == pytest.approx(joint.sum(), rel=1e-12)


def test_a_network_beyond_the_limit_for_one_state_of_the_hypothesis_is_refused_naming_its_clique():
    variables = random_variables(5)
    tree = junction.build(variables)
    h = variables[0].name
    one, names = junction.per_state_entries(tree, h)
    with pytest.raises(TooLarge) as info:
        junction.pair_marginals(tree, variables, h, (), limit=one - 1)
    assert info.value.size == one and info.value.limit == one - 1
    assert str(info.value).startswith(f"one state of the hypothesis {h} at a time, the junction tree's largest "
                                      f"clique over ")


@pytest.mark.slow
@pytest.mark.parametrize("name", ["water", "munin", "mildew"])
def test_networks_whose_cliques_pass_the_limit_with_every_state_of_the_hypothesis_are_valued_in_slices(name):
    """bnlearn's water, munin and mildew: a calibration for all of H's states at once would pass 4,194,304
    entries, one for a slice of them does not; every node's EVSI as pyAgrum's LazyPropagation gives it."""
    import tempfile

    from sensorplan.influence.limits import MAX_TABLE_ENTRIES
    from support.pyagrum_bridge import pyagrum_bn, pyagrum_pair_evsi

    rng = np.random.default_rng(0)
    variables = tuple(ChanceVariable(v.name, v.states, v.parents, v.cpt)
                      for v in read_network(f"bnlearn:{name}", ".", True).variables)
    hypothesis = variables[len(variables) // 2]
    tree = junction.build(variables)
    one, _ = junction.per_state_entries(tree, hypothesis.name)
    assert one <= MAX_TABLE_ENTRIES < one * hypothesis.card  # sliced, not whole
    utility = rng.normal(0, 10, size=(hypothesis.card, hypothesis.card))
    sensing = tuple(SensoryAction(f"see_{v.name}", v.name, v.states, np.eye(v.card)) for v in variables
                    if v is not hypothesis)
    problem = SensingProblem(variables, tuple(f"a{k}" for k in range(hypothesis.card)), {hypothesis.name: utility},
                             sensing)
    ours = engines.valuation(problem, engine="fast").evsi
    with tempfile.TemporaryDirectory() as folder:
        theirs = pyagrum_pair_evsi(pyagrum_bn(variables, folder), problem, hypothesis)
    np.testing.assert_allclose(ours, theirs, atol=1e-9)
