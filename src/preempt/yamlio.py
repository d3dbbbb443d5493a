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

`load_text` reads JSON with `json` (exact, fast, tabs allowed) when the text is a JSON
document, and YAML through `Loader` otherwise. Quoted scalars stay strings in both, so a
caller that wants a boolean can tell `false` from `"false"`.
"""

from __future__ import annotations

import json
import re
from pathlib import Path
from typing import Any

import yaml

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


class DocumentError(ValueError):
    """The text is not a YAML/JSON document; the message names the source and line."""


class Loader(_Base):  # type: ignore[misc,valid-type]
    """A safe loader whose plain scalars follow the YAML 1.2 core schema (module docstring)."""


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


def _one_line(err: yaml.YAMLError) -> str:
    """PyYAML's several-line message as one line: where, what, and while doing what."""
    mark = getattr(err, "problem_mark", None)
    where = f"line {mark.line + 1}, column {mark.column + 1}: " if mark is not None else ""
    problem = getattr(err, "problem", None) or str(err).splitlines()[0]
    context = getattr(err, "context", None)
    return f"{where}not valid YAML/JSON: {problem}" + (f" ({context})" if context else "")


def load_text(text: str, source: str = "document") -> Any:
    """The document in `text` (JSON or YAML); `DocumentError` names `source` and the line."""
    if _looks_like_json(text):
        try:
            return json.loads(text)
        except json.JSONDecodeError as err:
            if source.lower().endswith(".json"):
                raise DocumentError(
                    f"{source}: line {err.lineno}: not valid JSON: {err.msg}"
                ) from err
            # Not JSON: YAML flow style (`{a: 1}`) is read below.
        except ValueError as err:  # e.g. an integer literal beyond Python's digit limit
            raise DocumentError(f"{source}: not readable: {err}") from err
    try:
        return yaml.load(text, Loader=Loader)  # noqa: S506 (Loader is a SafeLoader)
    except yaml.YAMLError as err:
        raise DocumentError(f"{source}: {_one_line(err)}") from err
    except (ValueError, RecursionError) as err:
        raise DocumentError(f"{source}: not readable: {err}") from err


def load_file(path: Path | str) -> Any:
    """The document in the file at `path`; `DocumentError` on unreadable or invalid text."""
    try:
        text = Path(path).read_text()
    except (OSError, UnicodeDecodeError) as err:
        raise DocumentError(f"{path}: cannot read: {err}") from err
    return load_text(text, str(path))
