"""Read a YAML or JSON document with numbers and booleans as a person means them.

`yaml.safe_load` follows YAML 1.1: `1e308`, `1e-15` and JSON's `5e-1` (no dot, or no
signed exponent) load as *strings*, `yes`/`off` as booleans, `017` as the octal 15 and
`1:30` as 90. `Loader` resolves plain scalars by the YAML 1.2 core schema instead:

- null: `~`, `null`, `Null`, `NULL`, empty;
- booleans: only `true`/`false` (also `True`, `TRUE`, `False`, `FALSE`);
- integers: decimal `[-+]?[0-9]+` (`017` is 17), `0o17`, `0x1F`;
- floats: `[-+]?(.N | N[.N])([eE][-+]?N)?` (so `1e308`, `5e-1`, `1.`), `.inf`, `-.inf`,
  `.nan`;
- everything else, dates included, is a string.

`load_text` reads JSON with `json` (exact, fast, tabs allowed; strict: no `NaN` or
`Infinity`) when the text is a JSON document, and YAML through `Loader` otherwise. Quoted
scalars stay strings in both, so a caller that wants a boolean can tell `false` from
`"false"`.

Bounded (`preempt.readers`): `load_file` reads only a regular file of at most
`MAX_BYTES`; YAML's nesting and alias expansion are counted on the parser's events
before anything is built (a "billion laughs" file is refused); JSON's nesting is capped.
A key given twice in one mapping is refused, and so are two keys that differ only in
case (`tp` and `TP`: the readers of counts match outcome names without case, so one would
silently replace the other).
"""

from __future__ import annotations

import json
import re
from pathlib import Path
from typing import Any

import yaml

from preempt import readers

#: the largest document `load_file` reads (counts files and retry graphs are small)
MAX_BYTES = 1024 * 1024
#: the longest string a document may hold (a name, a key): messages quote values whole
MAX_STRING_CHARS = 1000
#: a key that merges another mapping in (`<<: *base`): its keys may be overridden
_MERGE = "tag:yaml.org,2002:merge"

#: libyaml's parser where it is installed (the resolvers below are Python either way).
_Base: type[yaml.SafeLoader] = getattr(yaml, "CSafeLoader", yaml.SafeLoader)

_BOOL = "tag:yaml.org,2002:bool"
_INT = "tag:yaml.org,2002:int"
_FLOAT = "tag:yaml.org,2002:float"
#: YAML 1.1 resolvers this loader drops (the merge key `<<` and null are kept).
_DROPPED = {_BOOL, _INT, _FLOAT, "tag:yaml.org,2002:timestamp", "tag:yaml.org,2002:value"}

_BOOL_RE = re.compile(r"^(?:true|True|TRUE|false|False|FALSE)$")
_INT_RE = re.compile(r"^(?:[-+]?[0-9]+|0o[0-7]+|0x[0-9a-fA-F]+)$")
_FLOAT_RE = re.compile(
    r"^(?:[-+]?(?:\.[0-9]+|[0-9]+(?:\.[0-9]*)?)(?:[eE][-+]?[0-9]+)?"
    r"|[-+]?\.(?:inf|Inf|INF)|\.(?:nan|NaN|NAN))$"
)


class DocumentError(readers.InputFileError):
    """The text is not a YAML/JSON document; the message names the source and line."""


class Loader(_Base):  # type: ignore[misc,valid-type]
    """A safe loader whose plain scalars follow the YAML 1.2 core schema (module docstring)."""

    def construct_mapping(self, node: yaml.MappingNode, deep: bool = False) -> dict[Any, Any]:
        """The mapping, refused where a key repeats (exactly or but for case)."""
        seen: dict[str, str] = {}
        for key_node, _ in node.value:
            if key_node.tag == _MERGE or not isinstance(key_node, yaml.ScalarNode):
                continue
            folded = key_node.value.casefold()
            if folded in seen:
                raise yaml.constructor.ConstructorError(
                    None,
                    None,
                    f"the key {readers.quote(key_node.value)} repeats "
                    f"{readers.quote(seen[folded])} (keys are matched without case); keep one",
                    key_node.start_mark,
                )
            seen[folded] = key_node.value
        return super().construct_mapping(node, deep)


def _construct_int(loader: yaml.BaseLoader, node: yaml.ScalarNode) -> int:
    text = str(loader.construct_scalar(node))
    if text.startswith(("0o", "0x")):
        return int(text[2:], 8 if text[1] == "o" else 16)
    return int(text)


def _construct_float(loader: yaml.BaseLoader, node: yaml.ScalarNode) -> float:
    text = str(loader.construct_scalar(node)).lower()
    if text.endswith(("inf", "nan")):
        return float(text.replace(".", ""))
    return float(text)


Loader.yaml_implicit_resolvers = {
    first: [(tag, rx) for tag, rx in resolvers if tag not in _DROPPED]
    for first, resolvers in _Base.yaml_implicit_resolvers.items()
}
Loader.add_implicit_resolver(_BOOL, _BOOL_RE, list("tTfF"))
# Integers before floats: the core float pattern also matches "17".
Loader.add_implicit_resolver(_INT, _INT_RE, list("-+0123456789"))
Loader.add_implicit_resolver(_FLOAT, _FLOAT_RE, list("-+.0123456789"))
Loader.add_constructor(_INT, _construct_int)
Loader.add_constructor(_FLOAT, _construct_float)


def _looks_like_json(text: str) -> bool:
    return text.lstrip()[:1] in ("{", "[")


def _unique_pairs(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    """A JSON object's pairs as a dict, refused where a key repeats (exactly or but for case)."""
    seen: dict[str, str] = {}
    for key, _ in pairs:
        if key.casefold() in seen:
            raise ValueError(
                f"the key {readers.quote(key)} repeats {readers.quote(seen[key.casefold()])} "
                "(keys are matched without case); keep one"
            )
        seen[key.casefold()] = key
    return dict(pairs)


def _tab_line(text: str, last: int) -> int | None:
    """The first line (1-based) up to `last` whose indentation holds a tab, if any."""
    for number, line in enumerate(text.splitlines()[:last], start=1):
        if "\t" in line[: len(line) - len(line.lstrip(" \t"))]:
            return number
    return None


def _one_line(err: yaml.YAMLError, text: str) -> str:
    """PyYAML's several-line message as one line: where, what, and while doing what."""
    mark = getattr(err, "problem_mark", None)
    syntax = isinstance(err, yaml.scanner.ScannerError | yaml.parser.ParserError)
    tab = _tab_line(text, mark.line + 1 if mark is not None else len(text)) if syntax else None
    if tab is not None:
        return f"line {tab}: a tab indents this line; YAML indents with spaces"
    where = f"line {mark.line + 1}, column {mark.column + 1}: " if mark is not None else ""
    problem = getattr(err, "problem", None) or str(err).splitlines()[0]
    context = getattr(err, "context", None)
    return f"{where}not valid YAML/JSON: {problem}" + (f" ({context})" if context else "")


def _load_json(text: str, source: str) -> Any:
    """JSON as `readers.parse_json` reads it, with duplicate keys refused without case."""
    try:
        value = json.loads(
            text, parse_constant=readers.refuse_constant, object_pairs_hook=_unique_pairs
        )
    except RecursionError:
        raise DocumentError(
            f"{source}: nested deeper than {readers.MAX_DEPTH} levels; flatten it"
        ) from None
    readers.check_depth(value, source)
    return value


def _short_strings(value: Any, source: str) -> Any:
    """`value`, refused if any string in it (key or value) is over MAX_STRING_CHARS."""
    stack = [value]
    while stack:
        item = stack.pop()
        if isinstance(item, str) and len(item) > MAX_STRING_CHARS:
            raise DocumentError(
                f"{source}: a string of {len(item)} characters ({readers.quote(item)}); "
                f"names and values have at most {MAX_STRING_CHARS}"
            )
        if isinstance(item, dict):
            stack.extend(item.keys())
            stack.extend(item.values())
        elif isinstance(item, list):
            stack.extend(item)
    return value


def load_text(text: str, source: str = "document") -> Any:
    """The document in `text` (JSON or YAML); `DocumentError` names `source` and the line."""
    try:
        if _looks_like_json(text):
            try:
                return _short_strings(_load_json(text, source), source)
            except json.JSONDecodeError as err:
                if source.lower().endswith(".json"):
                    raise DocumentError(
                        f"{source}: line {err.lineno}: not valid JSON: {err.msg}"
                    ) from None
                # Not JSON: YAML flow style (`{a: 1}`) is read below.
            except readers.InputFileError:
                raise
            except ValueError as err:  # NaN, a repeated key, an integer beyond the digit limit
                raise DocumentError(f"{source}: not readable: {err}") from None
        readers.check_yaml_events(text, source, Loader)
        return _short_strings(yaml.load(text, Loader=Loader), source)  # noqa: S506 (SafeLoader)
    except yaml.YAMLError as err:
        raise DocumentError(f"{source}: {_one_line(err, text)}") from None
    except (ValueError, RecursionError) as err:
        if isinstance(err, DocumentError):
            raise
        if isinstance(err, readers.InputFileError):
            raise DocumentError(str(err)) from None
        raise DocumentError(f"{source}: not readable: {readers.cut(str(err), 200)}") from None


def load_file(path: Path | str) -> Any:
    """The document in the regular file at `path` (at most `MAX_BYTES`); `DocumentError`
    on an unreadable file or invalid text."""
    try:
        text = readers.read_text(path, "a YAML or JSON document", MAX_BYTES)
    except readers.InputFileError as err:
        raise DocumentError(str(err)) from None
    return load_text(text, str(path))
