"""The paper's Expression node, without `eval`: a whitelisted interpreter over `ast`.

In the paper an Expression node "evaluates simple Python expressions in which each
`$keyname` is a blackboard key whose value is substituted", storing the result under
another key; the twist-insert loop uses two of them to compute each iteration's twist.
Evaluating such strings with `eval` would run arbitrary code from a config file, so here
the source is parsed once with `ast.parse(mode="eval")`, checked against a whitelist, and
interpreted node by node. Allowed: int/float/bool literals, `$key` references, a few
constants (pi, e, tau), + - * / // % **, unary + - not, comparisons (chained), and/or,
`a if c else b`, tuples of scalars (e.g. a rotation vector) and calls of abs, min, max,
sqrt, sin, cos, tan, atan2, radians, degrees, floor, ceil, round, copysign, hypot.
Everything else (attributes, subscripts, other names or calls, strings, lambdas,
comprehensions, walrus, f-strings, containers other than tuples) is refused with an
`ExpressionError`, and so are absurd sizes: overlong sources, deep nesting, too many
nodes, huge powers and huge integers. There is no sequence repetition because
arithmetic only accepts scalars.
"""

from __future__ import annotations

import ast
import math
import numbers
import operator
import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
import py_trees

__all__ = [
    "MAX_DEPTH",
    "MAX_INT_BITS",
    "MAX_LENGTH",
    "MAX_NODES",
    "MAX_TUPLE",
    "Expression",
    "ExpressionError",
    "SafeExpression",
]

#: Longest accepted source, characters.
MAX_LENGTH = 500
#: Deepest accepted syntax tree.
MAX_DEPTH = 32
#: Most syntax-tree nodes.
MAX_NODES = 200
#: Largest integer magnitude, in bits (a result or an operand beyond it is refused).
MAX_INT_BITS = 128
#: Most elements of a tuple.
MAX_TUPLE = 16

Value = int | float | bool | tuple[Any, ...]


class ExpressionError(ValueError):
    """An expression was refused (at parse time) or could not be evaluated."""


# `$key`: a blackboard key, optionally with '/'-separated namespaces (py_trees style).
_KEY = re.compile(r"\$([A-Za-z_][A-Za-z0-9_]*(?:/[A-Za-z_][A-Za-z0-9_]*)*)")
_PLACEHOLDER = "_bb{}_"
_PLACEHOLDER_RE = re.compile(r"_bb\d+_")

_CONSTANTS: dict[str, float] = {"pi": math.pi, "e": math.e, "tau": math.tau}


def _round(x: float, ndigits: int = 0) -> float:
    """round() that always returns a float and refuses silly precisions."""
    if not isinstance(ndigits, int) or isinstance(ndigits, bool) or not -20 <= ndigits <= 20:
        raise ExpressionError(f"round(): ndigits must be an int in [-20, 20], got {ndigits!r}")
    return float(round(x, ndigits))


# name -> (function, min args, max args); every argument must be a real scalar, except
# min/max, which also accept a single tuple.
_FUNCTIONS: dict[str, tuple[Callable[..., Any], int, int]] = {
    "abs": (abs, 1, 1),
    "min": (min, 1, MAX_TUPLE),
    "max": (max, 1, MAX_TUPLE),
    "sqrt": (math.sqrt, 1, 1),
    "sin": (math.sin, 1, 1),
    "cos": (math.cos, 1, 1),
    "tan": (math.tan, 1, 1),
    "atan2": (math.atan2, 2, 2),
    "radians": (math.radians, 1, 1),
    "degrees": (math.degrees, 1, 1),
    "floor": (math.floor, 1, 1),
    "ceil": (math.ceil, 1, 1),
    "round": (_round, 1, 2),
    "copysign": (math.copysign, 2, 2),
    "hypot": (math.hypot, 1, MAX_TUPLE),
}

_BINOPS: dict[type[ast.operator], Callable[[Any, Any], Any]] = {
    ast.Add: operator.add,
    ast.Sub: operator.sub,
    ast.Mult: operator.mul,
    ast.Div: operator.truediv,
    ast.FloorDiv: operator.floordiv,
    ast.Mod: operator.mod,
    ast.Pow: operator.pow,
}
_CMPOPS: dict[type[ast.cmpop], Callable[[Any, Any], bool]] = {
    ast.Eq: operator.eq,
    ast.NotEq: operator.ne,
    ast.Lt: operator.lt,
    ast.LtE: operator.le,
    ast.Gt: operator.gt,
    ast.GtE: operator.ge,
}
_SYMBOL = {
    ast.Add: "+",
    ast.Sub: "-",
    ast.Mult: "*",
    ast.Div: "/",
    ast.FloorDiv: "//",
    ast.Mod: "%",
    ast.Pow: "**",
}


def _is_scalar(v: object) -> bool:
    return isinstance(v, numbers.Real) and not isinstance(v, complex)


def _check_scalar(v: object, what: str) -> float | int | bool:
    if not _is_scalar(v):
        raise ExpressionError(f"{what} must be a number, got {type(v).__name__} {v!r}")
    return v  # type: ignore[return-value]


def _check_result(v: Any, what: str) -> Any:
    """Refuse complex, non-finite and oversized results."""
    if isinstance(v, complex):
        raise ExpressionError(f"{what} gave a complex number")
    if isinstance(v, int) and not isinstance(v, bool) and v.bit_length() > MAX_INT_BITS:
        raise ExpressionError(f"{what} gave an integer above {MAX_INT_BITS} bits")
    if isinstance(v, float) and not math.isfinite(v):
        raise ExpressionError(f"{what} gave a non-finite value ({v})")
    return v


def _safe_pow(a: Any, b: Any) -> Any:
    """`a ** b`, refusing results too large to be a sensible expression value."""
    big = isinstance(a, int) and isinstance(b, int) and b > 0 and abs(a) > 1
    if big and b * abs(a).bit_length() > MAX_INT_BITS + 1:
        raise ExpressionError(f"power too large: {a} ** {b}")
    try:
        return a**b
    except OverflowError as exc:
        raise ExpressionError(f"power overflows: {a} ** {b}") from exc
    except ZeroDivisionError as exc:
        raise ExpressionError(f"{a} ** {b}: zero to a negative power") from exc


def _to_value(raw: object, key: str) -> Value:
    """Accept a blackboard value: a real scalar (numpy ones too) or a short tuple of them."""
    if _is_scalar(raw):
        if isinstance(raw, bool):
            return raw
        if isinstance(raw, numbers.Integral):
            return _check_result(int(raw), f"${key}")  # type: ignore[arg-type]
        return _check_result(float(raw), f"${key}")  # type: ignore[arg-type]
    if isinstance(raw, tuple | list) and len(raw) <= MAX_TUPLE and all(map(_is_scalar, raw)):
        return tuple(_to_value(x, key) for x in raw)
    if isinstance(raw, np.ndarray) and raw.ndim == 1 and raw.size <= MAX_TUPLE:
        return _to_value(raw.tolist(), key)
    raise ExpressionError(
        f"blackboard value ${key} is {type(raw).__name__} {raw!r}; expressions only use numbers "
        f"or tuples of at most {MAX_TUPLE} numbers"
    )


@dataclass(frozen=True)
class SafeExpression:
    """A parsed and checked expression; `evaluate(values)` runs it on blackboard values.

    `keys` are the blackboard keys it reads (the `$key`s, in order of first use).
    """

    source: str
    keys: tuple[str, ...]
    _tree: ast.Expression
    _names: Mapping[str, str]  # placeholder -> blackboard key

    @classmethod
    def parse(cls, source: str) -> SafeExpression:
        """Parse and validate `source`; raise ExpressionError naming what is refused."""
        if not isinstance(source, str):
            raise ExpressionError(f"an expression must be a str, got {type(source).__name__}")
        if len(source) > MAX_LENGTH:
            raise ExpressionError(
                f"expression is {len(source)} characters long; the limit is {MAX_LENGTH}"
            )
        if not source.strip():
            raise ExpressionError("empty expression")
        if _PLACEHOLDER_RE.search(source):
            raise ExpressionError(f"names like {_PLACEHOLDER.format(0)!r} are reserved")
        keys: list[str] = []
        names: dict[str, str] = {}

        def substitute(match: re.Match[str]) -> str:
            key = match.group(1)
            if key.startswith("__") or "/__" in key:
                raise ExpressionError(f"blackboard key ${key}: keys may not start with '__'")
            if key not in keys:
                keys.append(key)
            placeholder = _PLACEHOLDER.format(keys.index(key))
            names[placeholder] = key
            return placeholder

        text = _KEY.sub(substitute, source)
        if "$" in text:
            raise ExpressionError(
                f"stray '$' in {source!r}: write $name for a blackboard key "
                "(letters, digits, '_', '/')"
            )
        try:
            tree = ast.parse(text, mode="eval")
        except SyntaxError as exc:
            raise ExpressionError(f"syntax error in {source!r}: {exc.msg}") from exc
        except (RecursionError, MemoryError) as exc:  # pragma: no cover - length limit first
            raise ExpressionError(f"expression {source!r} is nested too deeply") from exc
        _Validator(source, names).check(tree)
        return cls(source=source, keys=tuple(keys), _tree=tree, _names=names)

    def evaluate(self, values: Mapping[str, object]) -> Value:
        """The expression's value with each `$key` replaced by `values[key]`."""
        missing = [k for k in self.keys if k not in values]
        if missing:
            raise ExpressionError(
                f"{self.source!r}: missing blackboard value(s) "
                + ", ".join("$" + k for k in missing)
            )
        env = {ph: _to_value(values[key], key) for ph, key in self._names.items()}
        return _Interpreter(self.source, env).run(self._tree)


class _Validator:
    """Walk the tree once: whitelist node types, names, calls; bound size and depth."""

    def __init__(self, source: str, names: Mapping[str, str]) -> None:
        self.source = source
        self.names = names
        self.count = 0

    def fail(self, why: str) -> ExpressionError:
        return ExpressionError(f"refused expression {self.source!r}: {why}")

    def check(self, tree: ast.Expression) -> None:
        self.visit(tree.body, 1)

    def visit(self, node: ast.AST, depth: int) -> None:
        self.count += 1
        if self.count > MAX_NODES:
            raise self.fail(f"more than {MAX_NODES} syntax nodes")
        if depth > MAX_DEPTH:
            raise self.fail(f"nested deeper than {MAX_DEPTH}")
        match node:
            case ast.Constant(value=value):
                if isinstance(value, complex) or not _is_scalar(value):
                    raise self.fail(f"literal {value!r} is not allowed (only numbers and booleans)")
                _check_result(value, "literal")
            case ast.Name(id=name):
                if name.startswith("__"):
                    raise self.fail(f"dunder name {name!r} is not allowed")
                if name not in self.names and name not in _CONSTANTS:
                    if name in _FUNCTIONS:
                        raise self.fail(f"{name!r} is a function; call it, e.g. {name}(...)")
                    raise self.fail(
                        f"unknown name {name!r}; write ${name} for a blackboard value "
                        f"(constants: {', '.join(sorted(_CONSTANTS))})"
                    )
            case ast.BinOp(left=left, op=op, right=right):
                if type(op) not in _BINOPS:
                    raise self.fail(f"operator {type(op).__name__} is not allowed")
                self.visit(left, depth + 1)
                self.visit(right, depth + 1)
            case ast.UnaryOp(op=op, operand=operand):
                if not isinstance(op, ast.UAdd | ast.USub | ast.Not):
                    raise self.fail(f"unary operator {type(op).__name__} is not allowed")
                self.visit(operand, depth + 1)
            case ast.BoolOp(values=values):
                for v in values:
                    self.visit(v, depth + 1)
            case ast.Compare(left=left, ops=ops, comparators=comparators):
                for op in ops:
                    if type(op) not in _CMPOPS:
                        raise self.fail(f"comparison {type(op).__name__} is not allowed")
                self.visit(left, depth + 1)
                for c in comparators:
                    self.visit(c, depth + 1)
            case ast.IfExp(test=test, body=body, orelse=orelse):
                for v in (test, body, orelse):
                    self.visit(v, depth + 1)
            case ast.Tuple(elts=elts):
                if len(elts) > MAX_TUPLE:
                    raise self.fail(f"tuple of more than {MAX_TUPLE} elements")
                for v in elts:
                    if isinstance(v, ast.Starred):
                        raise self.fail("starred expressions are not allowed")
                    self.visit(v, depth + 1)
            case ast.Call(func=func, args=args, keywords=keywords):
                if not isinstance(func, ast.Name) or func.id not in _FUNCTIONS:
                    what = func.id if isinstance(func, ast.Name) else type(func).__name__
                    raise self.fail(
                        f"call of {what!r} is not allowed "
                        f"(allowed: {', '.join(sorted(_FUNCTIONS))})"
                    )
                if keywords:
                    raise self.fail(f"keyword arguments to {func.id}() are not allowed")
                _, lo, hi = _FUNCTIONS[func.id]
                if not lo <= len(args) <= hi:
                    raise self.fail(f"{func.id}() takes {lo}..{hi} arguments, got {len(args)}")
                for a in args:
                    if isinstance(a, ast.Starred):
                        raise self.fail("starred arguments are not allowed")
                    self.visit(a, depth + 1)
            case ast.Attribute():
                raise self.fail("attribute access is not allowed")
            case ast.Subscript():
                raise self.fail("subscripts are not allowed")
            case ast.Lambda():
                raise self.fail("lambdas are not allowed")
            case ast.ListComp() | ast.SetComp() | ast.DictComp() | ast.GeneratorExp():
                raise self.fail("comprehensions are not allowed")
            case ast.NamedExpr():
                raise self.fail("assignment expressions (:=) are not allowed")
            case ast.JoinedStr():
                raise self.fail("f-strings are not allowed")
            case _:
                raise self.fail(f"{type(node).__name__} is not allowed")


class _Interpreter:
    """Evaluate a validated tree; every intermediate value is checked for size."""

    def __init__(self, source: str, env: Mapping[str, Value]) -> None:
        self.source = source
        self.env = env

    def run(self, tree: ast.Expression) -> Value:
        try:
            return self.eval(tree.body)
        except ExpressionError as exc:
            raise ExpressionError(f"{self.source!r}: {exc}") from None
        except ZeroDivisionError as exc:
            raise ExpressionError(f"{self.source!r}: division by zero") from exc
        except (ValueError, OverflowError, TypeError) as exc:
            raise ExpressionError(f"{self.source!r}: {exc}") from exc

    def eval(self, node: ast.AST) -> Any:
        match node:
            case ast.Constant(value=value):
                return value
            case ast.Name(id=name):
                return self.env[name] if name in self.env else _CONSTANTS[name]
            case ast.BinOp(left=left, op=op, right=right):
                symbol = _SYMBOL[type(op)]
                a = _check_scalar(self.eval(left), f"left operand of {symbol}")
                b = _check_scalar(self.eval(right), f"right operand of {symbol}")
                fn = _safe_pow if isinstance(op, ast.Pow) else _BINOPS[type(op)]
                return _check_result(fn(a, b), symbol)
            case ast.UnaryOp(op=op, operand=operand):
                v = _check_scalar(self.eval(operand), "operand")
                if isinstance(op, ast.Not):
                    return not v
                return _check_result(-v if isinstance(op, ast.USub) else +v, "unary")
            case ast.BoolOp(op=op, values=values):
                result: Any = None
                for v_node in values:
                    result = self.eval(v_node)
                    if isinstance(op, ast.And) and not result:
                        return result
                    if isinstance(op, ast.Or) and result:
                        return result
                return result
            case ast.Compare(left=left, ops=ops, comparators=comparators):
                a = self.eval(left)
                for op, c_node in zip(ops, comparators, strict=True):
                    b = self.eval(c_node)
                    if not (_is_scalar(a) and _is_scalar(b)) and type(op) not in (
                        ast.Eq,
                        ast.NotEq,
                    ):
                        raise ExpressionError("only numbers can be ordered")
                    if not _CMPOPS[type(op)](a, b):
                        return False
                    a = b
                return True
            case ast.IfExp(test=test, body=body, orelse=orelse):
                return self.eval(body) if self.eval(test) else self.eval(orelse)
            case ast.Tuple(elts=elts):
                return tuple(_check_scalar(self.eval(e), "tuple element") for e in elts)
            case ast.Call(func=ast.Name(id=name), args=args):
                fn = _FUNCTIONS[name][0]
                vals = [self.eval(a) for a in args]
                if (
                    name in ("min", "max", "hypot")
                    and len(vals) == 1
                    and isinstance(vals[0], tuple)
                ):
                    vals = list(vals[0])
                    if not vals:
                        raise ExpressionError(f"{name}() of an empty tuple")
                for v in vals:
                    _check_scalar(v, f"argument of {name}()")
                if name in ("floor", "ceil", "round"):
                    _check_scalar(vals[0], f"argument of {name}()")
                    if not math.isfinite(vals[0]):
                        raise ExpressionError(f"{name}() of a non-finite value")
                return _check_result(fn(*vals), f"{name}()")
        raise ExpressionError(f"cannot evaluate {type(node).__name__}")  # pragma: no cover


class Expression(py_trees.behaviour.Behaviour):
    """The paper's Expression node: `target = <expression over $keys>` on the blackboard.

    The expression is parsed and checked when the node is built (a bad expression fails
    the build, not the robot mid-task). At run time a missing key or an arithmetic error
    makes the node FAIL with the reason in `feedback_message`.
    """

    def __init__(self, name: str, expression: str, target: str, namespace: str = "/") -> None:
        super().__init__(name=name)
        self.expression = SafeExpression.parse(expression)
        self.target = target
        self.bb = self.attach_blackboard_client(name=name, namespace=namespace)
        for key in self.expression.keys:
            self.bb.register_key(key=key, access=py_trees.common.Access.READ)
        self.bb.register_key(key=target, access=py_trees.common.Access.WRITE)
        self.value: Value | None = None

    def update(self) -> py_trees.common.Status:
        """Evaluate and store; FAILURE with a message if a value is missing or invalid."""
        values = {k: self.bb.get(k) for k in self.expression.keys if self.bb.exists(k)}
        try:
            self.value = self.expression.evaluate(values)
        except ExpressionError as exc:
            self.feedback_message = str(exc)
            self.logger.warning(str(exc))
            return py_trees.common.Status.FAILURE
        self.bb.set(self.target, self.value)
        self.feedback_message = f"{self.target} = {self.value!r}"
        return py_trees.common.Status.SUCCESS
