"""Parsing sensor, task and module description files (sec. 6.4, appendix A).

The grammar (``grammar.lark``, LALR with lark's contextual lexer) reads the paper's
syntax with free whitespace and ``#`` comments; this module turns the parse tree
into the typed model of :mod:`sensorplan.descriptions.model`, checking what a
single file can show on its own: the fields every task and model needs, each
given once; duplicate entries; numbers of tokens.  Everything keeps its place.

>>> f = parse_text('%% sensor "vehicle" { 1 "stime" }', "sensors.desc")
>>> f.sensors[0].name, f.sensors[0].tokens, str(f.sensors[0].where)
('vehicle', 1, 'sensors.desc:1:11')
"""

from __future__ import annotations

import keyword
import math
import unicodedata
from typing import Any
from functools import lru_cache
from importlib.resources import files

from lark import Lark, Token, Tree
from lark.exceptions import UnexpectedCharacters, UnexpectedEOF, UnexpectedInput, UnexpectedToken

from sensorplan.influence.choices import SEMANTICS, CostRule

from .errors import DescriptionError, Problem, clip, shown
from .expressions import RESERVED
from .limits import MAX_NAME_CHARS, MAX_SECONDS, MAX_TOKENS, MESSAGE_VALUE_CHARS
from .parser_cache import cached_parser
from .model import (
    CodeSection,
    Declarations,
    DescriptionFile,
    Expression,
    Location,
    ModuleModel,
    Name,
    Sensor,
    Task,
    VariableDeclaration,
)
from .suggestions import nearest

_TERMINAL_NAMES = {
    "QUOTED": 'a quoted string ("...")',
    "NAME": "a name",
    "NUMBER": "a number",
    "DECLARE": "a declaration (%aa, %ws or %r)",
    "CODE_BLOCK": "a code block (%{ ... %})",
    "BODY_START": "'%%' (the start of the main body)",
    "FUNCTIONS": "'%%' (the start of the functions section)",
    "$END": "the end of the file",
}


@lru_cache(maxsize=1)
def _parser() -> Lark:
    grammar = files("sensorplan.descriptions").joinpath("grammar.lark").read_text(encoding="utf-8")
    return cached_parser(grammar, parser="lalr", lexer="contextual", maybe_placeholders=False)


def parse_text(text: str, path: str) -> DescriptionFile:
    """Parse one description file's text; raise :class:`DescriptionError` if it is broken.

    Only what one file can show is checked here; :func:`~sensorplan.descriptions.loader.load`
    checks files against each other.

    Examples
    --------
    >>> f = parse_text('%% sensor "arm" { 2 "stime * 3" }', "arm.desc")
    >>> s = f.sensors[0]
    >>> s.name, s.tokens, s.cost.source, str(s.cost.where)
    ('arm', 2, 'stime * 3', 'arm.desc:1:22')
    >>> try:
    ...     parse_text('%% sensor "arm" { two "stime" }', "arm.desc")
    ... except DescriptionError as error:
    ...     print(error)
    arm.desc:1:19: unexpected 'two'; expected a number
    """
    if not text.strip():
        raise DescriptionError.at(Location(path, 1, 1), "the file is empty; expected a sensor, task or module description")
    try:
        tree = _parser().parse(text)
    except UnexpectedInput as exc:
        raise DescriptionError([_syntax_problem(exc, path, text)]) from None
    return _Builder(path).file(tree)


def _describe_expected(expected: set[str]) -> str:
    parser = _parser()
    names = []
    for terminal in sorted(expected):
        if terminal in _TERMINAL_NAMES:
            names.append(_TERMINAL_NAMES[terminal])
            continue
        try:
            pattern = parser.get_terminal(terminal).pattern
        except KeyError:
            names.append(terminal)
            continue
        names.append(f"'{pattern.value}'" if pattern.type == "str" else terminal)
    names = sorted(set(names))
    return names[0] if len(names) == 1 else "one of " + ", ".join(names)


def _syntax_problem(exc: UnexpectedInput, path: str, text: str) -> Problem:
    if isinstance(exc, UnexpectedEOF) or (isinstance(exc, UnexpectedToken) and exc.token.type == "$END"):
        lines = text.splitlines() or [""]
        where = Location(path, len(lines), len(lines[-1]) + 1)
        return Problem(where, f"the file ends too early; expected {_describe_expected(set(exc.expected))}")
    where = Location(path, exc.line, exc.column)
    if isinstance(exc, UnexpectedCharacters):
        pos = exc.pos_in_stream if exc.pos_in_stream is not None else len(text)
        char = text[pos] if pos < len(text) else ""
        hint = ""
        if char == '"':
            hint = " (a quoted string must end on the line it starts)"
        elif char == "%":
            hint = " (declarations are %aa, %ws and %r, and come before the first %%)"
        expected = _describe_expected(set(exc.allowed or ()))
        return Problem(where, f"unexpected character {char!r}{hint}; expected {expected}")
    assert isinstance(exc, UnexpectedToken)
    return Problem(where, f"unexpected {shown(str(exc.token.value))}; "
                          f"expected {_describe_expected(set(exc.expected))}")


def entry_text(key: tuple[str, ...], spelling: str) -> str:
    """An entry as written: ``U( a , z )``, ``U( a , z1 , z2 )``, ``P( x | z )``, ``P( z | p1 , p2 )``."""
    if spelling.startswith("P") and len(key) > 1:
        return f"P( {key[0]} | {' , '.join(key[1:])} )"
    if spelling.startswith("U"):
        return f"U( {' , '.join(key)} )"
    return spelling.format(*key)


class _Builder:
    """Parse tree -> typed model, collecting every problem before raising.

    lark's trees are untyped (a child is a token or a subtree); the grammar fixes
    which each child is, so the leaves take ``Any`` and trust it.
    """

    def __init__(self, path: str) -> None:
        self.path = path
        self.problems: list[Problem] = []

    def at(self, item: Any, fallback: Any = None) -> Location:
        """Where a token, or the first token of a subtree (or ``fallback``'s place), stands."""
        if isinstance(item, Tree):
            token = next(item.scan_values(lambda v: isinstance(v, Token)), fallback)
            if token is None:
                return Location(self.path, 1, 1)
            item = token
        return Location(self.path, item.line or 1, item.column or 1)

    def problem(self, where: Location, message: str) -> None:
        self.problems.append(Problem(where, message))

    # -- leaves ----------------------------------------------------------------------
    def name(self, tree: Tree) -> Name:
        token = tree.children[0]
        text = str(token)
        if len(text) > MAX_NAME_CHARS:
            self.problem(self.at(token), f"the name {shown(text)} is too long; at most {MAX_NAME_CHARS} characters")
        return Name(text, self.at(token))

    def state(self, tree: Tree) -> Name:
        """A world state: a name, or a quoted one (``"0-3_days"``, ``">=7.5"``), which must be printable and
        not be empty."""
        token: Any = tree.children[0]
        if token.type != "QUOTED":
            return self.name(Tree("name", [token]))
        text = str(token)[1:-1]
        where = self.at(token)
        if len(text) > MAX_NAME_CHARS:
            self.problem(where, f"the state {shown(text)} is too long; at most {MAX_NAME_CHARS} characters")
        elif not text.strip() or text != text.strip():
            self.problem(where, f"the state {shown(text)} is empty or starts or ends with a space")
        elif any(unicodedata.category(c) in ("Cc", "Cf") for c in text):
            self.problem(where, f"the state {shown(text)} holds a control character; a state is printed, so it "
                                "may hold none")
        return Name(text, where)

    def ref(self, tree: Tree) -> Name:
        """A state as an entry names it: ``STATE``, ``"STATE"``, or qualified, ``VAR = STATE``."""
        if len(tree.children) == 1:
            return self.state(tree.children[0])
        variable, state = tree.children
        named = self.state(state)
        return Name(f"{variable}={named.text}", self.at(variable), variable=str(variable))

    def head(self, tree: Tree) -> Name:
        """A name in an entry's head: an action's or report's name, or a state."""
        if tree.data == "ref":
            return self.ref(tree)
        if tree.data == "state":
            return self.state(tree)
        return self.name(tree)

    def label(self, token: Any) -> str:
        """A sensor's, task's or model's quoted name, without its quotes; one that holds a control character
        (a terminal escape, a bidirectional override) is a problem, since names are printed."""
        text = str(token)[1:-1]
        if len(text) > MAX_NAME_CHARS:
            self.problem(self.at(token), f"the name {shown(text)} is too long; at most {MAX_NAME_CHARS} characters")
        unprintable = next((c for c in text if unicodedata.category(c) in ("Cc", "Cf")), None)
        if unprintable is not None:
            self.problem(self.at(token), f"the name {shown(text)} holds the control character "
                                         f"U+{ord(unprintable):04X}; a name is printed, so it may hold none")
        return text

    def quoted(self, token: Any, head: tuple[Name, ...] = ()) -> Expression:
        # The expression starts one column after the opening quote.
        return Expression(str(token)[1:-1], Location(self.path, token.line or 1, (token.column or 0) + 1), head=head)

    def entries(self, block: Tree, spelling: str) -> dict[tuple[str, ...], Expression]:
        """``U( a , z ) = "..."``-like entries by their head names; a repeat is a problem."""
        out: dict[tuple[str, ...], Expression] = {}
        for entry in block.children:
            *heads, value = entry.children
            names = tuple(self.head(h) for h in heads)
            key = tuple(n.text for n in names)
            if key in out:
                self.problem(names[0].where, f"{entry_text(key, spelling)} is given twice "
                                             f"(first at {out[key].head[0].where})")
                continue
            out[key] = self.quoted(value, names)
        return out

    def names(self, tree: Tree, what: str) -> tuple[Name, ...]:
        return self._unique([self.head(c) for c in tree.children], what, "is listed twice")

    # -- file ------------------------------------------------------------------------
    def file(self, tree: Tree) -> DescriptionFile:
        preamble_tree = tree.children[0]
        preamble = None
        declared: dict[str, list[Name]] = {"%aa": [], "%ws": [], "%r": []}
        for part in preamble_tree.children:
            if part.data == "code_block":
                token = part.children[0]
                preamble = CodeSection(str(token)[2:-2], self.at(token))
            else:
                kind = str(part.children[0])
                declared[kind] += [self.name(c) for c in part.children[1:]]
        for kind, names in declared.items():
            for n in names:
                self._declarable(n, kind)
        declarations = Declarations(
            actions=self._unique(declared["%aa"], "%aa declares"),
            world_states=self._unique(declared["%ws"], "%ws declares"),
            reports=self._unique(declared["%r"], "%r declares"),
        )
        sensors, tasks, models, functions = [], [], [], None
        for child in tree.children[1:]:
            if isinstance(child, Token):
                continue  # the %% that opens the body
            if child.data == "sensor":
                sensors.append(self.sensor(child))
            elif child.data == "task":
                tasks.append(self.task(child))
            elif child.data == "mmodel":
                models.append(self.mmodel(child))
            elif child.data == "functions":
                token = child.children[0]
                functions = CodeSection(str(token)[2:], self.at(token))
        if not (sensors or tasks or models):
            self.problem(Location(self.path, 1, 1),
                         "the file describes nothing; expected a sensor, task or mmodel after '%%'")
        if self.problems:
            raise DescriptionError(self.problems)
        return DescriptionFile(self.path, declarations, tuple(sensors), tuple(tasks), tuple(models),
                               preamble, functions)

    def _declarable(self, n: Name, directive: str) -> None:
        """A problem at ``n`` if it would shadow a name the expression language binds itself."""
        if n.text in RESERVED:
            self.problem(n.where, f"{directive} declares '{n.text}', a function or constant of the expression "
                                  "language; choose another name")
        elif keyword.iskeyword(n.text):
            self.problem(n.where, f"{directive} declares '{n.text}', a Python keyword; choose another name")
        elif n.text.startswith("_"):
            self.problem(n.where, f"{directive} declares '{n.text}'; names starting with '_' are not allowed")

    def _unique(self, names: list[Name], what: str, verb: str = "twice") -> tuple[Name, ...]:
        """The names without repeats; each repeat is a problem at its place."""
        seen: dict[str, Name] = {}
        for n in names:
            if n.text in seen:
                self.problem(n.where, f"{what} '{n.text}' {verb} (first at {seen[n.text].where})")
            seen.setdefault(n.text, n)
        return tuple(seen.values())

    # -- items -----------------------------------------------------------------------
    def sensor(self, tree: Tree) -> Sensor:
        name, tokens, cost = tree.children
        where = self.at(name)
        count = 0
        text = str(tokens)
        digits = text.lstrip("+")
        if not digits.isdigit() or len(digits) > 7 or not 1 <= int(digits) <= MAX_TOKENS:
            self.problem(self.at(tokens), f"sensor '{str(name)[1:-1][:MAX_NAME_CHARS]}': the number of tokens must "
                                          f"be a positive integer, got {clip(text, MESSAGE_VALUE_CHARS)}"
                                          + (f" (at most {MAX_TOKENS})" if digits.isdigit() and int(digits[:8]) else ""))
        else:
            count = int(digits)
        return Sensor(self.label(name), count, self.quoted(cost), where)

    def _fields(self, tree: Tree, kind: str, label: str, required: tuple[str, ...]) -> dict[str, Tree]:
        fields: dict[str, Tree] = {}
        for child in tree.children[1:]:
            if child.data == "extends":
                continue
            if child.data in fields:
                name = tree.children[0]
                self.problem(self.at(child, name), f"{kind} '{label}': a second '{child.data}' block "
                                                   f"(the first is at {self.at(fields[child.data], name)})")
                continue
            fields[child.data] = child
        for needed in required:
            if needed not in fields:
                spelled = 'delta = "..."' if needed == "delta" else f"{needed} {{ ... }}"
                self.problem(self.at(tree.children[0]), f"{kind} '{label}' has no '{spelled}'")
        return fields

    def task(self, tree: Tree) -> Task:
        label = self.label(tree.children[0])
        extends = next((child.children[0] for child in tree.children[1:] if child.data == "extends"), None)
        required: tuple[str, ...] = ("modules", "actuator_actions", "world_states", "delta", "utilities")
        if any(child.data == "network" for child in tree.children[1:]):  # the network supplies the world states
            required = tuple(r for r in required if r != "world_states")
        if extends is not None:  # the task it extends supplies what it does not write
            required = ()
        fields = self._fields(tree, "task", label, required)
        empty: Tree[Any] = Tree("none", [])
        every = self.entries(fields.get("utilities", empty), "U( {} , {} )")
        utilities: dict[tuple[str, ...], Expression] = {k: e for k, e in every.items() if len(k) == 2}
        joint: dict[tuple[str, ...], Expression] = {k: e for k, e in every.items() if len(k) > 2}
        priors: dict[str, Expression] = {}
        conditional: dict[tuple[str, ...], Expression] = {}
        for key, value in self.entries(fields.get("priors", empty), "P( {} )").items():
            if len(key) == 1:
                priors[key[0]] = value
            else:
                conditional[key] = value
        delta = fields.get("delta")
        return Task(
            name=label,
            modules=self.names(fields.get("modules", empty), "module"),
            actuator_actions=self.names(fields.get("actuator_actions", empty), "actuator action"),
            world_states=self.names(fields.get("world_states", empty), "world state"),
            delta=self.quoted(delta.children[0]) if delta is not None else Expression("0", self.at(tree.children[0])),
            utilities=utilities,
            priors=priors,
            where=self.at(tree.children[0]),
            cost_rule=self.cost_rule(fields.get("cost_rule"), label),
            semantics=self.semantics(fields.get("semantics"), label),
            variables=self.variables(fields.get("variables"), label),
            conditional_priors=conditional,
            joint_utilities=joint,
            network=self.network(fields.get("network")),
            extends=None if extends is None else Name(self.label(extends), self.at(extends)),
            blocks=frozenset(fields),
        )

    def network(self, field: Any) -> Expression | None:
        """A task's ``network "FILE"``: kept as written, read by the loader."""
        if field is None:
            return None
        token = field.children[0]
        written = self.quoted(token)
        if not written.source.strip():
            self.problem(written.where, 'network "": name a network file, e.g. network "asia.bif" or '
                                        'network "bnlearn:asia"')
        return written

    def variables(self, field: Any, task: str) -> tuple[VariableDeclaration, ...]:
        """A task's ``variables { door { door_open door_closed } ... }`` block."""
        if field is None:
            return ()
        out = []
        for child in field.children:
            name, *states = child.children
            declared = VariableDeclaration(self.name(name), self._unique([self.state(z) for z in states],
                                                                        f"task '{task}': variable state"))
            if not declared.states:
                self.problem(declared.name.where, f"task '{task}': variable '{declared.name.text}' has no states")
            out.append(declared)
        return self._unique_variables(out, task)

    def _unique_variables(self, declared: list[VariableDeclaration], task: str) -> tuple[VariableDeclaration, ...]:
        seen: dict[str, VariableDeclaration] = {}
        for v in declared:
            if v.name.text in seen:
                self.problem(v.name.where, f"task '{task}': variable '{v.name.text}' is declared twice "
                                           f"(first at {seen[v.name.text].name.where})")
            seen.setdefault(v.name.text, v)
        return tuple(seen.values())

    def cost_rule(self, field: Any, task: str) -> CostRule:
        """A task's ``cost_rule = "sum"`` (eq. 4.4, the default) or ``"max"`` (sec. 4.4.5)."""
        if field is None:
            return CostRule.SUM
        token = field.children[0]
        text = str(token)[1:-1].strip()
        rules = [r.value for r in CostRule]
        if text not in rules:
            close = nearest(text, rules, cutoff=0.5)
            self.problem(self.at(token), f"task '{task}': cost_rule {shown(text)} is not a rule; expected "
                                         f"{' or '.join(repr(r) for r in rules)}"
                                         + (f" (did you mean {close!r}?)" if close else ""))
            return CostRule.SUM
        return CostRule(text)

    def semantics(self, field: Any, task: str) -> str:
        """A task's ``semantics = "joint"`` (the exact influence diagram, the default) or ``"paper"`` (fig. 4.4)."""
        if field is None:
            return SEMANTICS[0]
        token = field.children[0]
        text = str(token)[1:-1].strip()
        if text not in SEMANTICS:
            close = nearest(text, SEMANTICS, cutoff=0.5)
            self.problem(self.at(token), f"task '{task}': semantics {shown(text)} is not a semantics; expected "
                                         f"{' or '.join(repr(r) for r in SEMANTICS)}"
                                         + (f" (did you mean {close!r}?)" if close else ""))
            return SEMANTICS[0]
        return text

    def mmodel(self, tree: Tree) -> ModuleModel:
        label = self.label(tree.children[0])
        observes = next((child for child in tree.children[1:] if child.data == "observes"), None)
        required: tuple[str, ...] = () if observes is not None else ("reports", "world_states", "probs")
        fields = self._fields(tree, "mmodel", label, required)
        if observes is not None:
            for written in ("reports", "world_states", "probs"):
                if written in fields:
                    self.problem(self.at(fields[written], tree.children[0]),
                                 f"mmodel '{label}' observes a variable, which gives its reports, world states and "
                                 f"table; remove its '{written}' block")
        empty: Tree[Any] = Tree("none", [])
        probs = self.entries(fields.get("probs", empty), "P( {} | {} )")
        return ModuleModel(
            name=label,
            reports=self.names(fields.get("reports", empty), "report"),
            world_states=self.names(fields.get("world_states", empty), "world state"),
            probs=probs,
            where=self.at(tree.children[0]),
            asks=self.asks(fields.get("asks"), label, tree.children[0]),
            effects=self.effects(fields.get("effects"), label),
            observes=self.name(observes.children[0]) if observes is not None else None,
        )

    def effects(self, field: Any, model: str) -> tuple[tuple[Name, Expression], ...]:
        """A model's ``effects { uncertainty = "0.5 * uncertainty" }``: each state variable once."""
        if field is None:
            return ()
        out: dict[str, tuple[Name, Expression]] = {}
        for effect in field.children:
            name_tree, value = effect.children
            variable = self.name(name_tree)
            if variable.text in out:
                self.problem(variable.where, f"mmodel '{model}': the effect on '{variable.text}' is given twice "
                                             f"(first at {out[variable.text][0].where})")
                continue
            out[variable.text] = (variable, self.quoted(value, (variable,)))
        return tuple(out.values())

    def asks(self, field: Any, model: str, head: Any) -> tuple[tuple[Name, float], ...]:
        """A model's ``asks { sonars = 1 + vehicle = 100 }``: each sensor once, for a positive number of seconds."""
        if field is None:
            return ()
        if not field.children:
            self.problem(self.at(head), f"mmodel '{model}': 'asks {{ }}' names no sensor; write e.g. "
                                        "asks { sonars = 1 }")
            return ()
        out: dict[str, tuple[Name, float]] = {}
        for ask in field.children:
            name_tree, number = ask.children
            sensor = self.name(name_tree)
            text = str(number)
            seconds = float(text)
            if not (math.isfinite(seconds) and 0 < seconds <= MAX_SECONDS):
                self.problem(self.at(number), f"mmodel '{model}': {sensor.text} asked for {clip(text, 20)} seconds; "
                                              f"give a number of seconds above 0 and at most {MAX_SECONDS:g}")
                continue
            if sensor.text in out:
                self.problem(sensor.where, f"mmodel '{model}': sensor '{sensor.text}' is asked for twice "
                                           f"(first at {out[sensor.text][0].where})")
                continue
            out[sensor.text] = (sensor, seconds)
        return tuple(out.values())
