"""Bounded reading of the files a user hands to a command (YAML, JSON, CSV).

A hostile or mistaken input must cost a line of error, never a hang or the machine's
memory, so every user-supplied file is read here:

- only a regular file is opened for reading: a FIFO, a device or a folder is refused
  from `os.stat` (and again from `fstat` of a descriptor opened with `O_NONBLOCK`, so
  a FIFO swapped in between cannot block the open);
- at most a size cap of bytes is read, and nothing is decompressed because of a name
  (`preempt.tables` hands pandas an open file with `compression=None`);
- JSON is strict (`NaN`, `Infinity` refused; duplicate keys refused) and its nesting
  capped; YAML's nesting and alias expansion are counted on the parser's events, before
  any object is built, so a "billion laughs" file is refused at its few hundred bytes;
- every message quotes at most a short prefix of a value (`quote`).
"""

from __future__ import annotations

import contextlib
import json
import os
import reprlib
import stat
from collections.abc import Iterator
from pathlib import Path
from typing import Any, BinaryIO

import yaml

from preempt.errors import UserError

#: the largest YAML/JSON document read (a counts file, a retry graph, a metrics JSON)
MAX_DOCUMENT_BYTES = 32 * 1024 * 1024
#: the deepest nesting of lists and mappings a document may have
MAX_DEPTH = 100
#: the most nodes a YAML document may stand for once its aliases are expanded
MAX_EXPANDED_NODES = 1_000_000
#: characters of a value quoted in a message
QUOTE_CHARS = 40


class InputFileError(UserError, ValueError):
    """A user-supplied file that cannot be read safely (names the file and the fix)."""


def _repr(limit: int) -> reprlib.Repr:
    short = reprlib.Repr()
    short.maxlevel, short.maxstring, short.maxother, short.maxlong = 2, limit, limit, limit
    return short


def quote(value: Any, limit: int = QUOTE_CHARS) -> str:
    """`repr(value)` cut to `limit` characters (with `...`), safe to put in a message:
    `reprlib` looks at a few items of a container and the start of a string only."""
    return cut(_repr(limit).repr(value), limit)


def cut(text: str, limit: int = QUOTE_CHARS) -> str:
    """`text` cut to `limit` characters (with `...`)."""
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _kind(mode: int) -> str:
    if stat.S_ISDIR(mode):
        return "a folder"
    if stat.S_ISFIFO(mode):
        return "a FIFO (named pipe)"
    if stat.S_ISCHR(mode) or stat.S_ISBLK(mode):
        return "a device"
    if stat.S_ISSOCK(mode):
        return "a socket"
    return "not a regular file"


def _check_regular(path: Path, mode: int, what: str) -> None:
    if not stat.S_ISREG(mode):
        raise InputFileError(
            f"{path}: {_kind(mode)}, not a regular file; give {what} as a regular file"
        )


def _check_size(path: Path, size: int, limit: int, what: str) -> None:
    if size > limit:
        raise InputFileError(
            f"{path}: {size} bytes, over the {limit} bytes {what} may have; is it the right file?"
        )


@contextlib.contextmanager
def _os_errors(path: Path, what: str) -> Iterator[None]:
    """An `OSError` of the block as the one-line `InputFileError` naming `path`."""
    try:
        yield
    except FileNotFoundError:
        raise InputFileError(f"{path}: no such file; give the path of {what}") from None
    except OSError as err:
        raise InputFileError(f"{path}: cannot read {what}: {err.strerror}") from err


def require_regular(path: Path | str, what: str) -> None:
    """Refuse `path` unless it is a regular file (checked with `os.stat`, nothing opened):
    for a file another library will open, such as a Parquet table."""
    with _os_errors(Path(path), what):
        _check_regular(Path(path), os.stat(path).st_mode, what)


@contextlib.contextmanager
def open_regular(path: Path | str, what: str, limit: int) -> Iterator[BinaryIO]:
    """`path` opened for binary reading, refused unless a regular file of <= `limit` bytes."""
    path = Path(path)
    require_regular(path, what)
    with _os_errors(path, what):
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_NOCTTY", 0))
    try:
        info = os.fstat(fd)
        _check_regular(path, info.st_mode, what)
        _check_size(path, info.st_size, limit, what)
        handle = os.fdopen(fd, "rb")
    except BaseException:
        os.close(fd)
        raise
    with handle:
        yield handle


def read_bytes(path: Path | str, what: str, limit: int = MAX_DOCUMENT_BYTES) -> bytes:
    """The bytes of a regular file of at most `limit` bytes (a file growing past it: refused)."""
    with open_regular(path, what, limit) as handle, _os_errors(Path(path), what):
        data = handle.read(limit + 1)
    _check_size(Path(path), len(data), limit, what)
    return data


def read_text(path: Path | str, what: str, limit: int = MAX_DOCUMENT_BYTES) -> str:
    """The UTF-8 text of a regular file of at most `limit` bytes."""
    data = read_bytes(path, what, limit)
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as err:
        line = data[: err.start].count(b"\n") + 1
        raise InputFileError(
            f"{path}: line {line}: not UTF-8 text (byte {err.start}); give {what} as text "
            "(a compressed file is not read)"
        ) from None


# --- JSON ------------------------------------------------------------------------------


def refuse_constant(name: str) -> float:
    raise ValueError(f"{name} is not JSON (strict JSON has no NaN or infinity)")


def _pairs(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in pairs:
        if key in out:
            raise ValueError(f"key {quote(key)} appears twice in one object")
        out[key] = value
    return out


def check_depth(value: Any, source: str, limit: int = MAX_DEPTH) -> None:
    """Refuse a parsed document nested deeper than `limit` (walked without recursion)."""
    stack = [(value, 1)]
    while stack:
        item, depth = stack.pop()
        if isinstance(item, dict | list):
            if depth > limit:
                raise InputFileError(
                    f"{source}: nested deeper than {limit} levels; not a file preempt writes"
                )
            children = item.values() if isinstance(item, dict) else item
            stack.extend((child, depth + 1) for child in children)


def parse_json(text: str, source: str, limit_depth: int = MAX_DEPTH) -> Any:
    """Strict JSON (no NaN/Infinity, no duplicate keys), nesting capped; errors name `source`."""
    try:
        value = json.loads(text, parse_constant=refuse_constant, object_pairs_hook=_pairs)
    except json.JSONDecodeError as err:
        raise InputFileError(f"{source}: line {err.lineno}: not valid JSON: {err.msg}") from None
    except RecursionError:
        raise InputFileError(
            f"{source}: nested deeper than {limit_depth} levels; not a file preempt writes"
        ) from None
    except ValueError as err:  # NaN, a duplicate key, an integer beyond the digit limit
        raise InputFileError(f"{source}: not valid JSON: {err}") from None
    check_depth(value, source, limit_depth)
    return value


def load_json(path: Path | str, what: str, limit: int = MAX_DOCUMENT_BYTES) -> Any:
    """A strict JSON document from a regular file of at most `limit` bytes."""
    return parse_json(read_text(path, what, limit), str(path))


def load_json_object(path: Path | str, what: str, limit: int = MAX_DOCUMENT_BYTES) -> dict:
    """`load_json`, refused unless the document is an object."""
    value = load_json(path, what, limit)
    if not isinstance(value, dict):
        raise InputFileError(f"{path}: {what} must be a JSON object, not {type(value).__name__}")
    return value


# --- YAML ------------------------------------------------------------------------------


def check_yaml_events(text: str, source: str, loader: type) -> None:
    """Refuse a YAML text nested deeper than MAX_DEPTH or whose aliases expand beyond
    MAX_EXPANDED_NODES nodes, from the parser's events (no object is built)."""
    sizes: dict[str, int] = {}  # closed anchors: the nodes each stands for
    stack: list[tuple[str | None, int]] = []  # open collections: anchor, nodes so far
    for event in yaml.parse(text, Loader=loader):
        if isinstance(event, yaml.CollectionStartEvent):
            stack.append((event.anchor, 1))
            if len(stack) > MAX_DEPTH:
                raise _yaml_error(source, event, f"nested deeper than {MAX_DEPTH} levels")
            continue
        if isinstance(event, yaml.CollectionEndEvent):
            anchor, size = stack.pop()
            if anchor is not None:
                sizes[anchor] = size
        elif isinstance(event, yaml.ScalarEvent):
            size = 1
            if event.anchor is not None:
                sizes[event.anchor] = 1
        elif isinstance(event, yaml.AliasEvent):
            if any(anchor == event.anchor for anchor, _ in stack):
                raise _yaml_error(
                    source, event, f"the alias *{event.anchor} refers to a value holding it"
                )
            size = sizes.get(event.anchor, 1)  # an unknown anchor: the composer says so
        else:
            continue
        if stack:
            stack[-1] = (stack[-1][0], stack[-1][1] + size)
            size = stack[-1][1]
        if size > MAX_EXPANDED_NODES:
            raise _yaml_error(
                source,
                event,
                f"its aliases expand to over {MAX_EXPANDED_NODES} values (an alias bomb?); "
                "write the values out",
            )


def _yaml_error(source: str, event: yaml.Event, problem: str) -> InputFileError:
    mark = event.start_mark
    where = f"line {mark.line + 1}: " if mark is not None else ""
    return InputFileError(f"{source}: {where}{problem}")
