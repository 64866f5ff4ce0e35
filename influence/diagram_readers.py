"""Reading whole influence diagrams: pyAgrum's BIFXML and the Hugin NET language (the readers of
:mod:`sensorplan.influence.diagram_io`'s writers).

Both formats list chance (``nature``/``node``), decision and utility variables and
a table for each: a chance table over its parents, the variable itself fastest
(BIFXML) or innermost (NET); a decision's "table" lists its information parents;
a utility's table is over its parents, the last fastest.  The decisions are taken
in the order the diagram's arcs give them (a decision after every decision that
is its ancestor; between decisions no arc orders, the order written), and each
observes the chance variables among its information parents.  What is wrong is a
:class:`DiagramError` naming the variable; the text is parsed, never run.

>>> from sensorplan.influence import examples, solve
>>> from sensorplan.influence.diagram_io import to_bifxml, to_hugin_net
>>> d = examples.godfather()
>>> round(solve(from_bifxml(to_bifxml(d))).meu, 9), round(solve(from_hugin_net(to_hugin_net(d))).meu, 9)
(50.0, 50.0)
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field

import numpy as np

from .chance import ChanceVariable
from .diagram import Decision, InfluenceDiagram, UtilityTable

#: The most table entries a diagram read may hold together.
MAX_DIAGRAM_ENTRIES = 5_000_000


class DiagramError(ValueError):
    """An influence diagram file that cannot be used; the message says what is wrong and where."""


@dataclass
class _Node:
    """A variable as read, before the diagram is put together."""

    kind: str  # chance, decision or utility
    name: str
    states: tuple[str, ...] = ()
    parents: tuple[str, ...] = ()
    numbers: list[float] | None = None
    nested: object = field(default=None, repr=False)


def _ordered_decisions(nodes: dict[str, _Node]) -> list[str]:
    """The decisions in the order the arcs give them; ties in the order written."""
    decisions = [n for n, node in nodes.items() if node.kind == "decision"]
    ancestors: dict[str, set[str]] = {}

    def of(name: str, path: tuple[str, ...] = ()) -> set[str]:
        if name in ancestors:
            return ancestors[name]
        if name in path:
            raise DiagramError(f"the arcs make a cycle through {name}")
        found: set[str] = set()
        for p in nodes[name].parents:
            if p in nodes:
                found |= {p} | of(p, (*path, name))
        ancestors[name] = found
        return found

    for name in nodes:
        of(name)
    ordered: list[str] = []
    waiting = list(decisions)
    while waiting:
        ready = next(d for d in waiting if not (ancestors[d] & set(waiting)))
        ordered.append(ready)
        waiting.remove(ready)
    return ordered


def _diagram(nodes: dict[str, _Node], where: str) -> InfluenceDiagram:
    for node in nodes.values():
        for p in node.parents:
            if p not in nodes:
                raise DiagramError(f"{where}: {node.name} has the parent {p!r}, which is not a variable")
            if nodes[p].kind == "utility":
                raise DiagramError(f"{where}: {node.name} has the utility {p!r} as a parent")
    entries = 0
    cards = {n: len(node.states) for n, node in nodes.items() if node.kind != "utility"}
    chance, utilities = [], []
    for node in nodes.values():
        if node.kind == "decision":
            continue
        shape = tuple(cards[p] for p in node.parents)
        if node.kind == "chance":
            shape = (*shape, cards[node.name])
        entries += math.prod(shape)
        if entries > MAX_DIAGRAM_ENTRIES:
            raise DiagramError(f"{where}: the tables hold over {MAX_DIAGRAM_ENTRIES} entries (at {node.name})")
        numbers = np.asarray(node.numbers if node.numbers is not None else [], dtype=float)
        if numbers.size != math.prod(shape):
            raise DiagramError(f"{where}: {node.name}'s table has {numbers.size} numbers; its parents "
                               f"{', '.join(node.parents) or '(none)'} make {math.prod(shape)}")
        table = numbers.reshape(shape)
        if not np.all(np.isfinite(table)):
            raise DiagramError(f"{where}: {node.name}'s table holds a NaN or an infinite number")
        try:
            if node.kind == "chance":
                chance.append(ChanceVariable(node.name, node.states, node.parents, np.moveaxis(table, -1, 0)))
            else:
                utilities.append(UtilityTable(node.name, node.parents, table))
        except ValueError as exc:
            raise DiagramError(f"{where}: {exc}") from None
    order = _ordered_decisions(nodes)
    decisions = [Decision(d, nodes[d].states, tuple(p for p in nodes[d].parents if nodes[p].kind == "chance"))
                 for d in order]
    if not decisions:
        raise DiagramError(f"{where}: the diagram has no decision; a Bayesian network is read as a task's network")
    try:
        return InfluenceDiagram(chance, decisions, utilities)
    except ValueError as exc:
        raise DiagramError(f"{where}: {exc}") from None


def _refuse_doctype(text: str, where: str) -> None:
    if re.search(r"<!\s*(DOCTYPE|ENTITY)", text[:1 << 16], re.IGNORECASE):
        raise DiagramError(f"{where} declares a document type or entities, which a diagram file needs none of")


def from_bifxml(text: str, where: str = "the BIFXML") -> InfluenceDiagram:
    """An influence diagram from BIFXML 0.3 text with ``nature``, ``decision`` and ``utility`` variables."""
    import xml.etree.ElementTree as ET

    _refuse_doctype(text, where)
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        raise DiagramError(f"{where} is not well-formed XML: {exc}") from None
    network = root.find("NETWORK")
    if root.tag != "BIF" or network is None:
        raise DiagramError(f"{where}: expected <BIF><NETWORK>...</NETWORK></BIF>")
    kinds = {"nature": "chance", "decision": "decision", "utility": "utility"}
    nodes: dict[str, _Node] = {}
    for variable in network.findall("VARIABLE"):
        kind = kinds.get((variable.get("TYPE") or "nature").strip())
        name = (variable.findtext("NAME") or "").strip()
        if kind is None or not name:
            raise DiagramError(f"{where}: a VARIABLE with TYPE {variable.get('TYPE')!r} and NAME {name!r}; "
                               "expected nature, decision or utility, and a name")
        if name in nodes:
            raise DiagramError(f"{where}: variable {name} is declared twice")
        states = tuple((o.text or "").strip() for o in variable.findall("OUTCOME"))
        if kind != "utility" and (not states or len(set(states)) != len(states)):
            raise DiagramError(f"{where}: variable {name} needs distinct outcomes")
        nodes[name] = _Node(kind, name, states)
    defined: set[str] = set()
    for definition in network.findall("DEFINITION"):
        name = (definition.findtext("FOR") or "").strip()
        if name not in nodes:
            raise DiagramError(f"{where}: a DEFINITION for {name!r}, which is not a declared variable")
        if name in defined:
            raise DiagramError(f"{where}: variable {name} is defined twice")
        defined.add(name)
        node = nodes[name]
        node.parents = tuple((g.text or "").strip() for g in definition.findall("GIVEN"))
        table = definition.findtext("TABLE")
        if node.kind != "decision":
            node.numbers = _numbers(table or "", f"{where}: {name}'s table")
    missing = [n for n, node in nodes.items() if node.kind != "decision" and n not in defined]
    if missing:
        raise DiagramError(f"{where}: no DEFINITION for {', '.join(missing[:10])}")
    return _diagram(nodes, where)


def _numbers(text: str, what: str) -> list[float]:
    try:
        return [float(x) for x in text.split()]
    except ValueError:
        raise DiagramError(f"{what} holds something that is not a number") from None


_TOKEN = re.compile(r'\s*(?:(%[^\n]*)|("(?:[^"\\]|\\.)*")|([()\{\};=|])|([^\s()\{\};=|"]+))')


def _tokens(text: str, where: str) -> Iterator[str]:
    at = 0
    while at < len(text):
        match = _TOKEN.match(text, at)
        if match is None or match.end() == at:
            if text[at:].strip():
                raise DiagramError(f"{where}: cannot read {text[at:at + 20]!r}")
            return
        at = match.end()
        if match.group(1) is not None:
            continue
        yield next(g for g in match.groups()[1:] if g is not None)


class _Net:
    """A recursive-descent reader of the Hugin NET language (the parts an influence diagram needs)."""

    def __init__(self, text: str, where: str) -> None:
        self.tokens = list(_tokens(text, where))
        self.at = 0
        self.where = where

    def peek(self) -> str | None:
        return self.tokens[self.at] if self.at < len(self.tokens) else None

    def take(self, expected: str | None = None) -> str:
        token = self.peek()
        if token is None or (expected is not None and token != expected):
            raise DiagramError(f"{self.where}: expected {expected or 'more'}, found {token or 'the end'}")
        self.at += 1
        return token

    def value(self, depth: int = 0) -> object:
        if depth > 64:
            raise DiagramError(f"{self.where}: lists nested too deeply")
        if self.peek() == "(":
            self.take("(")
            items = []
            while self.peek() != ")":
                items.append(self.value(depth + 1))
            self.take(")")
            return items
        token = self.take()
        return token[1:-1] if token.startswith('"') else token

    def block(self) -> dict[str, object]:
        self.take("{")
        fields: dict[str, object] = {}
        while self.peek() != "}":
            key = self.take()
            self.take("=")
            fields[key] = self.value()
            self.take(";")
        self.take("}")
        return fields

    def read(self) -> dict[str, _Node]:
        nodes: dict[str, _Node] = {}
        kinds = {"node": "chance", "discrete": "chance", "decision": "decision", "utility": "utility"}
        while self.peek() is not None:
            word = self.take()
            if word == "net":
                self.block()
            elif word in kinds:
                if word == "discrete":
                    self.take("node")
                name = self.take()
                fields = self.block()
                states = fields.get("states", [])
                if not isinstance(states, list) or not all(isinstance(s, str) for s in states):
                    raise DiagramError(f"{self.where}: {name}'s states must be a list of strings")
                if name in nodes:
                    raise DiagramError(f"{self.where}: {name} is declared twice")
                nodes[name] = _Node(kinds[word], name, tuple(states))
            elif word == "potential":
                self.take("(")
                name = self.take()
                parents = []
                if self.peek() == "|":
                    self.take("|")
                while self.peek() != ")":
                    parents.append(self.take())
                self.take(")")
                fields = self.block()
                if name not in nodes:
                    raise DiagramError(f"{self.where}: a potential for {name!r}, which is not declared")
                nodes[name].parents = tuple(parents)
                if "data" in fields:
                    nodes[name].numbers = _numbers(" ".join(_flat(fields["data"])), f"{self.where}: {name}'s data")
            else:
                raise DiagramError(f"{self.where}: unexpected {word!r}; expected net, node, decision, utility or "
                                   "potential")
        return nodes


def _flat(value: object) -> Iterator[str]:
    if isinstance(value, list):
        for item in value:
            yield from _flat(item)
    else:
        yield str(value)


def from_hugin_net(text: str, where: str = "the NET") -> InfluenceDiagram:
    """An influence diagram from the Hugin NET language: ``node``, ``decision`` and ``utility`` blocks and
    a ``potential`` for each (a decision's lists its information parents)."""
    nodes = _Net(text, where).read()
    return _diagram(nodes, where)


def read_diagram(text: str, ending: str, where: str) -> InfluenceDiagram:
    """The diagram in ``text``, by the file name's ``ending``: ``.bifxml``/``.xml`` BIFXML, ``.net`` NET."""
    if ending in (".bifxml", ".xml", ".xmlbif"):
        return from_bifxml(text, where)
    if ending == ".net":
        return from_hugin_net(text, where)
    raise DiagramError(f"{where}: a whole influence diagram is read from .bifxml (pyAgrum's BIFXML) or .net "
                       "(Hugin's NET)")


__all__: Sequence[str] = ["DiagramError", "MAX_DIAGRAM_ENTRIES", "from_bifxml", "from_hugin_net", "read_diagram"]
