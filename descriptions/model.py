"""The typed model of the description language (sec. 6.1-6.3).

Sensor S = {phi, N, C(t)}; task T = {lambda, Pi, A, Z, Delta, U} (plus our optional
variables, priors and cost rule); module model M = {psi, X, Z, P}; request R = {Omega, t, M}.  Every
object keeps the place in its file where it was written, so that any later error
can point there.
"""

from __future__ import annotations

from collections.abc import Collection, Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import TYPE_CHECKING, Any

from sensorplan.influence.choices import SEMANTICS, CostRule

if TYPE_CHECKING:
    from sensorplan.influence.chance import ChanceVariable


@dataclass(frozen=True, order=True)
class Location:
    """A place in a description file: ``FILE:LINE:COL`` (1-based)."""

    file: str
    line: int
    column: int

    def __str__(self) -> str:
        return f"{self.file}:{self.line}:{self.column}"


@dataclass(frozen=True)
class Name:
    """An identifier (or a quoted state) as written, with its place.

    A state written qualified, ``VAR = STATE``, has ``text`` ``VAR=STATE`` and
    ``variable`` ``VAR``, until the loader resolves it to the state as the task
    knows it (:mod:`sensorplan.descriptions.qualified`).
    """

    text: str
    where: Location
    variable: str | None = field(default=None, compare=False)

    def __str__(self) -> str:
        return self.text


@dataclass(frozen=True)
class Expression:
    """A quoted expression (cost, delta, utility, probability) and where it stands.

    ``evaluate`` is filled in by :mod:`sensorplan.descriptions.expressions` once
    the expression has been checked; the source is kept for messages.
    """

    source: str
    where: Location
    evaluate: Any = field(default=None, compare=False, repr=False)
    evaluate_in: Any = field(default=None, compare=False, repr=False)
    #: The checked expression's syntax tree and the names it is evaluated among.
    compiled: Any = field(default=None, compare=False, repr=False)
    names: frozenset[str] = field(default=frozenset(), compare=False)
    #: The names in the head of the entry this expression belongs to, as written:
    #: (a, z) of U( a , z ), (x, z) of P( x | z ), (z,) of P( z ).
    head: tuple["Name", ...] = field(default=(), compare=False, repr=False)

    @property
    def constant(self) -> bool:
        """True when the expression depends on no state variable or function."""
        return not self.names


@dataclass(frozen=True)
class Sensor:
    """S = {phi, N, C(t)}: a sensor, its number of tokens and its cost function (6.1)."""

    name: str
    tokens: int
    cost: Expression
    where: Location


@dataclass(frozen=True)
class VariableDeclaration:
    """``door { door_open door_closed }`` in a task's ``variables`` block."""

    name: Name
    states: tuple[Name, ...]

    def state_names(self) -> tuple[str, ...]:
        return tuple(z.text for z in self.states)


@dataclass(frozen=True)
class Task:
    """T = {lambda, Pi, A, Z, Delta, U} (6.2), the optional variables, priors and cost rule.

    ``utilities[(a, z)]`` is U(a, z); ``priors[z]`` is P(z);
    ``conditional_priors[(z, p_1, ..., p_k)]`` is P(z | p_1, ..., p_k), whose
    conditioning states name z's parents in a Bayesian network of the world
    variables; ``variables`` are the declared variables (empty: the states are
    grouped by the models, :mod:`sensorplan.descriptions.variables`);
    ``cost_rule`` says how a request's sensor costs combine (eq. 4.4's sum, or
    sec. 4.4.5's dearest); ``semantics`` how its reports are valued: ``joint``,
    the exact influence diagram, unless it declares ``paper`` (fig. 4.4).
    """

    name: str
    modules: tuple[Name, ...]
    actuator_actions: tuple[Name, ...]
    world_states: tuple[Name, ...]
    delta: Expression
    utilities: Mapping[tuple[str, ...], Expression]
    priors: Mapping[str, Expression]
    where: Location
    cost_rule: CostRule = CostRule.SUM
    semantics: str = SEMANTICS[0]
    variables: tuple[VariableDeclaration, ...] = ()
    conditional_priors: Mapping[tuple[str, ...], Expression] = field(default_factory=dict)
    #: ``U( a , z_1 , ..., z_k ) = "..."``: a utility over several variables at once, not additive;
    #: ``joint_utilities[(a, z_1, ..., z_k)]``, one state of each variable.
    joint_utilities: Mapping[tuple[str, ...], Expression] = field(default_factory=dict)
    #: ``network "FILE"``: the network file that supplies world variables and their tables, as written.
    network: Expression | None = None
    #: The network file's variables, read by the loader: each with its states as the task knows them, its
    #: parents and its table P(z | parents).
    tables: Mapping[str, "ChanceVariable"] = field(default_factory=dict)
    #: ``task "b" extends "a"``: the task whose blocks it takes where it writes none of its own
    #: (:mod:`sensorplan.descriptions.inheritance`, at load), as written.
    extends: Name | None = None
    #: The blocks the task writes itself (``modules``, ``utilities``, ...), as the grammar names them.
    blocks: frozenset[str] = frozenset()
    #: The module names as a set, made at construction.
    modules_set: frozenset[str] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "modules_set", frozenset(m.text for m in self.modules))

    def action_names(self) -> tuple[str, ...]:
        return tuple(a.text for a in self.actuator_actions)

    def state_names(self) -> tuple[str, ...]:
        return tuple(z.text for z in self.world_states)

    def module_names(self) -> tuple[str, ...]:
        return tuple(m.text for m in self.modules)

    def module_set(self) -> frozenset[str]:
        """The module names as a set."""
        return self.modules_set


@dataclass(frozen=True)
class ModuleModel:
    """M = {psi, X, Z, P} (6.3): ``probs[(x, z)]`` is P(x | z).

    A model that testifies about several variables has entries
    ``probs[(x, z_1, ..., z_k)]`` = P(x | z_1, ..., z_k), one state of each.
    """

    name: str
    reports: tuple[Name, ...]
    world_states: tuple[Name, ...]
    probs: Mapping[tuple[str, ...], Expression]
    where: Location
    #: What the model's module asks for by default (``asks { sonars = 1 }``): each sensor with
    #: the seconds asked of it, in the order written.
    asks: tuple[tuple[Name, float], ...] = ()
    #: What the module's work does to the state variables (``effects { uncertainty = "0.5 * uncertainty" }``):
    #: each variable's value after the work, from the state variables before it, in the order written.
    effects: tuple[tuple[Name, Expression], ...] = ()
    #: ``observes { VAR }``: a perfect observation, whose reports are VAR's states, exactly; the loader
    #: writes its reports, world states and table.
    observes: Name | None = None

    def default_request(self) -> Request | None:
        """The request the model's module makes by default (R = {Omega, t, M}, 6.3), or None when the
        model does not say."""
        return Request(self.name, {sensor.text: seconds for sensor, seconds in self.asks}) if self.asks else None

    def report_names(self) -> tuple[str, ...]:
        return tuple(x.text for x in self.reports)

    def state_names(self) -> tuple[str, ...]:
        return tuple(z.text for z in self.world_states)

    def module(self, modules: Collection[str]) -> str | None:
        """The purposive module this model describes, among ``modules``.

        A model belongs to module ``m`` when it is named ``m`` or ``m_SUFFIX``
        (one model per sensor alternative, sec. 4.4.3: ``beta_est_linestriper``);
        the longest such module name wins.
        """
        names = modules if isinstance(modules, (set, frozenset)) else set(modules)
        parts = self.name.split("_")
        for k in range(len(parts), 0, -1):
            candidate = "_".join(parts[:k])
            if candidate in names:
                return candidate
        return None


def _seconds(t: object) -> str:
    """A time asked for as the label spells it, to every digit it has; a module's malformed time is shown.

    ``100`` for 100.0, ``100.00001`` for 100.00001: two times that differ never print as one.
    """
    if not isinstance(t, (int, float)):
        return repr(t)[:40]
    short = format(t, "g")
    return short if float(short) == t else repr(float(t))


@dataclass(frozen=True)
class Request:
    """R = {Omega, t, M} (6.3): the sensors with the seconds asked for each, and the model."""

    model: str
    times: Mapping[str, float]
    #: The command-line spelling, made at construction (see :meth:`label`).
    text: str = field(init=False, repr=False, compare=False)
    #: The request's hash, of its model and times, made at construction.
    identity: int = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "times", MappingProxyType(dict(self.times)))
        object.__setattr__(self, "text", f"{self.model}:" + "+".join(f"{s}={_seconds(t)}" for s, t in self.times.items()))
        object.__setattr__(self, "identity", hash((self.model, frozenset(self.times.items()))))

    @property
    def sensors(self) -> tuple[str, ...]:
        return tuple(self.times)

    def label(self) -> str:
        """``MODEL:SENSOR=SECONDS+SENSOR=SECONDS``, the command-line spelling: one label per request."""
        return self.text

    def __hash__(self) -> int:
        return self.identity


@dataclass(frozen=True)
class Declarations:
    """The %aa, %ws and %r declarations of a file's preamble, with their places."""

    actions: tuple[Name, ...] = ()
    world_states: tuple[Name, ...] = ()
    reports: tuple[Name, ...] = ()


@dataclass(frozen=True)
class CodeSection:
    """Python text from a preamble or a functions section, and where it starts."""

    text: str
    where: Location

    @property
    def empty(self) -> bool:
        return not self.text.strip()


@dataclass(frozen=True)
class DescriptionFile:
    """One parsed file: declarations, body items and code sections."""

    path: str
    declarations: Declarations
    sensors: tuple[Sensor, ...]
    tasks: tuple[Task, ...]
    models: tuple[ModuleModel, ...]
    preamble: CodeSection | None
    functions: CodeSection | None

    @property
    def code(self) -> tuple[CodeSection, ...]:
        """The non-empty code sections, which run only for trusted files."""
        return tuple(c for c in (self.preamble, self.functions) if c is not None and not c.empty)
