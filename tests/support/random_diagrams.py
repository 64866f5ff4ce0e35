"""Random influence diagrams that respect the information constraints, by seed.

Chance variables get a time slot s: observed before decision s+1, or never
(s = number of decisions).  A variable may depend on earlier variables of the same
or an earlier slot and on decisions taken before its slot, so nothing a decision
observes is influenced by it or a later decision.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sensorplan.influence import ChanceVariable, Decision, InfluenceDiagram, UtilityTable


@dataclass
class RandomCase:
    diagram: InfluenceDiagram
    report: ChanceVariable  # a new observation about a variable no decision influences
    slots: dict[str, int]


def random_cpt(rng: np.random.Generator, card: int, parent_cards: list[int], zeros: bool = True) -> np.ndarray:
    table = rng.gamma(0.7, size=(card, *parent_cards))
    if zeros:
        table[rng.random(table.shape) < 0.1] = 0.0
    first = (np.arange(card) == 0).reshape(-1, *[1] * len(parent_cards))
    table = np.where((table.sum(axis=0, keepdims=True) == 0) & first, 1.0, table)
    return table / table.sum(axis=0, keepdims=True)


def random_case(seed: int) -> RandomCase:
    rng = np.random.default_rng(seed)
    n_decisions = int(rng.integers(1, 3))
    decisions_actions = [tuple(f"d{k}a{i}" for i in range(int(rng.integers(2, 5)))) for k in range(n_decisions)]
    decision_names = [f"D{k}" for k in range(n_decisions)]
    n_chance = int(rng.integers(2, 6))
    slots = sorted(int(rng.integers(0, n_decisions + 1)) for _ in range(n_chance))
    slots[0] = 0  # the first variable is a root no decision influences
    chance: list[ChanceVariable] = []
    cards: dict[str, int] = {d: len(a) for d, a in zip(decision_names, decisions_actions)}
    slot_of: dict[str, int] = {}
    for i, slot in enumerate(slots):
        name = f"X{i}"
        card = int(rng.integers(2, 4))
        candidates = [v.name for v in chance if slot_of[v.name] <= slot]
        parents = [p for p in candidates if rng.random() < 0.45][:2]
        if i > 0:
            parents += [d for k, d in enumerate(decision_names) if k < slot and rng.random() < 0.5]
        cpt = random_cpt(rng, card, [cards[p] for p in parents])
        chance.append(ChanceVariable(name, tuple(f"s{j}" for j in range(card)), tuple(parents), cpt))
        cards[name] = card
        slot_of[name] = slot
    decisions = [
        Decision(d, acts, tuple(v.name for v in chance if slot_of[v.name] <= k))
        for k, (d, acts) in enumerate(zip(decision_names, decisions_actions))
    ]
    utilities = []
    n_utilities = int(rng.integers(1, 3))
    for u in range(n_utilities):
        parents = [d for d in decision_names if rng.random() < 0.7] or [decision_names[-1]]
        if u == n_utilities - 1:  # every decision matters to the utility
            parents = list(dict.fromkeys(parents + decision_names))
        parents += [v.name for v in chance if rng.random() < 0.5] or [chance[-1].name]
        table = np.round(rng.uniform(-100, 100, size=[cards[p] for p in parents]), 3)
        utilities.append(UtilityTable(f"U{u}", tuple(parents), table))
    diagram = InfluenceDiagram(chance, decisions, utilities)
    free = [v.name for v in chance if not (diagram.network.descendants(decision_names[0]) & {v.name})
            and not any(d in v.parents for d in decision_names)]
    influenced = set().union(*(diagram.network.descendants(d) for d in decision_names))
    free = [n for n in free if n not in influenced]
    parent = free[int(rng.integers(0, len(free)))]
    n_reports = int(rng.integers(2, 4))
    report = ChanceVariable(
        "R", tuple(f"r{j}" for j in range(n_reports)), (parent,), random_cpt(rng, n_reports, [cards[parent]])
    )
    return RandomCase(diagram, report, slot_of)


def sparse_case(seed: int, n_chance: int = 40, n_decisions: int = 3) -> InfluenceDiagram:
    """A sparse random diagram: ``n_chance`` binary or ternary chance variables, each with at
    most two parents among the few before it, ``n_decisions`` decisions each observing one
    or two new variables, and small utility tables.  Its joint table would be far too big to
    build; its largest elimination factor is small."""
    rng = np.random.default_rng(seed)
    observed = [int(rng.integers(1, 3)) for _ in range(n_decisions)]
    slots = [k for k, n in enumerate(observed) for _ in range(n)]
    slots += [n_decisions] * (n_chance - len(slots))
    decision_names = [f"D{k}" for k in range(n_decisions)]
    actions = {d: tuple(f"{d}a{i}" for i in range(int(rng.integers(2, 4)))) for d in decision_names}
    cards: dict[str, int] = {d: len(a) for d, a in actions.items()}
    chance: list[ChanceVariable] = []
    slot_of: dict[str, int] = {}
    for i, slot in enumerate(slots):
        name = f"X{i}"
        card = int(rng.integers(2, 4))
        nearby = [v.name for v in chance[-4:] if slot_of[v.name] <= slot]
        parents = [p for p in nearby if rng.random() < 0.5][:2]
        parents += [d for k, d in enumerate(decision_names) if k < slot and rng.random() < 0.2][:1]
        chance.append(ChanceVariable(name, tuple(f"s{j}" for j in range(card)), tuple(parents),
                                     random_cpt(rng, card, [cards[p] for p in parents], zeros=False)))
        cards[name], slot_of[name] = card, slot
    decisions = [Decision(d, actions[d], tuple(v.name for v in chance if slot_of[v.name] <= k))
                 for k, d in enumerate(decision_names)]
    utilities = []
    for k, d in enumerate(decision_names):
        later = [v.name for v in chance if slot_of[v.name] > k]
        over = (d, *rng.choice(later, size=2, replace=False).tolist())
        utilities.append(UtilityTable(f"U{k}", over, rng.normal(0, 10, size=tuple(cards[p] for p in over))))
    return InfluenceDiagram(chance, decisions, utilities)
