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
Integers are read as floats, so ``9**9**9`` overflows at once instead of running
for ever.  Each expression is parsed and compiled once.

>>> from sensorplan.descriptions.model import Expression, Location
>>> e = compile_expression(Expression("0.02 if uncertainty <= 0.2 else 0.95", Location("m.desc", 3, 9)))
>>> sorted(e.names), e.evaluate({"uncertainty": 0.1})
(['uncertainty'], 0.02)
"""

from __future__ import annotations

import ast
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import replace

import numpy as np

from .errors import DescriptionError
from .model import Expression, Location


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


#: The maths an expression may call, besides prob() and a trusted file's functions.
FUNCTIONS: dict[str, Callable[..., float]] = {
    "abs": abs, "min": min, "max": max, "round": round,
    "sqrt": math.sqrt, "exp": math.exp, "log": math.log, "log10": math.log10,
    "sin": math.sin, "cos": math.cos, "tan": math.tan, "asin": math.asin, "acos": math.acos,
    "atan": math.atan, "atan2": math.atan2, "hypot": math.hypot, "floor": math.floor, "ceil": math.ceil,
    "radians": math.radians, "degrees": math.degrees, "erf": math.erf,
    "clip": _clip, "piecewise": _piecewise, "step": _step,
}
CONSTANTS: dict[str, float] = {"pi": math.pi, "e": math.e, "inf": math.inf}
#: Names the evaluator binds itself; a state variable of one of these names is refused.
RESERVED = frozenset(FUNCTIONS) | frozenset(CONSTANTS) | {"prob"}

_OPERATORS = (
    ast.Add, ast.Sub, ast.Mult, ast.Div, ast.FloorDiv, ast.Mod, ast.Pow,
    ast.UAdd, ast.USub, ast.Not, ast.And, ast.Or,
    ast.Eq, ast.NotEq, ast.Lt, ast.LtE, ast.Gt, ast.GtE,
)
_NODES = (ast.Expression, ast.BinOp, ast.UnaryOp, ast.BoolOp, ast.Compare, ast.IfExp, ast.Call,
          ast.Name, ast.Constant, ast.Load) + _OPERATORS


def _place(where: Location, node: ast.AST | None) -> Location:
    offset = getattr(node, "col_offset", 0) if node is not None else 0
    return Location(where.file, where.line, where.column + offset)


def _check(tree: ast.AST, expr: Expression, callables: set[str]) -> tuple[set[str], set[str]]:
    """Refuse what the language does not allow; return (free names, functions called)."""
    names: set[str] = set()
    called: set[str] = set()
    for node in ast.walk(tree):
        if not isinstance(node, _NODES):
            what = {ast.Attribute: "attribute access ('.')", ast.Subscript: "indexing ('[ ]')",
                    ast.Lambda: "lambda", ast.NamedExpr: "assignment (':=')"}.get(type(node), type(node).__name__)
            raise DescriptionError.at(_place(expr.where, node),
                                      f"{what} is not allowed in an expression: {expr.source!r}")
        if isinstance(node, ast.Constant):
            if not isinstance(node.value, (int, float)):
                raise DescriptionError.at(_place(expr.where, node),
                                          f"only numbers are allowed as constants in an expression, got {node.value!r}")
            if type(node.value) is int:
                node.value = float(node.value)  # integers are read as floats
        if isinstance(node, ast.Compare) and any(isinstance(o, (ast.Is, ast.IsNot, ast.In, ast.NotIn))
                                                 for o in node.ops):
            raise DescriptionError.at(_place(expr.where, node), "'is' and 'in' are not allowed in an expression")
        if isinstance(node, ast.Call):
            if not isinstance(node.func, ast.Name):
                raise DescriptionError.at(_place(expr.where, node), "only named functions can be called")
            if node.keywords or any(isinstance(a, ast.Starred) for a in node.args):
                raise DescriptionError.at(_place(expr.where, node),
                                          f"call {node.func.id}() with plain arguments only")
            if node.func.id not in callables:
                known = ", ".join(sorted(callables))
                raise DescriptionError.at(_place(expr.where, node.func),
                                          f"unknown function '{node.func.id}'; expected one of: {known}")
            called.add(node.func.id)
        if isinstance(node, ast.Name):
            if node.id.startswith("_"):
                raise DescriptionError.at(_place(expr.where, node), f"names starting with '_' are not allowed: {node.id!r}")
            names.add(node.id)
    return names - called, called


_NAMESPACES: dict[tuple[int, frozenset[str]], tuple[dict, dict]] = {}


def _namespace(symbols: frozenset[str], functions: dict[str, Callable[..., object]]) -> dict[str, object]:
    """The names an expression is evaluated among, shared by all of one file's expressions."""
    key = (id(functions), symbols)
    cached = _NAMESPACES.get(key)
    if cached is not None and cached[0] is functions:
        return cached[1]
    if len(_NAMESPACES) > 64:
        _NAMESPACES.clear()
    namespace = {"__builtins__": {}, **CONSTANTS, **FUNCTIONS, **functions, **{s: s for s in symbols}}
    _NAMESPACES[key] = (functions, namespace)
    return namespace


def compile_expression(
    expr: Expression,
    symbols: frozenset[str] | set[str] = frozenset(),
    functions: Mapping[str, Callable[..., object]] | None = None,
) -> Expression:
    """Check and compile ``expr``; return it with ``evaluate`` and ``names`` set.

    ``symbols`` are declared names that stand for themselves; ``functions`` are a
    trusted file's own functions.  ``evaluate(variables, prob=None)`` returns a
    float, and ``evaluate_in(env)`` the same from one prepared mapping (the hot
    path: variables plus ``prob``).  ``names`` are the state variables it needs (plus
    ``prob`` when it asks for beliefs, and any file function it calls, which may read
    anything); an expression with none is evaluated once, here.
    """
    functions = functions if isinstance(functions, dict) else dict(functions or {})
    source = expr.source.strip()
    if not source:
        raise DescriptionError.at(expr.where, 'empty expression ""; expected a number or a formula')
    try:
        tree = ast.parse(source, mode="eval")
    except SyntaxError as exc:
        col = expr.where.column + max((exc.offset or 1) - 1, 0) + (len(expr.source) - len(expr.source.lstrip()))
        raise DescriptionError.at(Location(expr.where.file, expr.where.line, col),
                                  f"invalid expression {expr.source!r}: {exc.msg}") from None
    callables = set(FUNCTIONS) | set(functions) | {"prob"}
    free, called = _check(tree, expr, callables)
    free -= set(CONSTANTS)
    variables = frozenset(free - set(symbols))
    compiled_code: list = []  # compiled on first use: checking is what loading needs
    namespace = _namespace(frozenset(symbols), functions)
    depends = variables | ({"prob"} & called) | (called & set(functions))

    def fail(message: str) -> DescriptionError:
        return DescriptionError.at(expr.where, message)

    def evaluate_in(env: Mapping[str, object]) -> float:
        """The value in ``env``: the state variables, and ``prob`` where beliefs may be read."""
        if not compiled_code:
            compiled_code.append(compile(tree, f"<{expr.where}>", "eval"))
        try:
            result = eval(compiled_code[0], namespace, env)  # noqa: S307 - checked AST, no builtins
        except NameError as exc:
            missing = sorted(n for n in variables if n not in env)
            if missing:
                raise fail(f"{expr.source!r} needs the state variable{'s' if len(missing) > 1 else ''} "
                           f"{', '.join(missing)}; give {' '.join(f'--state {m}=VALUE' for m in missing)}") from None
            if "prob" in called and "prob" not in env:
                raise fail(f"prob() cannot be used here: {expr.source!r}") from None
            raise fail(f"evaluating {expr.source!r} failed: NameError: {exc}") from None
        except DescriptionError:
            raise
        except Exception as exc:  # noqa: BLE001 - any failure is the file's, reported at its place
            raise fail(f"evaluating {expr.source!r} failed: {type(exc).__name__}: {exc}") from None
        if type(result) is float and result - result == 0.0:  # the common case: a finite float
            return result
        if isinstance(result, bool):
            return float(result)
        if not isinstance(result, (int, float, np.floating, np.integer)) or not math.isfinite(float(result)):
            raise fail(f"{expr.source!r} gives {result!r}; expected a finite number")
        return float(result)

    if not depends:
        constant = evaluate_in({})

        def evaluate_in(env: Mapping[str, object], _value: float = constant) -> float:  # noqa: F811
            return _value

    def evaluate(values: Mapping[str, float], prob: Callable[[str], float] | None = None) -> float:
        return evaluate_in(values if prob is None else {**values, "prob": prob})

    return replace(expr, evaluate=evaluate, evaluate_in=evaluate_in, names=frozenset(depends),
                   compiled=(tree.body, namespace))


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
    code = compile(ast.fix_missing_locations(ast.Expression(ast.Tuple([e.compiled[0] for e in exprs], ast.Load()))),
                   "<table>", "eval")

    def evaluate(env: Mapping[str, object]) -> list[float]:
        try:
            values = eval(code, namespace, env)  # noqa: S307 - checked ASTs, no builtins
        except Exception:  # noqa: BLE001 - let each expression report its own place
            return [e.evaluate_in(env) for e in exprs]
        if all(type(v) is float and v - v == 0.0 for v in values):
            return list(values)
        return [e.evaluate_in(env) for e in exprs]

    return evaluate
