"""Fuzzing the bounded readers (issue 28): whatever the bytes, `preempt.readers`,
`preempt.yamlio` and `preempt.tables` return a value or raise their one-line
`InputFileError`, and the value is as bounded as promised (nesting, string length).

Inputs are drawn as documents that nest, alias, repeat keys (in another case too), hold
NaN, tabs and long strings, and as raw bytes; each is also written to a file so the file
path (size cap, regular-file check) is exercised with it.
"""

from __future__ import annotations

from pathlib import Path

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from preempt import readers, tables, yamlio

FUZZ = settings(
    max_examples=150,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)

KEYS = st.sampled_from(["tp", "TP", "Tp", "fn", "times", "counts", "<<", "a", "\t", "x" * 1100])
SCALARS = st.sampled_from(
    ["1", "NaN", "Infinity", "-Infinity", ".nan", "1e400", "\"s\"", "*a", "&a 1", "~", "[", "]",
     "{", "}", "\t", "x" * 1100, "!!python/object:os.system", "'", "1" * 5000]
)  # fmt: skip


@st.composite
def yaml_texts(draw: st.DrawFn) -> str:
    """A YAML-ish document: nested block and flow collections, anchors and aliases."""
    lines: list[str] = []
    for _ in range(draw(st.integers(1, 12))):
        indent = draw(st.sampled_from(["", "  ", "\t", "    ", " \t"]))
        anchor = draw(st.sampled_from(["", "&a ", "&b ", "*a", "*b"]))
        flow = "[" * draw(st.integers(0, 3))
        lines.append(f"{indent}{draw(KEYS)}: {anchor}{flow}{draw(SCALARS)}")
    return "\n".join(lines) + draw(st.sampled_from(["", "\n", "[" * 200, "]" * 5]))


@st.composite
def json_texts(draw: st.DrawFn) -> str:
    """A JSON-ish document: objects with repeated keys, constants, deep brackets."""
    depth = draw(st.sampled_from([1, 5, readers.MAX_DEPTH, readers.MAX_DEPTH + 1, 3000]))
    pairs = ", ".join(
        f'"{draw(KEYS)}": {draw(st.sampled_from(["1", "NaN", "-Infinity", "[]", "{}", "x"]))}'
        for _ in range(draw(st.integers(0, 4)))
    )
    return "[" * depth + "{" + pairs + "}" + "]" * draw(st.sampled_from([depth, depth - 1, 0]))


def _depth(value: object) -> int:
    deepest, stack = 0, [(value, 1)]
    while stack:
        item, depth = stack.pop()
        if isinstance(item, dict | list):
            deepest = max(deepest, depth)
            children = item.values() if isinstance(item, dict) else item
            stack.extend((child, depth + 1) for child in children)
    return deepest


def _check_bounded(value: object) -> None:
    assert _depth(value) <= readers.MAX_DEPTH
    stack = [value]
    while stack:
        item = stack.pop()
        if isinstance(item, str):
            assert len(item) <= yamlio.MAX_STRING_CHARS
        elif isinstance(item, dict):
            folded = [k.casefold() for k in item if isinstance(k, str)]
            assert len(folded) == len(set(folded))  # no key repeated but for case
            stack.extend([*item.keys(), *item.values()])
        elif isinstance(item, list):
            stack.extend(item)


def _load(text: str, source: str) -> None:
    try:
        value = yamlio.load_text(text, source)
    except readers.InputFileError as err:
        assert str(err).startswith(source) and "\n" not in str(err)
        assert len(str(err)) < 600
    else:
        _check_bounded(value)


@FUZZ
@given(text=st.one_of(yaml_texts(), json_texts(), st.text(max_size=200)))
def test_yamlio_returns_a_bounded_value_or_one_line(text: str) -> None:
    for source in ("doc.yaml", "doc.json"):
        _load(text, source)


@FUZZ
@given(text=json_texts())
def test_parse_json_is_strict_and_shallow_or_one_line(text: str) -> None:
    try:
        value = readers.parse_json(text, "m.json")
    except readers.InputFileError as err:
        assert str(err).startswith("m.json: ") and "\n" not in str(err)
    else:
        assert _depth(value) <= readers.MAX_DEPTH
        assert "NaN" not in repr(value) and "inf" not in repr(value)


@FUZZ
@given(data=st.binary(max_size=3000), limit=st.sampled_from([10, 1000, 100_000]))
def test_files_of_any_bytes_read_bounded(data: bytes, limit: int, tmp_path: Path) -> None:
    path = tmp_path / "in.csv.gz"
    path.write_bytes(data)
    try:
        text = readers.read_text(path, "a file", limit)
    except readers.InputFileError as err:
        assert str(err).startswith(f"{path}: ") and "\n" not in str(err)
    else:
        assert len(data) <= limit and text == data.decode("utf-8")
    try:
        tables.table(path, "a table")
    except readers.InputFileError as err:
        assert str(err).startswith(f"{path}") and "\n" not in str(err)


@FUZZ
@given(value=st.recursive(st.text(max_size=2000), lambda c: st.lists(c, max_size=5), max_leaves=20))
def test_quote_is_always_short(value: object) -> None:
    assert len(readers.quote(value)) <= readers.QUOTE_CHARS
