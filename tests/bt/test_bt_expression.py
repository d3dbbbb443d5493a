"""The Expression node: correct on simple expressions, and refuses everything else."""

from __future__ import annotations

import ast
import inspect
import math
import time

import numpy as np
import py_trees
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from py_trees.common import Access, Status

from preempt.bt import expression as expression_module
from preempt.bt.expression import (
    MAX_LENGTH,
    Expression,
    ExpressionError,
    SafeExpression,
)


def ev(source: str, **values: object) -> object:
    return SafeExpression.parse(source).evaluate(values)


@pytest.mark.parametrize(
    ("source", "values", "expected"),
    [
        ("1 + 2 * 3", {}, 7),
        ("(1 + 2) * 3", {}, 9),
        ("7 // 2 + 7 % 2", {}, 4),
        ("2 ** -1", {}, 0.5),
        ("-$a + +$b", {"a": 2, "b": 5}, 3),
        ("$a / $b", {"a": 1, "b": 4}, 0.25),
        ("1 < $x <= 3", {"x": 3}, True),
        ("1 < $x <= 3", {"x": 4}, False),
        ("$x == 2 or $x != 2", {"x": 2}, True),
        ("not $flag", {"flag": False}, True),
        ("0 and 1 / 0", {}, 0),  # short-circuit: the division never runs
        ("1 or 1 / 0", {}, 1),
        ("1 if $i % 2 == 0 else -1", {"i": 0}, 1),
        ("1 if $i % 2 == 0 else -1", {"i": 3}, -1),
        ("abs(-2.5) + min(3, 1, 2) + max((4, 5))", {}, 8.5),
        ("sqrt(16) + hypot(3, 4)", {}, 9.0),
        ("radians(180) - pi", {}, 0.0),
        ("degrees(tau)", {}, 360.0),
        ("floor(2.7) + ceil(2.1) + round(2.345, 2)", {}, 7.35),
        ("atan2(1, 1) * 4", {}, math.pi),
        ("copysign(2, $s)", {"s": -1}, -2.0),
        ("(0.0, 0.0, $sign * radians(15))", {"sign": -1}, (0.0, 0.0, -math.radians(15))),
        ("$ns/deep_key * 2", {"ns/deep_key": 21}, 42),
        ("$a + $a", {"a": np.float32(1.5)}, 3.0),
        ("$v == (1, 2)", {"v": np.array([1, 2])}, True),
        ("True + 1", {}, 2),
    ],
)
def test_evaluates_simple_expressions(source: str, values: dict, expected: object) -> None:
    result = ev(source, **values)
    if isinstance(expected, tuple):
        assert result == pytest.approx(expected)
    else:
        assert result == pytest.approx(expected)
        assert type(result) is type(expected) or isinstance(expected, float)


def test_keys_are_listed_in_order_of_first_use() -> None:
    e = SafeExpression.parse("$b * $a + $b - $c/d")
    assert e.keys == ("b", "a", "c/d")


@settings(max_examples=200, deadline=None)
@given(
    a=st.integers(-(10**6), 10**6),
    b=st.integers(-(10**6), 10**6).filter(lambda v: v != 0),
    x=st.floats(-1e6, 1e6, allow_nan=False),
)
def test_agrees_with_python_arithmetic(a: int, b: int, x: float) -> None:
    assert ev("$a * 3 - $b // 2 + $a % $b", a=a, b=b) == a * 3 - b // 2 + a % b
    assert ev("max($a, $b) - min($a, $b)", a=a, b=b) == abs(a - b)
    assert ev("$x * 2 if $a > $b else -$x", a=a, b=b, x=x) == (x * 2 if a > b else -x)
    assert ev("abs($x) >= 0 and $x == $x", x=x) is True


# classic sandbox escapes and everything outside the whitelist: refused at parse time
ATTACKS = [
    "().__class__.__bases__[0].__subclasses__()",
    "__import__('os')",
    "__import__('os').system('true')",
    "[x for x in ()]",
    "(x for x in ())",
    "{x: 1 for x in ()}",
    "{x for x in ()}",
    "lambda: 1",
    "(lambda: 1)()",
    "eval('1')",
    "exec('1')",
    "compile('1', '', 'eval')",
    "open('/etc/passwd')",
    "getattr(1, 'real')",
    "globals()",
    "vars()",
    "type(1)",
    "print(1)",
    "$a.__class__",
    "$a.real",
    "$a[0]",
    "(1, 2)[0]",
    "__builtins__",
    "__name__",
    "'os'",
    "b'os'",
    "f'{1}'",
    "'a' * 9",
    "(x := 1)",
    "[1, 2]",
    "{1: 2}",
    "{1}",
    "None",
    "...",
    "1j",
    "abs(x=1)",
    "abs(*(1,))",
    "max(*$a)",
    "(*(1, 2),)",
    "1 << 3",
    "~1",
    "1 & 2",
    "1 | 2",
    "1 ^ 2",
    "1 in (1, 2)",
    "1 is 1",
    "x",
    "sqrt",
    "math.sqrt(4)",
    "abs()",
    "max(" + ", ".join(["1"] * 20) + ")",
    "(" + ", ".join(["1"] * 17) + ")",
    "_bb0_",
    "$__class__",
    "$a/__dict__",
    "import os",
    "1; 2",
    "a = 1",
    "$",
    "$1",
    "",
    "   ",
    "1 +",
    "10 ** 1000000 if 0 else " + "1" * 60,  # an integer literal above 128 bits
    "1e999",
    "-" * 40 + "1",  # nested deeper than the limit
    " + ".join(["$a"] * 120),  # too many nodes / too deep
    "1" + " " * MAX_LENGTH,  # overlong
    "(" * 300 + "1" + ")" * 300,  # deep parentheses: overlong
]


@pytest.mark.parametrize("source", ATTACKS)
def test_refuses_at_parse_time(source: str) -> None:
    start = time.perf_counter()
    with pytest.raises(ExpressionError):
        SafeExpression.parse(source)
    assert time.perf_counter() - start < 1.0


# accepted syntax whose *evaluation* would be absurd or undefined: refused when run
RUNTIME = [
    ("9 ** 9 ** 9", {}, "power too large"),
    ("10 ** 1000", {}, "power too large"),
    ("2.0 ** 10000", {}, "overflows"),
    ("$big * $big * $big", {"big": 2**100}, "128 bits"),
    ("(1,) * 1000000000", {}, "must be a number"),
    ("$v * 1000000000", {"v": (1, 2)}, "must be a number"),
    ("(0, 1) + (2, 3)", {}, "must be a number"),
    ("1 / 0", {}, "division by zero"),
    ("1 % 0", {}, "division by zero"),
    ("0 ** -1", {}, "zero to a negative power"),
    ("(-8) ** 0.5", {}, "complex"),
    ("sqrt(-1)", {}, "math domain"),
    ("1e308 * 10", {}, "non-finite"),
    ("floor($x)", {"x": float("inf")}, "finite"),
    ("round(1.5, 100)", {}, "ndigits"),
    ("$s + 1", {"s": "rm -rf /"}, "only use numbers"),
    ("$o + 1", {"o": object()}, "only use numbers"),
    ("$a + 1", {}, "missing blackboard value"),
    ("(1, 2) < (3, 4)", {}, "only numbers can be ordered"),
    ("max(())", {}, "empty"),
]


@pytest.mark.parametrize(("source", "values", "message"), RUNTIME)
def test_refuses_at_evaluation(source: str, values: dict, message: str) -> None:
    expr = SafeExpression.parse(source)
    start = time.perf_counter()
    with pytest.raises(ExpressionError, match=message):
        expr.evaluate(values)
    assert time.perf_counter() - start < 1.0


def test_refusals_say_what_was_refused() -> None:
    with pytest.raises(ExpressionError, match="attribute access"):
        SafeExpression.parse("().__class__")
    with pytest.raises(ExpressionError, match="call of '__import__' is not allowed"):
        SafeExpression.parse("__import__('os')")
    with pytest.raises(ExpressionError, match="comprehensions"):
        SafeExpression.parse("[x for x in ()]")
    with pytest.raises(ExpressionError, match="lambdas"):
        SafeExpression.parse("lambda: 1")
    with pytest.raises(ExpressionError, match=r"write \$speed"):
        SafeExpression.parse("speed * 2")
    with pytest.raises(ExpressionError, match=f"limit is {MAX_LENGTH}"):
        SafeExpression.parse("1+" * 300 + "1")


def test_module_never_calls_eval_exec_or_compile() -> None:
    tree = ast.parse(inspect.getsource(expression_module))
    called = {
        node.func.id
        for node in ast.walk(tree)
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Name)
    }
    assert not called & {"eval", "exec", "compile", "__import__", "getattr"}


@pytest.fixture
def writer() -> py_trees.blackboard.Client:
    client = py_trees.blackboard.Client(name="test-writer", namespace="/expr_test")
    for key in ("iteration", "sign"):
        client.register_key(key=key, access=Access.WRITE)
    yield client
    client.unregister(clear=True)


def test_expression_node_reads_and_writes_the_blackboard(writer) -> None:
    node = Expression("sign", "1 if $iteration % 2 == 0 else -1", "sign", "/expr_test")
    reader = py_trees.blackboard.Client(name="test-reader", namespace="/expr_test")
    reader.register_key(key="sign", access=Access.READ)
    try:
        for iteration, expected in [(0, 1), (1, -1), (2, 1), (5, -1)]:
            writer.iteration = iteration
            node.tick_once()
            assert node.status is Status.SUCCESS
            assert reader.sign == expected
    finally:
        reader.unregister(clear=False)
        for client in node.blackboards:
            client.unregister(clear=True)


def test_expression_node_fails_with_a_message_on_bad_values(writer) -> None:
    node = Expression("bad", "1 / $iteration", "sign", "/expr_test")
    try:
        node.tick_once()  # $iteration missing
        assert node.status is Status.FAILURE
        assert "missing blackboard value" in node.feedback_message
        writer.iteration = 0
        node.tick_once()
        assert node.status is Status.FAILURE
        assert "division by zero" in node.feedback_message
    finally:
        for client in node.blackboards:
            client.unregister(clear=True)


def test_expression_node_refuses_bad_source_when_built() -> None:
    with pytest.raises(ExpressionError, match="attribute access"):
        Expression("evil", "$x.__class__", "y", "/expr_test")
