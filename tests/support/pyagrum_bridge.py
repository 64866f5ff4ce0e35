"""Our influence diagrams rebuilt in pyAgrum, the independent solver we check against."""

from __future__ import annotations

import itertools

import pyagrum as gum

from sensorplan.influence import InfluenceDiagram


def to_pyagrum(diagram: InfluenceDiagram) -> gum.InfluenceDiagram:
    gid = gum.InfluenceDiagram()
    ids: dict[str, int] = {}
    for name in diagram.chance_variables:
        ids[name] = gid.addChanceNode(gum.LabelizedVariable(name, name, list(diagram.states(name))))
    for d in diagram.decisions:
        ids[d.name] = gid.addDecisionNode(gum.LabelizedVariable(d.name, d.name, list(d.actions)))
    for u in diagram.utilities:
        ids[u.name] = gid.addUtilityNode(gum.LabelizedVariable(u.name, u.name, 1))
    for name in diagram.chance_variables:
        for p in diagram.network.parents(name):
            gid.addArc(ids[p], ids[name])
    for d in diagram.decisions:
        for x in d.observes:
            gid.addArc(ids[x], ids[d.name])
    for u in diagram.utilities:
        for p in u.parents:
            gid.addArc(ids[p], ids[u.name])
    for name in diagram.chance_variables:
        var = diagram.network.variable(name)
        for combo in itertools.product(*(range(diagram.network.card(p)) for p in var.parents)):
            where = {p: diagram.states(p)[i] for p, i in zip(var.parents, combo)}
            column = var.cpt[(slice(None), *combo)].tolist()
            if where:
                gid.cpt(ids[name])[where] = column
            else:
                gid.cpt(ids[name]).fillWith(column)
    for u in diagram.utilities:
        for combo in itertools.product(*(range(diagram.network.card(p)) for p in u.parents)):
            where = {p: diagram.states(p)[i] for p, i in zip(u.parents, combo)}
            gid.utility(ids[u.name])[where] = float(u.table[combo])
    return gid


def pyagrum_meu(diagram: InfluenceDiagram) -> float:
    """The MEU by pyAgrum's Shafer-Shenoy LIMID inference, decisions in our order."""
    gid = to_pyagrum(diagram)
    inference = gum.ShaferShenoyLIMIDInference(gid)
    if len(diagram.decisions) > 1:
        inference.addNoForgettingAssumption([d.name for d in diagram.decisions])
    inference.makeInference()
    return float(inference.MEU()["mean"])


def pyagrum_network_meu(problem, observe) -> float:
    """The MEU of a networked sensing problem (its findings entered as evidence) by pyAgrum.

    Each finding is a two-state node (seen, unseen) under the variables it spoke of,
    observed by the decision, as the robot saw it, and set to ``seen``.
    """
    from sensorplan.influence.sensing import ACTUATOR
    from sensorplan.influence.sensing import to_influence_diagram as network_diagram

    gid = to_pyagrum(network_diagram(problem, observe))
    for k, finding in enumerate(problem.findings):
        name = f"finding{k}"
        node = gid.addChanceNode(gum.LabelizedVariable(name, name, ["seen", "unseen"]))
        for v in finding.variables:
            gid.addArc(gid.idFromName(v), node)
        gid.addArc(node, gid.idFromName(ACTUATOR))
        for combo in itertools.product(*(range(len(problem.variable(v).states)) for v in finding.variables)):
            where = {v: problem.variable(v).states[i] for v, i in zip(finding.variables, combo)}
            p = float(finding.likelihood[combo])
            gid.cpt(node)[where] = [p, 1.0 - p]
    inference = gum.ShaferShenoyLIMIDInference(gid)
    for k in range(len(problem.findings)):
        inference.addEvidence(f"finding{k}", "seen")
    inference.makeInference()
    return float(inference.MEU()["mean"])


def pyagrum_bn(variables, folder) -> gum.BayesNet:
    """Our network in pyAgrum, through a BIFXML file in ``folder`` (pyAgrum reads a .bif file's numbers in
    single precision); states by position, since pyAgrum makes names such as <7.5 and >=7.5 (child) one."""
    import os

    from sensorplan.influence.diagram_io import bn_text
    from sensorplan.influence.network import ChanceNetwork, ChanceVariable

    path = os.path.join(str(folder), "network.bifxml")
    plain = [ChanceVariable(v.name, tuple(f"s{k}" for k in range(v.card)), v.parents, v.cpt) for v in variables]
    with open(path, "w") as f:
        f.write(bn_text(ChanceNetwork(plain), "xmlbif"))
    return gum.loadBN(path)


def pyagrum_pair_evsi(bn: gum.BayesNet, problem, hypothesis) -> list[float]:
    """The EVSI of each of ``problem``'s requests (each a perfect observation of one node), for a utility on
    ``hypothesis`` alone, from pyAgrum's LazyPropagation: one run for P(H), one per state of H for P(O | h)."""
    import numpy as np

    utility = problem.utilities[hypothesis.name]
    inference = gum.LazyPropagation(bn)
    inference.makeInference()
    prior = np.array(inference.posterior(hypothesis.name).toarray())
    given: dict[str, list[np.ndarray]] = {s.variables[0]: [] for s in problem.sensing}
    for h in range(hypothesis.card):
        inference.setEvidence({hypothesis.name: h})
        inference.makeInference()
        for name in given:
            given[name].append(np.array(inference.posterior(name).toarray()))
    base = float(np.max(utility @ prior))
    out = []
    for s in problem.sensing:
        joint = np.stack(given[s.variables[0]], axis=1) * prior[None, :]  # P(o, h)
        out.append(float((joint @ utility.T).max(axis=1).sum()) - base)
    return out
