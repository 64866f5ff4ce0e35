"""Random tasks whose world variables form a Bayesian network, written as description files, by seed.

Each task has two to four variables of two or three states, each with up to two
parents among the variables before it (listed in the variables block in a
shuffled order), one to four models each testifying about one or two variables,
and utilities for some of the variables only (the others are hidden or speak
through the network).  Every table is a constant, so the files need no trust.
"""

from __future__ import annotations

import itertools

import numpy as np

from sensorplan.descriptions.model import Request
from sensorplan.influence.chance import ChanceVariable


def _column(rng: np.random.Generator, n: int) -> list[str]:
    p = rng.dirichlet(np.full(n, 0.8))
    p[rng.random(n) < 0.1] = 0.0
    if p.sum() == 0:
        p[0] = 1.0
    p = p / p.sum()
    values = [repr(float(x)) for x in p[:-1]]
    return values + [repr(max(0.0, 1.0 - sum(float(v) for v in values)))]


def network_task(seed: int) -> tuple[dict[str, str], list[Request]]:
    """The files (name -> text) of a random networked task ``net``, and a request for each of its models."""
    rng = np.random.default_rng(seed)
    k = int(rng.integers(2, 5))
    states = [[f"v{i}_s{j}" for j in range(int(rng.integers(2, 4)))] for i in range(k)]
    parents = []
    for i in range(k):
        earlier = [j for j in range(i) if rng.random() < 0.5]
        parents.append(list(rng.permutation(earlier)[:2]) if earlier else [])
    n_models = int(rng.integers(1, 5))
    models = []
    for m in range(n_models):
        size = 1 if k == 1 else int(rng.integers(1, 3))
        spoken = sorted(rng.choice(k, size=size, replace=False).tolist())
        models.append((f"m{m}", spoken, [f"m{m}_r{j}" for j in range(int(rng.integers(2, 4)))]))
    if not any(parents) and not any(len(s) > 1 for _, s, _ in models):
        parents[1] = [0]
    aimed = [i for i in range(k) if rng.random() < 0.6] or [int(rng.integers(0, k))]
    actions = [f"a{i}" for i in range(int(rng.integers(2, 4)))]
    all_states = [z for s in states for z in s]
    reports = [r for _, _, rs in models for r in rs]
    order = rng.permutation(k).tolist()
    lines = [f"%aa {' '.join(actions)}", f"%ws {' '.join(all_states)}", f"%r {' '.join(reports)}", "", "%%", "",
             'sensor "s" { 9 "stime" }', "", 'task "net" {',
             f"    modules {{ {' '.join(name for name, _, _ in models)} }}",
             f"    actuator_actions {{ {' '.join(actions)} }}",
             f"    world_states {{ {' '.join(all_states)} }}",
             "    variables {",
             *(f"        v{i} {{ {' '.join(states[i])} }}" for i in order),
             "    }", '    delta = "0.01"', "    utilities {"]
    for i in aimed:
        for a in actions:
            for z in states[i]:
                lines.append(f'        U( {a} , {z} ) = "{int(rng.integers(-50, 51))}"')
    lines += ["    }", "    priors {"]
    for i in range(k):
        for combo in itertools.product(*(states[p] for p in parents[i])):
            given = f" | {' , '.join(combo)}" if combo else ""
            for z, p in zip(states[i], _column(rng, len(states[i]))):
                lines.append(f'        P( {z}{given} ) = "{p}"')
    lines += ["    }", "}", ""]
    for name, spoken, rs in models:
        lines += [f'mmodel "{name}" {{', f"    reports {{ {' '.join(rs)} }}",
                  f"    world_states {{ {' '.join(z for i in spoken for z in states[i])} }}", "    probs {"]
        for combo in itertools.product(*(states[i] for i in spoken)):
            for x, p in zip(rs, _column(rng, len(rs))):
                lines.append(f'        P( {x} | {" , ".join(combo)} ) = "{p}"')
        lines += ["    }", "}", ""]
    requests = [Request(name, {"s": float(rng.integers(1, 5))}) for name, _, _ in models]
    return {"net.desc": "\n".join(lines)}, requests


def random_variables(seed: int) -> list[ChanceVariable]:
    """Two to seven variables of two or three states, each with up to three parents before it, by seed."""
    rng = np.random.default_rng(seed)
    n = int(rng.integers(2, 8))
    out: list[ChanceVariable] = []
    for i in range(n):
        card = int(rng.integers(2, 4))
        parents = [out[p].name for p in sorted(rng.choice(i, size=min(i, int(rng.integers(0, 4))), replace=False))] \
            if i else []
        shape = (card, *(next(v.card for v in out if v.name == p) for p in parents))
        table = rng.gamma(0.8, size=shape)
        out.append(ChanceVariable(f"v{i}", tuple(f"s{k}" for k in range(card)), tuple(parents),
                                  table / table.sum(axis=0, keepdims=True)))
    return out
