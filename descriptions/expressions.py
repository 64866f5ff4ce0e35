"""The restricted evaluator for quoted expressions (costs, delta, utilities, probabilities).

An expression is Python expression syntax limited to: numbers, arithmetic
(``+ - * / // % **``), comparisons, ``and``/``or``/``not``, ``x if c else y``, names,
and calls of whitelisted functions.  Names are the state's variables (``stime``,
``uncertainty``, ...), the declared actions, world states and reports (which stand
for their own names, as in A.3's ``Pbetaest(door_closed)``), and constants
(``pi``, ``e``, ``inf``; ``True`` and ``False`` count as 1 and 0).  Callable are the maths functions in
:data:`FUNCTIONS`, ``prob(z)`` (the current belief in world state z, A.2's
``Get_Apriori``) and the functions a trusted file defines.

There is no attribute access, subscripting, string, lambda, comprehension, import
or builtin beyond the list, so an expression cannot reach the rest of Python.
Every value is a float: numbers are read as floats, comparisons and ``not`` give
1.0 or 0.0, and every function returns a float, so ``9**9**9`` overflows at once
instead of running for ever.  An expression is at most
:data:`~sensorplan.descriptions.limits.MAX_EXPRESSION_CHARS` characters and
:data:`~sensorplan.descriptions.limits.MAX_EXPRESSION_DEPTH` levels deep.  Each
is parsed and compiled once.

>>> from sensorplan.descriptions.model import Expression, Location
>>> e = compile_expression(Expression("0.02 if uncertainty <= 0.2 else 0.95", Location("m.desc", 3, 9)))
>>> sorted(e.names), e.evaluate({"uncertainty": 0.1})
(['uncertainty'], 0.02)
"""

from __future__ import annotations

import ast
import copy
import functools
import math
import warnings
from collections.abc import Callable, Mapping, Sequence
from types import CodeType
from typing import Any
from dataclasses import replace

import numpy as np

from .errors import DescriptionError, clip, listing, shown
from .limits import MAX_EXPRESSION_CHARS, MAX_EXPRESSION_DEPTH
from .model import Expression, Location
from .suggestions import nearest


def _clip(x: float, low: float, high: float) -> float:
    """x limited to [low, high]."""
    return float(min(max(x, low), high))


def _piecewise(x: float, *points: float) -> float:
    """Piecewise-linear interpolation through (x0, y0), (x1, y1), ..., flat beyond the ends.

    The paper's module models are piecewise linear in the state (ch. 7).
    """
    if len(points) < 2 or len(points) % 2:
        raise ValueError("piecewise(x, x0, y0, x1, y1, ...) needs pairs of points")
    xs, ys = points[0::2], points[1::2]
    if any(b <= a for a, b in zip(xs, xs[1:])):
        raise ValueError("piecewise(): the x points must increase")
    return float(np.interp(x, xs, ys))


def _step(x: float, threshold: float) -> float:
    """1.0 when x >= threshold, else 0.0."""
    return 1.0 if x >= threshold else 0.0


def _round(x: float, digits: float = 0.0) -> float:
    """x rounded to ``digits`` decimals (a whole number of them), as a float."""
    if digits != int(digits) or abs(digits) > 400:
        raise ValueError("round(x, digits): digits must be a whole number between -400 and 400")
    return float(round(x, int(digits)))


def _floor(x: float) -> float:
    """The largest whole number <= x, as a float (inf stays inf)."""
    return float(np.floor(x))


def _ceil(x: float) -> float:
    """The smallest whole number >= x, as a float (inf stays inf)."""
    return float(np.ceil(x))


def _floats(f: Callable[..., object]) -> Callable[..., float]:
    """``f`` with its result as a float: no int (which can grow without bound) enters an expression."""

    def wrapped(*args: object) -> float:
        result = f(*args)
        if not isinstance(result, (int, float, np.floating, np.integer)):
            raise TypeError(f"{wrapped.__name__}() returned {shown(result)}; expected a finite number")
        return float(result)

    wrapped.__name__ = getattr(f, "__name__", "function")
    wrapped.__doc__ = f.__doc__
    return wrapped


#: The maths an expression may call, besides prob() and a trusted file's functions.
#: Each returns a float.
FUNCTIONS: dict[str, Callable[..., float]] = {
    "abs": _floats(abs), "min": _floats(min), "max": _floats(max), "round": _round,
    "sqrt": math.sqrt, "exp": math.exp, "log": math.log, "log10": math.log10,
    "sin": math.sin, "cos": math.cos, "tan": math.tan, "asin": math.asin, "acos": math.acos,
    "atan": math.atan, "atan2": math.atan2, "hypot": math.hypot, "floor": _floor, "ceil": _ceil,
    "radians": math.radians, "degrees": math.degrees, "erf": math.erf,
    "clip": _clip, "piecewise": _piecewise, "step": _step,
}
CONSTANTS: dict[str, float] = {"pi": math.pi, "e": math.e, "inf": math.inf}
#: Names the evaluator binds itself; a state variable of one of these names is refused.
RESERVED = frozenset(FUNCTIONS) | frozenset(CONSTANTS) | {"prob"}
_CALLABLES = frozenset(FUNCTIONS) | {"prob"}

_ALLOWED_COMPARISONS = (ast.Eq, ast.NotEq, ast.Lt, ast.LtE, ast.Gt, ast.GtE)
_BINARY = (ast.Add, ast.Sub, ast.Mult, ast.Div, ast.FloorDiv, ast.Mod, ast.Pow)
_UNARY = (ast.UAdd, ast.USub, ast.Not)
_OPERATORS = _BINARY + _UNARY + (ast.And, ast.Or) + _ALLOWED_COMPARISONS
_NODES = (ast.Expression, ast.BinOp, ast.UnaryOp, ast.BoolOp, ast.Compare, ast.IfExp, ast.Call,
          ast.Name, ast.Constant, ast.Load) + _OPERATORS


def _place(where: Location, node: ast.AST | None) -> Location:
    offset = getattr(node, "col_offset", 0) if node is not None else 0
    return Location(where.file, where.line, where.column + offset)


def _refuse(node: ast.AST, expr: Expression, callables: frozenset[str] | set[str]) -> None:
    """Raise if ``node`` is something the language does not allow."""
    op = getattr(node, "op", None)
    if op is not None and not isinstance(op, _OPERATORS):
        raise DescriptionError.at(_place(expr.where, node), f"the operator {type(op).__name__} is not allowed "
                                                            f"in an expression: {shown(expr.source)}")
    if not isinstance(node, _NODES):
        what = {ast.Attribute: "attribute access ('.')", ast.Subscript: "indexing ('[ ]')",
                ast.Lambda: "lambda", ast.NamedExpr: "assignment (':=')"}.get(type(node), type(node).__name__)
        raise DescriptionError.at(_place(expr.where, node),
                                  f"{what} is not allowed in an expression: {shown(expr.source)}")
    if isinstance(node, ast.Constant):
        raise DescriptionError.at(_place(expr.where, node), "only numbers are allowed as constants in "
                                                            f"an expression, got {shown(node.value)}")
    if isinstance(node, ast.Compare):
        raise DescriptionError.at(_place(expr.where, node), "'is' and 'in' are not allowed in an expression")
    if isinstance(node, ast.Call):
        if not isinstance(node.func, ast.Name):
            raise DescriptionError.at(_place(expr.where, node), "only named functions can be called")
        if node.keywords or any(isinstance(a, ast.Starred) for a in node.args):
            raise DescriptionError.at(_place(expr.where, node), f"call {node.func.id}() with plain arguments only")
        raise DescriptionError.at(_place(expr.where, node.func),
                                  f"unknown function {shown(node.func.id)}{_suggest(node.func.id, callables)}"
                                  f"; expected one of: {listing(sorted(callables), 40)}")
    assert isinstance(node, ast.Name)
    raise DescriptionError.at(_place(expr.where, node), f"names starting with '_' are not allowed: {shown(node.id)}")




def _as_float(node: ast.expr, true: float, false: float) -> ast.IfExp:
    """``true if node else false``, placed where ``node`` is."""
    place: dict[str, Any] = {"lineno": node.lineno, "col_offset": node.col_offset,
             "end_lineno": node.end_lineno, "end_col_offset": node.end_col_offset}
    return ast.IfExp(node, ast.Constant(true, **place), ast.Constant(false, **place), **place)


def _prepare(tree: ast.Expression, expr: Expression, callables: frozenset[str] | set[str],
             symbols: frozenset[str] = frozenset()) -> tuple[set[str], set[str]]:
    """Check ``tree`` and make every value it computes a float, in one pass without recursion.

    Refuses what the language does not allow and nesting deeper than
    :data:`~sensorplan.descriptions.limits.MAX_EXPRESSION_DEPTH`.  Numbers and
    ``True``/``False`` become float constants; a comparison or ``not`` becomes
    ``1.0 if ... else 0.0``.  With every function returning a float too, no Python
    int (unbounded, so ``2**2**2**2**2**2`` would never end) can arise.  Returns
    (free names, functions called).
    """
    names: set[str] = set()
    called: set[str] = set()
    # Any node, its depth, and whether it is a call's argument: dispatched on its type below.
    stack: list[tuple[Any, int, bool]] = [(tree.body, 2, False)]
    tree.body = _floated(tree.body)
    while stack:
        node, depth, argument = stack.pop()
        if depth > MAX_EXPRESSION_DEPTH:
            raise DescriptionError.at(_place(expr.where, node), "the expression is nested more than "
                                                                f"{MAX_EXPRESSION_DEPTH} levels deep")
        kind = type(node)
        if kind is ast.Constant:
            value = node.value
            if type(value) not in (int, float, bool):
                _refuse(node, expr, callables)
            try:
                node.value = float(value)
            except OverflowError:
                raise DescriptionError.at(_place(expr.where, node), f"the number ({_digits(value)}) is too large "
                                                                    "for a float (at most about 1.8e308)") from None
            if not math.isfinite(node.value):
                raise DescriptionError.at(_place(expr.where, node), f"the number {shown(ast.get_source_segment(expr.source.strip(), node) or str(value))} "
                                                                    "is not finite; write inf if infinity is meant")
            continue
        if kind is ast.Name:
            if node.id.startswith("_"):
                _refuse(node, expr, callables)
            if node.id in symbols and not argument:
                raise DescriptionError.at(_place(expr.where, node), (
                    f"{shown(node.id)} is a declared name, which stands for itself: it may only be given to a "
                    f"function, as in prob({node.id}), not computed or compared with"))
            names.add(node.id)
            continue
        if kind is ast.BinOp:
            if type(node.op) not in _BINARY:
                _refuse(node, expr, callables)
            node.left, node.right = _floated(node.left), _floated(node.right)
            stack += ((node.left, depth + 1, False), (node.right, depth + 1, False))
        elif kind is ast.UnaryOp:
            if type(node.op) not in _UNARY:
                _refuse(node, expr, callables)
            node.operand = _floated(node.operand)
            stack.append((node.operand, depth + 1, False))
        elif kind is ast.BoolOp:
            node.values = [_floated(v) for v in node.values]
            stack += ((v, depth + 1, False) for v in node.values)
        elif kind is ast.Compare:
            if not all(type(op) in _ALLOWED_COMPARISONS for op in node.ops):
                _refuse(node, expr, callables)
            node.left = _floated(node.left)
            node.comparators = [_floated(c) for c in node.comparators]
            stack.append((node.left, depth + 1, False))
            stack += ((c, depth + 1, False) for c in node.comparators)
        elif kind is ast.IfExp:
            node.body, node.orelse = _floated(node.body), _floated(node.orelse)  # the test only needs truth
            stack += ((node.test, depth + 1, False), (node.body, depth + 1, False), (node.orelse, depth + 1, False))
        elif kind is ast.Call:
            func = node.func
            if (type(func) is not ast.Name or node.keywords or func.id not in callables
                    or any(type(a) is ast.Starred for a in node.args)):
                _refuse(node, expr, callables)
            called.add(func.id)
            node.args = [_floated(a) for a in node.args]
            stack += ((a, depth + 1, True) for a in node.args)
        else:
            _refuse(node, expr, callables)
    return names - called, called


def _digits(value: object) -> str:
    """A literal too large for a float, shown short (Python will not print an int of over 4300 digits)."""
    if isinstance(value, int):
        return f"an integer of {int(value.bit_length() * math.log10(2)) + 1} digits"
    return str(value)[:40]


#: Within this magnitude a state variable leaves a bounded expression's every step finite (FINITE_BOUND).
READ_BOUND = 1e6
#: An expression whose every step is bounded by this, given its reads within READ_BOUND, cannot overflow.
FINITE_BOUND = 1e300
#: Bounds of the functions' values whatever their arguments (the rest are bounded by their arguments).
_BOUNDED_FUNCTIONS = {"sin": 1.0, "cos": 1.0, "erf": 1.0, "atan": 2.0, "atan2": 4.0, "asin": 2.0, "acos": 4.0,
                      "prob": 1.0, "step": 1.0, "log": 800.0, "log10": 400.0}
_BY_ARGUMENTS = {"abs", "min", "max", "round", "floor", "ceil", "clip", "piecewise"}


def _within(env: Mapping[str, object], reads: tuple[str, ...]) -> bool:
    """Whether every state variable in ``reads`` is a float within :data:`READ_BOUND` in ``env``."""
    for name in reads:
        value = env.get(name)
        if type(value) is not float or not -READ_BOUND <= value <= READ_BOUND:
            return False
    return True


def _magnitude(node: ast.AST, symbols: frozenset[str]) -> float:
    """A bound on the magnitude of every value ``node`` computes, with every state variable within
    :data:`READ_BOUND` (inf where none is known: a division by a variable, a power, a file's function)."""
    if isinstance(node, ast.Constant):
        return abs(float(node.value)) if isinstance(node.value, (int, float)) else math.inf
    if isinstance(node, ast.Name):
        return 0.0 if node.id in symbols else abs(CONSTANTS[node.id]) if node.id in CONSTANTS else READ_BOUND
    if isinstance(node, ast.BinOp):
        left, right, op = _magnitude(node.left, symbols), _magnitude(node.right, symbols), type(node.op)
        if op in (ast.Add, ast.Sub):
            return left + right
        if op is ast.Mult:
            return left * right
        if op in (ast.Div, ast.FloorDiv, ast.Mod) and isinstance(node.right, ast.Constant) \
                and isinstance(node.right.value, (int, float)) and node.right.value != 0:
            divisor = abs(float(node.right.value))
            return divisor if op is ast.Mod else left / divisor + 1.0
        return math.inf
    if isinstance(node, ast.UnaryOp):
        return _magnitude(node.operand, symbols)
    if isinstance(node, (ast.BoolOp, ast.IfExp, ast.Compare, ast.Call)):
        skip = node.func if isinstance(node, ast.Call) else None
        inner = max((_magnitude(c, symbols) for c in ast.iter_child_nodes(node)
                     if isinstance(c, ast.expr) and c is not skip), default=0.0)
        if inner > FINITE_BOUND:
            return math.inf
        if isinstance(node, ast.Compare):
            return 1.0
        if isinstance(node, ast.Call):
            name = node.func.id if isinstance(node.func, ast.Name) else ""
            if name in _BOUNDED_FUNCTIONS:
                return _BOUNDED_FUNCTIONS[name]
            if name in _BY_ARGUMENTS:
                return inner + 1.0
            if name == "sqrt":
                return math.sqrt(inner)
            if name == "exp":
                return math.exp(inner) if inner < 690 else math.inf
            if name in ("hypot", "radians", "degrees"):
                return inner * 60.0
            return math.inf  # tan's poles, a file's own functions
        return inner
    return math.inf


class NotFinite(ArithmeticError):
    """A step of an expression gave what is not a finite float (inf, nan, a complex or a string)."""

    def __init__(self, value: object, column: int, source: str) -> None:
        super().__init__(source)
        self.value, self.column, self.source = value, column, source


def _finite(value: object, column: int, source: str) -> float:
    """An arithmetic step's value, which must be a finite float (the evaluator wraps every one in this)."""
    if type(value) is float and value - value == 0.0:
        return value
    raise NotFinite(value, column, source)


class _FiniteSteps(ast.NodeTransformer):
    """Every arithmetic step ``a op b`` becomes ``_finite(a op b, column, "a op b")``: an intermediate that
    overflows, or is complex, is refused where it arises, not hidden by a later ``min`` or ``0 *``."""

    def __init__(self, source: str) -> None:
        self.source = source

    def visit_BinOp(self, node: ast.BinOp) -> ast.expr:
        self.generic_visit(node)
        segment = ast.get_source_segment(self.source, node) or ""
        parts = [ast.Name("_finite", ast.Load()), ast.Constant(node.col_offset), ast.Constant(segment)]
        for part in parts:
            ast.copy_location(part, node)
        return ast.copy_location(ast.Call(parts[0], [node, parts[1], parts[2]], []), node)


def _floated(node: ast.expr) -> ast.expr:
    """``node``, or ``1.0 if node else 0.0`` where it would make a bool (a comparison, ``not``).

    The wrapper is one level deeper; the node itself is still checked by the caller.
    """
    kind = type(node)
    if kind is ast.Compare:
        return _as_float(node, 1.0, 0.0)
    if isinstance(node, ast.UnaryOp) and type(node.op) is ast.Not:
        return _as_float(node.operand, 0.0, 1.0)
    return node


def _suggest(name: str, known: frozenset[str] | set[str]) -> str:
    close = nearest(name, sorted(known))
    return f" (did you mean {close}?)" if close else ""


def _constant(value: float) -> Callable[[Mapping[str, object]], float]:
    """The evaluator of an expression that depends on nothing: its value, worked out once."""

    def evaluate_in(env: Mapping[str, object]) -> float:
        return value

    return evaluate_in


def namespace(symbols: frozenset[str] | set[str] = frozenset(),
              functions: Mapping[str, Callable[..., object]] | None = None) -> dict[str, object]:
    """The names expressions are evaluated among: constants, functions, a file's own, its symbols.

    Made once per file by the loader and shared by all of that file's expressions.
    """
    own = {name: _floats(f) for name, f in (functions or {}).items()}
    return {"__builtins__": {}, **CONSTANTS, **FUNCTIONS, **own, **{s: s for s in symbols}, "_finite": _finite}


def compile_expression(
    expr: Expression,
    symbols: frozenset[str] | set[str] = frozenset(),
    functions: Mapping[str, Callable[..., object]] | None = None,
    names_in: dict[str, object] | None = None,
) -> Expression:
    """Check and compile ``expr``; return it with ``evaluate`` and ``names`` set.

    ``symbols`` are declared names that stand for themselves; ``functions`` are a
    trusted file's own functions; ``names_in`` is the :func:`namespace` of the file,
    made once for all its expressions (default: made here).  ``evaluate(variables, prob=None)`` returns a
    float, and ``evaluate_in(env)`` the same from one prepared mapping (the hot
    path: variables plus ``prob``).  ``names`` are the state variables it needs (plus
    ``prob`` when it asks for beliefs, and any file function it calls, which may read
    anything); an expression with none is evaluated once, here.
    """
    functions = functions if isinstance(functions, dict) else dict(functions or {})
    source = expr.source.strip()
    if not source:
        raise DescriptionError.at(expr.where, 'empty expression ""; expected a number or a formula')
    if len(source) > MAX_EXPRESSION_CHARS:
        raise DescriptionError.at(expr.where, f"the expression is {len(source)} characters long; at most "
                                              f"{MAX_EXPRESSION_CHARS} are allowed")
    try:
        with warnings.catch_warnings():  # what Python would only warn of (0.1if ..., "\\d") is refused here
            warnings.simplefilter("error", SyntaxWarning)
            warnings.simplefilter("error", DeprecationWarning)
            tree = ast.parse(source, mode="eval")
    except SyntaxError as exc:
        col = expr.where.column + max((exc.offset or 1) - 1, 0) + (len(expr.source) - len(expr.source.lstrip()))
        raise DescriptionError.at(Location(expr.where.file, expr.where.line, col),
                                  f"invalid expression {shown(expr.source)}: {exc.msg}") from None
    except (RecursionError, MemoryError):
        raise DescriptionError.at(expr.where, "the expression is nested too deeply; at most "
                                              f"{MAX_EXPRESSION_DEPTH} levels are allowed") from None
    symbols = symbols if isinstance(symbols, frozenset) else frozenset(symbols)
    callables = _CALLABLES | functions.keys() if functions else _CALLABLES
    free, called = _prepare(tree, expr, callables, symbols)
    # The body as written, and whether its every step stays finite while the state variables it reads are
    # within READ_BOUND: then it is evaluated as it is, else with every step checked (_FiniteSteps).
    bounded = _magnitude(tree.body, symbols) <= FINITE_BOUND
    checked_trees: list[ast.Expression] = []  # made when first needed: a bounded expression rarely needs it

    def checked() -> ast.Expression:
        if not checked_trees:
            copied = copy.deepcopy(tree)
            _FiniteSteps(source).visit(copied)
            checked_trees.append(ast.fix_missing_locations(copied))
        return checked_trees[0]
    variables = frozenset(n for n in free if n not in CONSTANTS and n not in symbols)
    compiled_code: list = []  # compiled on first use: checking is what loading needs
    scope = namespace(symbols, functions) if names_in is None else names_in
    depends = variables | ({"prob"} & called) | {n for n in called if n in functions}

    def fail(message: str) -> DescriptionError:
        return DescriptionError.at(expr.where, message)

    reads = tuple(sorted(variables))

    def evaluate_in(env: Mapping[str, object]) -> float:
        """The value in ``env``: the state variables, and ``prob`` where beliefs may be read."""
        if bounded and _within(env, reads):
            if not compiled_code:
                compiled_code.append(compile(tree, f"<{expr.where}>", "eval"))
            code = compiled_code[0]
        else:
            code = _checked_code(checked(), f"<{expr.where}>")
        try:
            result = eval(code, scope, env)  # noqa: S307 - checked AST, no builtins
        except NameError as exc:
            missing = sorted(n for n in variables if n not in env)
            if missing:
                raise fail(f"{shown(expr.source)} needs the state variable{'s' if len(missing) > 1 else ''} "
                           f"{listing(missing)}; give {' '.join(f'{{state}} {m}=VALUE' for m in missing[:5])}") from None
            if "prob" in called and "prob" not in env:
                raise fail(f"prob() cannot be used here: {shown(expr.source)}") from None
            raise fail(f"evaluating {shown(expr.source)} failed: NameError: {clip(str(exc))}") from None
        except DescriptionError:
            raise
        except NotFinite as exc:
            lead = len(expr.source) - len(expr.source.lstrip())
            place = Location(expr.where.file, expr.where.line, expr.where.column + lead + exc.column)
            raise DescriptionError.at(place, f"{shown(exc.source)} gives {clip(repr(exc.value))} in "
                                             f"{shown(expr.source.strip())}; every value in an expression must "
                                             "be a finite number") from None
        except OverflowError:
            raise fail(f"evaluating {shown(expr.source)} failed: OverflowError: a value is too large for a float") from None
        except (RecursionError, MemoryError):
            raise fail(f"evaluating {shown(expr.source)} failed: too deep or too large") from None
        except Exception as exc:  # noqa: BLE001 - any failure is the file's, reported at its place
            raise fail(f"evaluating {shown(expr.source)} failed: {type(exc).__name__}: {clip(str(exc))}") from None
        if type(result) is float and result - result == 0.0:  # the common case: a finite float
            return result
        if isinstance(result, bool):
            return float(result)
        if not isinstance(result, (int, float, np.floating, np.integer)) or not math.isfinite(float(result)):
            raise fail(f"{shown(expr.source)} gives {shown(result)}; expected a finite number")
        return float(result)

    evaluator: Callable[[Mapping[str, object]], float] = evaluate_in
    if not depends:
        evaluator = _constant(evaluate_in({}))

    def evaluate(values: Mapping[str, float], prob: Callable[[str], float] | None = None) -> float:
        return evaluator(values if prob is None else {**values, "prob": prob})

    return replace(expr, evaluate=evaluate, evaluate_in=evaluator, names=frozenset(depends),
                   compiled=(tree.body, scope, bounded, frozenset(variables), lambda: checked().body))


@functools.lru_cache(maxsize=4096)
def _checked_code(tree: ast.Expression, name: str) -> CodeType:
    """The code of one expression with its every step checked (:class:`_FiniteSteps`), compiled once."""
    return compile(tree, name, "eval")


@functools.lru_cache(maxsize=1024)
def _tuple_code(bodies: tuple[ast.expr, ...]) -> CodeType:
    """The code of one tuple of checked expression bodies, compiled once for all the compilers that lay out
    the same table (every run of a task makes one): the nodes are the key, by identity, and kept alive by it."""
    return compile(ast.fix_missing_locations(ast.Expression(ast.Tuple(list(bodies), ast.Load()))), "<table>", "eval")


def evaluate_group(exprs: Sequence[Expression]) -> Callable[[Mapping[str, object]], list[float]]:
    """One evaluator for several checked expressions of one file (a model's table).

    The expressions are evaluated as one tuple, one ``eval`` for all; if that fails
    or gives anything but finite floats, each is evaluated alone so that the error
    names its own place.
    """
    namespaces = {id(e.compiled[1]) for e in exprs}
    if len(namespaces) != 1:
        return lambda env: [e.evaluate_in(env) for e in exprs]
    namespace = exprs[0].compiled[1]
    # Where every expression is bounded, the tables are evaluated as written while what they read is within
    # READ_BOUND: no step can then overflow, so none needs checking.  Otherwise each step is checked.
    plain = _tuple_code(tuple(e.compiled[0] for e in exprs)) if all(e.compiled[2] for e in exprs) else None
    reads = tuple(sorted(set().union(*(e.compiled[3] for e in exprs))))

    def evaluate(env: Mapping[str, object]) -> list[float]:
        chosen = (plain if plain is not None and _within(env, reads)
                  else _tuple_code(tuple(e.compiled[4]() for e in exprs)))
        try:
            values = eval(chosen, namespace, env)  # noqa: S307 - checked ASTs, no builtins
        except Exception:  # noqa: BLE001 - let each expression report its own place
            return [e.evaluate_in(env) for e in exprs]
        if set(map(type, values)) <= {float}:
            total = sum(values)
            if total - total == 0.0:  # every value finite (an overflowing sum takes the slow path, which allows it)
                return list(values)
        return [e.evaluate_in(env) for e in exprs]

    return evaluate
