"""Validation of a set of description files against each other (sec. 6.2-6.4).

A single file is checked by the parser; here the set is: names used must be
declared (%aa, %ws, %r), names unique across files, utility and probability tables
complete, a task's modules backed by models whose world states are a subset of the
task's (6.3), world states grouped consistently into variables, and constant
probabilities, priors and costs in range.  Every problem is reported at its place.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Collection, Iterable, Iterator, Mapping, Sequence

from sensorplan.influence.limits import PROBABILITY_TOLERANCE

from .errors import Problem, listing
from .model import DescriptionFile, Expression, Location, ModuleModel, Name, Sensor, Task
from .suggestions import Suggestions
from .variables import Grouping, Variable, group_states

#: Tolerance for probabilities to count as summing to 1: the influence diagrams' own, so that what ``check``
#: accepts every command accepts.
SUM_TOLERANCE = PROBABILITY_TOLERANCE


def validate(files: Sequence[DescriptionFile]) -> list[Problem]:
    """Every problem the parsed files show together: names, tables, sums and variables."""
    problems: list[Problem] = []
    problems += _unique_names(files)
    actions = {n.text for f in files for n in f.declarations.actions}
    states = {n.text for f in files for n in f.declarations.world_states}
    reports = {n.text for f in files for n in f.declarations.reports}
    tasks = [t for f in files for t in f.tasks]
    models = [m for f in files for m in f.models]
    for f in files:
        for s in f.sensors:
            problems += _constant_cost(s.name, s.cost)
    # A network's states are declared by the network.
    states |= {z for t in tasks for v in t.tables.values() for z in v.states}
    for t in tasks:
        problems += _task(t, actions, states)
    sensors = {s.name for f in files for s in f.sensors}
    for m in models:
        problems += _model(m, reports, states if tasks else None)
        problems += _effects(m, {"an actuator action": actions, "a world state": states, "a report": reports})
        if sensors:
            problems += _asked_sensors(m, sensors)
    if models:
        for t in tasks:
            problems += _task_models(t, models)
    return problems


def _effects(m: ModuleModel, symbols: dict[str, set[str]]) -> list[Problem]:
    """A model's ``effects`` change state variables, from the state variables: not a declared name, and
    no belief (``prob``), since a module's work changes the world, not what the planner believes of it."""
    out = []
    for variable, expr in m.effects:
        taken = next((what for what, names in symbols.items() if variable.text in names), None)
        if taken is not None:
            out.append(Problem(variable.where, f"mmodel '{m.name}': effects: '{variable.text}' is {taken}, not a "
                                               "state variable"))
        if "prob" in expr.names:
            out.append(Problem(expr.where, f"mmodel '{m.name}': the effect on '{variable.text}' reads a belief "
                                           "(prob); an effect is computed from the state variables only"))
    return out


def _unique_names(files: Sequence[DescriptionFile]) -> list[Problem]:
    out = []
    for kind, items in (("sensor", [s for f in files for s in f.sensors]),
                        ("task", [t for f in files for t in f.tasks]),
                        ("mmodel", [m for f in files for m in f.models])):
        first: dict[str, Sensor | Task | ModuleModel] = {}
        for item in items:
            if item.name in first:
                out.append(Problem(item.where, f"{kind} '{item.name}' is described twice "
                                               f"(first at {first[item.name].where})"))
            first.setdefault(item.name, item)
    return out


def _undeclared(names: Iterable[Name], declared: Collection[str], what: str, directive: str) -> list[Problem]:
    """The names not declared; a state that is not an identifier (quoted, or ``VAR=STATE``) cannot be, and
    needs not be."""
    return [
        Problem(n.where, f"{what} '{n.text}' is not declared; add it to a '{directive}' line in a preamble")
        for n in names if n.text not in declared and n.text.isidentifier()
    ]


def _foreign(name: Name, allowed: Collection[str], entry: str, what: str, owner: str,
             suggest: Suggestions) -> list[Problem]:
    """A problem if the name in an entry's head is not one of its owner's (``allowed``, a set or dict;
    ``suggest`` indexes them)."""
    if name.text in allowed:
        return []
    return [Problem(name.where, f"{entry}: '{name.text}' is not {what} of {owner}{suggest.hint(name.text)} "
                                f"(expected one of: {listing(allowed)})")]


def _asked_sensors(m: ModuleModel, sensors: set[str]) -> list[Problem]:
    """A model's ``asks`` names described sensors only."""
    out = []
    suggest = Suggestions(sorted(sensors))
    for sensor, _ in m.asks:
        if sensor.text not in sensors:
            hint = suggest.hint(sensor.text)
            out.append(Problem(sensor.where, f"mmodel '{m.name}': asks for sensor '{sensor.text}', which no file "
                                             f"describes{hint} (sensors: {listing(sorted(sensors))})"))
    return out


def _constant_cost(name: str, cost: Expression) -> list[Problem]:
    if cost.names - {"stime"}:
        return []
    out = []
    for stime in (0.0, 1.0, 100.0):
        value = cost.evaluate({"stime": stime})
        if value < 0:
            out.append(Problem(cost.where, f"sensor '{name}': cost {cost.source!r} is {value:g} at stime={stime:g}; "
                                           "costs must be >= 0"))
            break
    return out


def _in_unit_interval(expr: Expression, what: str) -> list[Problem]:
    if not expr.constant:
        return []
    value = expr.evaluate({})
    # Round-off such as 1 - 0.7 - 0.3 = -5.6e-17 is no mistake: the compiler clips it, as at evaluation.
    if not -SUM_TOLERANCE <= value <= 1.0 + SUM_TOLERANCE:
        return [Problem(expr.where, f"{what} = {value:g} is not a probability; expected a value in [0, 1]")]
    return []


def _table(entries: Mapping[tuple[str, ...], Expression], spelling: str, rows: tuple[Mapping[str, None], str],
           columns: tuple[Mapping[str, None], str], cells: Sequence[tuple[str, str]], owner: str, kind: str,
           where: Location) -> tuple[list[Problem], bool]:
    """A table's entries checked against its own row and column names, and for gaps.

    ``spelling`` formats an entry from its two heads (``U( {} , {} )``); ``rows`` and
    ``columns`` are the owner's names with what they are (``a report``); ``cells``
    are all the entries the table needs, in the order to name missing ones.
    Returns the problems and whether the table is complete.
    """
    out: list[Problem] = []
    (own_rows, row_kind), (own_columns, column_kind) = rows, columns
    row_names, column_names = Suggestions(own_rows), Suggestions(own_columns)
    for key, expr in entries.items():
        entry = spelling.format(*key)
        out += _foreign(expr.head[0], own_rows, entry, row_kind, owner, row_names)
        out += _foreign(expr.head[1], own_columns, entry, column_kind, owner, column_names)
    missing = [spelling.format(r, c) for r, c in cells if (r, c) not in entries]
    if missing:
        out.append(Problem(where, f"{owner}: the {kind} table is incomplete; missing {listing(missing, 40)}"))
    return out, not missing


def _task(t: Task, actions: set[str], states: set[str]) -> list[Problem]:
    out = _undeclared(t.actuator_actions, actions, "actuator action", "%aa")
    out += _undeclared(t.world_states, states, "world state", "%ws")
    own_actions = dict.fromkeys(t.action_names())
    own_states = dict.fromkeys(t.state_names())
    out += _table(t.utilities, "U( {} , {} )", (own_actions, "an actuator action"), (own_states, "a world state"),
                  [(a, z) for a in own_actions for z in _utility_states(t)], f"task '{t.name}'", "utility",
                  t.where)[0]
    state_names = Suggestions(own_states)
    for z, expr in t.priors.items():
        out += _foreign(expr.head[0], own_states, f"P( {z} )", "a world state", f"task '{t.name}'", state_names)
        out += _in_unit_interval(expr, f"P( {z} )")
    for key, expr in t.conditional_priors.items():
        out += _in_unit_interval(expr, f"P( {key[0]} | {' , '.join(key[1:])} )")
    if t.delta.constant and t.delta.evaluate({}) <= 0:
        out.append(Problem(t.delta.where, f"task '{t.name}': delta = {t.delta.evaluate({}):g}; "
                                          "Delta must be > 0 (eq. 4.3)"))
    return out


def _utility_states(t: Task) -> list[str]:
    """The states whose utilities a task must give: all, or with declared variables, those of every
    variable it gives any utility for (a variable without utilities is no part of the task's aim)."""
    if not t.variables:
        return list(t.state_names())
    given = {z for _, z in t.utilities}
    own = set(t.state_names())
    return [z.text for v in t.variables if given & set(v.state_names()) for z in v.states if z.text in own]


def _model(m: ModuleModel, reports: set[str], states: set[str] | None) -> list[Problem]:
    # An observation's reports are its variable's states, declared by the variable.
    out = _undeclared(m.reports, reports, "report", "%r") if m.observes is None else []
    if states is not None:
        out += _undeclared(m.world_states, states, "world state", "%ws")
    own_reports = dict.fromkeys(m.report_names())
    own_states = dict.fromkeys(m.state_names())
    for key, expr in m.probs.items():
        out += _in_unit_interval(expr, f"P( {key[0]} | {' , '.join(key[1:])} )")
    if any(len(key) > 2 for key in m.probs):
        # Conditioned on several variables' states: checked against the task's variables.
        report_names, state_names = Suggestions(own_reports), Suggestions(own_states)
        for key, expr in m.probs.items():
            entry = f"P( {key[0]} | {' , '.join(key[1:])} )"
            out += _foreign(expr.head[0], own_reports, entry, "a report", f"mmodel '{m.name}'", report_names)
            for name in expr.head[1:]:
                out += _foreign(name, own_states, entry, "a world state", f"mmodel '{m.name}'", state_names)
        return out
    problems, complete = _table(m.probs, "P( {} | {} )", (own_reports, "a report"), (own_states, "a world state"),
                                [(x, z) for z in own_states for x in own_reports], f"mmodel '{m.name}'",
                                "probability", m.where)
    out += problems
    if not complete:
        return out
    for z in own_states:
        out += _constant_sum([m.probs[(x, z)] for x in own_reports],
                             f"mmodel '{m.name}': P( . | {z} ) sums to {{total:g}} over the reports "
                             f"{listing(own_reports)}; expected 1")
    return out


def _constant_sum(exprs: Sequence[Expression], message: str) -> list[Problem]:
    """A problem at the first expression if constant probabilities do not sum to 1."""
    if not all(e.constant for e in exprs):
        return []
    total = sum(e.evaluate({}) for e in exprs)
    if abs(total - 1.0) <= SUM_TOLERANCE:
        return []
    return [Problem(exprs[0].where, message.format(total=total))]


def _task_models(t: Task, models: Sequence[ModuleModel]) -> list[Problem]:
    out = []
    modules = t.module_set()
    mine = [m for m in models if m.module(modules) is not None]
    served = {m.module(modules) for m in mine}
    for module in t.modules:
        if module.text not in served:
            out.append(Problem(module.where, f"task '{t.name}': module '{module.text}' has no model; expected an "
                                             f"mmodel named '{module.text}' or '{module.text}_<sensors>'"))
    own = frozenset(t.state_names())
    outside = [
        Problem(z.where, f"mmodel '{m.name}' speaks of world state '{z.text}', which task '{t.name}' does not "
                         "have; a module's world states must be a subset of its task's (sec. 6.3)")
        for m in mine for z in m.world_states if z.text not in own
    ]
    if outside:
        return out + outside
    grouping = group_states(t, mine)
    if grouping.problems:
        return out + grouping.problems
    for m in mine:
        out += _testimony(m, grouping.testifies.get(m.name, ()))
    return out + _priors_complete(t, grouping) + joint_problems(t, grouping)[1]


def joint_groups(t: Task, grouping: Grouping) -> list[tuple[Variable, ...]]:
    """The variables of each joint utility of ``t``, in the order its entries name them, first written first."""
    return joint_problems(t, grouping)[0]


def joint_problems(t: Task, grouping: Grouping) -> tuple[list[tuple[Variable, ...]], list[Problem]]:
    """The joint utilities' variable groups, and what is wrong with their entries.

    An entry ``U( a , z_1 , ..., z_k )`` names one state of each of k distinct variables; the entries over
    the same variables make one table U(a, z_1, ..., z_k), which must give every action and every
    combination of their states.
    """
    out: list[Problem] = []
    groups: dict[frozenset[str], tuple[Variable, ...]] = {}
    given: dict[tuple[Variable, ...], set[tuple[str, ...]]] = {}
    actions = set(t.action_names())
    for key, expr in t.joint_utilities.items():
        entry = f"U( {' , '.join(key)} )"
        if key[0] not in actions:
            out.append(Problem(expr.head[0].where, f"{entry}: '{key[0]}' is not an actuator action of task "
                                                   f"'{t.name}' (expected one of: {listing(t.action_names())})"))
            continue
        variables = []
        for name in expr.head[1:]:
            if name.text not in grouping.by_state:
                out.append(Problem(name.where, f"{entry}: '{name.text}' is not a world state of task '{t.name}'"
                                               + Suggestions(grouping.by_state).hint(name.text)))
                break
            variables.append(grouping.by_state[name.text])
        else:
            if len({v.name for v in variables}) != len(variables):
                out.append(Problem(expr.head[1].where, f"{entry}: two states of one variable; a joint utility "
                                                       "names one state of each of its variables"))
                continue
            group = groups.setdefault(frozenset(v.name for v in variables), tuple(variables))
            if [v.name for v in group] != [v.name for v in variables]:
                out.append(Problem(expr.head[1].where, f"{entry}: name the variables in the order the first entry "
                                                       f"over them does ({listing(v.name for v in group)})"))
                continue
            given.setdefault(group, set()).add(key)
    for group, keys in given.items():
        needed = [(a, *c) for a in t.action_names() for c in _combinations(group)]
        missing = [k for k in needed if k not in keys]
        if missing:
            first = next(e for k, e in t.joint_utilities.items() if k in keys)
            out.append(Problem(first.head[0].where, (
                f"task '{t.name}': the joint utility over {listing(v.name for v in group)} is incomplete; it needs "
                f"{len(needed)} entries and has {len(keys)}; missing "
                + _first_missing(f"U( {' , '.join(k)} )" for k in missing))))
    return list(given), out


def _combinations(variables: Sequence[Variable]) -> Iterator[tuple[str, ...]]:
    """Every combination of the variables' states, the last fastest, made as they are asked for."""
    return itertools.product(*(v.states for v in variables))


def _first_missing(entries: Iterator[str], limit: int = 40, chars: int = 600) -> str:
    """The first missing entries for a message (at most ``limit``, about ``chars`` long), and "..." if more.

    Lazy: a table over many parents may have more combinations than can be listed,
    and it is complete only when the file gives them all, so this stops early.
    """
    out: list[str] = []
    for entry in entries:
        if len(out) == limit or sum(map(len, out)) + len(entry) > chars and out:
            return ", ".join(out) + ", ..."
        out.append(entry)
    return ", ".join(out)


def _testimony(m: ModuleModel, variables: Sequence[Variable]) -> list[Problem]:
    """A model's table over the product of the states of the variables it testifies about."""
    if len(variables) <= 1:
        long = [e for k, e in m.probs.items() if len(k) > 2]
        if not long:
            return []
        return [Problem(long[0].head[2].where, f"mmodel '{m.name}' reports on one variable"
                        f"{f' ({variables[0].name})' if variables else ''}; its entries are P( x | z )")]
    width = 1 + len(variables)
    spelled = " , ".join(f"<{v.name}>" for v in variables)
    out = []
    for key, expr in m.probs.items():
        if len(key) != width or any(z not in v.states for z, v in zip(key[1:], variables)):
            return [Problem(expr.head[0].where, f"mmodel '{m.name}' reports on {listing(v.name for v in variables)}; "
                                                f"write each entry P( {key[0]} | {spelled} ), one state of each "
                                                "variable in that order")]
    needed = math.prod(len(v.states) for v in variables) * len(m.report_names())
    if needed > len(m.probs):
        missing = _first_missing((f"P( {x} | {' , '.join(c)} )" for c in _combinations(variables)
                                  for x in m.report_names() if (x, *c) not in m.probs))
        return [Problem(m.where, f"mmodel '{m.name}': the probability table is incomplete; it needs {needed} "
                                 f"entries and has {len(m.probs)}; missing {missing}")]
    for c in _combinations(variables):
        out += _constant_sum([m.probs[(x, *c)] for x in m.report_names()],
                             f"mmodel '{m.name}': P( . | {' , '.join(c)} ) sums to {{total:g}} over the reports "
                             f"{listing(m.report_names())}; expected 1")
    return out


def _priors_complete(t: Task, grouping: Grouping) -> list[Problem]:
    out = []
    for variable in grouping.variables:
        if variable.name in t.tables:  # the network file's own table, checked as it was read
            continue
        parents = grouping.parents.get(variable.name, ())
        if parents:
            out += _conditional_complete(t, variable, [grouping.variable(p) for p in parents])
            continue
        given = [z for z in variable.states if z in t.priors]
        if not given:
            continue
        if len(given) != len(variable.states):
            missing = [z for z in variable.states if z not in t.priors]
            out.append(Problem(t.priors[given[0]].where, f"task '{t.name}': priors of variable '{variable.name}' "
                                                         f"are incomplete; missing P( {' ), P( '.join(missing[:12])} )"
                                                         + (f" and {len(missing) - 12} more" if len(missing) > 12 else "")))
            continue
        out += _constant_sum([t.priors[z] for z in variable.states],
                             f"task '{t.name}': priors of variable '{variable.name}' sum to {{total:g}}; expected 1")
    return out


def _conditional_complete(t: Task, variable: Variable, parents: Sequence[Variable]) -> list[Problem]:
    """One entry per state and combination of parent states; each column sums to 1."""
    given = [e for k, e in t.conditional_priors.items() if k[0] in variable.states]
    needed = math.prod(len(p.states) for p in parents) * len(variable.states)
    if needed > len(given):
        missing = _first_missing((f"P( {z} | {' , '.join(c)} )" for c in _combinations(parents)
                                  for z in variable.states if (z, *c) not in t.conditional_priors))
        return [Problem(given[0].where, f"task '{t.name}': the conditional priors of variable '{variable.name}' "
                                        f"given {listing(p.name for p in parents)} are incomplete; they need "
                                        f"{needed} entries and have {len(given)}; missing {missing}")]
    out: list[Problem] = []
    for c in _combinations(parents):
        out += _constant_sum([t.conditional_priors[(z, *c)] for z in variable.states],
                             f"task '{t.name}': P( {variable.name} | {' , '.join(c)} ) sums to {{total:g}}; "
                             "expected 1")
    return out
