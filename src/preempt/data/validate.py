"""The dataset's CSV format: one shared parser and validator for `validate` and `preprocess`.

A file holds one attempt, no header, CRLF or LF line endings, nine fields a line:
`Timestamp,F_x,F_y,F_z,T_x,T_y,T_z,label,detector`. The timestamp is ISO 8601 with a UTC
offset (`2022-09-13 18:38:50.301504-07:00`; rows whose microseconds are zero lack the
fraction, because Python's `isoformat` drops it). The ninth field comes in two formats,
decided by the file's content, not its folder (168 of the reactive files use the second):

- *reactive*: `-50` on every line (no detector);
- *preemptive*: a quoted `"(-50.0, -50.0)"` before the live detector starts, then the live
  output `"[P(success), P(failure)]"`.

Why two paths: `parse_bytes` first reads a file with pyarrow (explicit column types,
vectorised checks), which is fast but reports at most one fault, without context. Only
when that fast path finds a fault does the line-by-line diagnosis run, which names every
faulty line; so a clean dataset parses at pyarrow speed, and a bad file gets
`file:line: problem` for each fault. Nothing is dropped: a faulty file is refused whole.

Why limits (`Limits`): a path named `.csv` may be anything. A FIFO or device (a link to
`/dev/zero`) is refused unread; a file over `max_file_mb` is refused by its size; a line
over `max_line_bytes` is a problem of its line; at most `max_problems` problems are kept
per file (the rest only counted). Only a regular file within the size limit is read, and
the diagnosis streams it line by line, so memory stays bounded by the limits, not by the
input.
"""

from __future__ import annotations

import csv
import io
import math
import os
import re
import stat
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from datetime import datetime
from pathlib import Path
from typing import BinaryIO

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc
import pyarrow.csv as pcsv
from tqdm import tqdm

from preempt.columns import FT_COLUMNS

N_FIELDS = 9
REACTIVE_DETECTOR = "-50"
PENDING_DETECTOR = "(-50.0, -50.0)"
#: The layout pyarrow's timestamp parser accepts (fromisoformat alone is more lenient).
_TIMESTAMP = re.compile(
    r"\d{4}-\d{2}-\d{2}[ T]\d{2}:\d{2}:\d{2}(\.\d{1,6})?(Z|[+-]([01]\d|2[0-3])(:?[0-5]\d)?)"
)
_FLOAT32_MAX = float(np.finfo(np.float32).max)
_LINE_BREAK = re.compile(rb"\r\n|\r|\n")  # the line breaks pyarrow knows
#: Default limits (the CLI flags of `preempt validate`). The real files' lines are under
#: 160 bytes and the largest file is 0.6 MB; the limits leave a wide margin for longer
#: recordings while keeping a check's memory bounded.
MAX_LINE_BYTES = 64 * 1024
MAX_FILE_MB = 64
#: At most this many problems are listed per file (then a count of the rest).
MAX_PROBLEMS_PER_FILE = 20
#: The csv module's field limit: no line may be longer, or `csv.reader` raises.
CSV_FIELD_LIMIT = csv.field_size_limit()
#: Bytes read (or scanned) at a time when streaming a file.
_CHUNK = 1 << 20
#: Field text shown in a problem is cut to this many characters.
_SHOWN = 80
_KINDS = {
    stat.S_IFDIR: "a directory",
    stat.S_IFIFO: "a FIFO",
    stat.S_IFCHR: "a character device",
    stat.S_IFBLK: "a block device",
    stat.S_IFSOCK: "a socket",
}


@dataclass(frozen=True)
class Limits:
    """What checking one file may cost, so that a malformed input is a problem, not a crash."""

    max_line_bytes: int = MAX_LINE_BYTES
    max_file_mb: float = MAX_FILE_MB
    max_problems: int = MAX_PROBLEMS_PER_FILE

    def __post_init__(self) -> None:
        if not 1 <= self.max_line_bytes <= CSV_FIELD_LIMIT:
            raise ValueError(f"max_line_bytes must be in 1..{CSV_FIELD_LIMIT}")
        if not self.max_file_mb > 0:
            raise ValueError("max_file_mb must be positive")
        if self.max_problems < 1:
            raise ValueError("max_problems must be at least 1")

    @property
    def max_file_bytes(self) -> int:
        return int(self.max_file_mb * 2**20)


DEFAULT_LIMITS = Limits()
#: How the line checks report a problem: `add(line, message)`.
_Add = Callable[[int, str], None]


@dataclass(frozen=True)
class Problem:
    """One fault of a file: `line` is 1-based (0 for the file as a whole)."""

    file: str
    line: int
    message: str

    def __str__(self) -> str:
        return f"{self.file}:{self.line}: {self.message}"


class ValidationError(ValueError):
    """A file (or several) is not in the dataset's format; `problems` lists every fault."""

    def __init__(self, problems: list[Problem]) -> None:
        self.problems = problems
        files = sorted({p.file for p in problems})
        shown = "\n".join(str(p) for p in problems[:50])
        more = f"\n... and {len(problems) - 50} more" if len(problems) > 50 else ""
        super().__init__(
            f"{len(files)} file(s) not in the dataset's CSV format:\n{shown}{more}\n"
            "fix: re-fetch the dataset (`preempt fetch`), which verifies every file against "
            "the checksum manifest, or repair the files named above"
        )


@dataclass(frozen=True, eq=False)
class ParsedAttempt:
    """The content of one attempt file, as arrays."""

    file: str
    #: (n,) int64 microseconds since the Unix epoch, UTC
    time_us: np.ndarray
    #: (n, 6) float32 F_x F_y F_z T_x T_y T_z
    ft: np.ndarray
    #: the file's label (1 = success)
    label: int
    #: (n, 2) float32 recorded P(success), P(failure); NaN where none
    detector: np.ndarray
    #: "reactive" (`-50`) or "preemptive" (quoted detector field)
    fmt: str

    @property
    def n_samples(self) -> int:
        return int(self.time_us.shape[0])


def _line_stats(data: bytes, chunk: int = _CHUNK) -> tuple[int, int]:
    """(line breaks, bytes in the longest line) of `data`; \\r\\n, \\r and \\n each break.

    One vectorised pass, `chunk` bytes at a time so that junk costs little memory.
    """
    view = np.frombuffer(data, dtype=np.uint8)
    n_breaks = longest = 0
    last, last_cr = -1, False  # the last break seen, and whether it was \\r
    for low in range(0, view.size, chunk):
        part = view[low : low + chunk]
        ends = np.flatnonzero((part == 0x0A) | (part == 0x0D)) + low
        if not ends.size:
            continue
        previous = np.concatenate(([last], ends[:-1]))
        previous_cr = np.concatenate(([last_cr], view[ends[:-1]] == 0x0D))
        crlf = (view[ends] == 0x0A) & previous_cr & (ends - previous == 1)
        n_breaks += ends.size - int(np.count_nonzero(crlf))
        longest = max(longest, int((ends - previous).max()) - 1)
        last, last_cr = int(ends[-1]), bool(view[ends[-1]] == 0x0D)
    return n_breaks, max(longest, view.size - last - 1)


def _fast_parse(
    data: bytes, name: str, max_line_bytes: int = MAX_LINE_BYTES
) -> tuple[ParsedAttempt | None, str | None]:
    """pyarrow path: the parsed attempt, or None and the first fault found."""
    if not data:
        return None, "empty file"
    if not data.endswith((b"\n", b"\r")):
        return None, "last line is not terminated"
    n_breaks, longest = _line_stats(data)
    if longest > max_line_bytes:
        return None, f"a line over {max_line_bytes} bytes"
    names = [f"c{i}" for i in range(N_FIELDS)]
    types = {"c0": pa.timestamp("us", tz="UTC"), "c7": pa.string(), "c8": pa.string()}
    types.update({f"c{i}": pa.float64() for i in range(1, 7)})
    try:
        table = pcsv.read_csv(
            pa.py_buffer(data),
            read_options=pcsv.ReadOptions(column_names=names, use_threads=False),
            parse_options=pcsv.ParseOptions(ignore_empty_lines=False),
            convert_options=pcsv.ConvertOptions(column_types=types, strings_can_be_null=False),
        )
    except (pa.ArrowInvalid, pa.ArrowTypeError) as err:
        return None, str(err)
    if table.num_rows == 0:
        return None, "empty file"
    if table.num_rows != n_breaks:  # a quoted field spans lines
        return None, "line breaks inside a field"
    columns = table.columns
    if any(col.null_count for col in columns):
        return None, "empty field"
    time_us = columns[0].cast(pa.int64()).to_numpy()
    ft64 = np.column_stack([columns[i].to_numpy() for i in range(1, 7)])
    label_col = columns[7].combine_chunks()
    ones = pc.equal(label_col, "1").to_numpy(zero_copy_only=False)
    zeros = pc.equal(label_col, "0").to_numpy(zero_copy_only=False)
    if not (np.abs(ft64) <= _FLOAT32_MAX).all():  # also catches NaN
        return None, "non-finite value"
    if not (ones.all() or zeros.all()):  # exactly "0" or "1", the same on every line
        return None, "bad label"
    if (np.diff(time_us) <= 0).any():
        return None, "timestamps out of order"
    det_col = columns[8].combine_chunks()
    detector = np.full((table.num_rows, 2), np.nan, dtype=np.float32)
    is_reactive = pc.equal(det_col, REACTIVE_DETECTOR)
    if pc.all(is_reactive).as_py():
        fmt = "reactive"
    else:
        fmt = "preemptive"
        live = pc.and_(pc.starts_with(det_col, "["), pc.ends_with(det_col, "]"))
        pending = pc.equal(det_col, PENDING_DETECTOR)
        if not pc.all(pc.or_(live, pending)).as_py():
            return None, "bad detector output"
        live_np = live.to_numpy(zero_copy_only=False)
        if live_np.any():
            inner = pc.utf8_slice_codeunits(det_col.filter(live), 1, -1)
            parts = pc.split_pattern(inner, ",")
            if not pc.all(pc.equal(pc.list_value_length(parts), 2)).as_py():
                return None, "bad detector output"
            try:
                values = pc.cast(pc.utf8_trim_whitespace(pc.list_flatten(parts)), pa.float64())
            except (pa.ArrowInvalid, pa.ArrowNotImplementedError):
                return None, "bad detector output"
            probs = values.to_numpy().reshape(-1, 2)
            if not (np.isfinite(probs).all() and (probs >= 0).all() and (probs <= 1).all()):
                return None, "bad detector output"
            detector[live_np] = probs
    parsed = ParsedAttempt(
        file=name,
        time_us=time_us,
        ft=ft64.astype(np.float32),
        label=int(ones[0]),
        detector=detector,
        fmt=fmt,
    )
    return parsed, None


def _number(text: str) -> float:
    """`float(text)`, minus what float() accepts but pyarrow does not (`1_0`, non-ASCII)."""
    if "_" in text or not text.isascii():
        raise ValueError(text)
    return float(text)


def _parse_probability_pair(field: str) -> bool:
    """Whether a live detector field `[p_s, p_f]` holds two probabilities."""
    if not (field.startswith("[") and field.endswith("]")):
        return False
    parts = field[1:-1].split(",")
    if len(parts) != 2:
        return False
    try:
        values = [_number(p) for p in parts]
    except ValueError:
        return False
    return all(math.isfinite(v) and 0.0 <= v <= 1.0 for v in values)


class _Problems:
    """One file's problems: every file-level one (line 0) and the first `limit` others.

    Why a cap while collecting: a file of junk has a fault on every line; keeping them all
    before cutting the list took memory proportional to the file. The rest are counted.
    """

    def __init__(self, name: str, limit: int) -> None:
        self.name = name
        self.limit = limit
        self.kept: list[Problem] = []
        self.n_lines = 0
        self.dropped = 0

    def add(self, line: int, message: str) -> None:
        if line and self.n_lines >= self.limit:
            self.dropped += 1
            return
        self.n_lines += line > 0
        self.kept.append(Problem(self.name, line, message))

    def result(self) -> list[Problem]:
        problems = sorted(self.kept, key=lambda p: p.line)
        if self.dropped:
            problems.append(Problem(self.name, 0, f"... {self.dropped} more"))
        return problems


@dataclass
class _FileState:
    """What the line-by-line check carries from one line to the next."""

    first_label: tuple[int, int] | None = None
    previous_time: tuple[int, datetime] | None = None
    detector_formats: set[str] = field(default_factory=set)


def _extend(line: bytearray, piece: bytes, overlong: bool, limit: int) -> bool:
    """Append `piece` to `line` unless that passes `limit` (then drop both): over it?"""
    if overlong or len(line) + len(piece) > limit:
        line.clear()
        return True
    line += piece
    return False


def _lines(
    stream: BinaryIO, max_line_bytes: int, chunk_bytes: int = _CHUNK
) -> Iterator[tuple[bytes | None, bool]]:
    """Each line of `stream` and whether a line break ends it; None for a line over
    `max_line_bytes`, whose bytes are skipped, never held (read `chunk_bytes` at a time)."""
    line = bytearray()
    overlong = False
    after_cr = False  # the previous chunk ended in \r: a leading \n completes that break
    while chunk := stream.read(chunk_bytes):
        pos = 1 if after_cr and chunk.startswith(b"\n") else 0
        for match in _LINE_BREAK.finditer(chunk, pos):
            overlong = _extend(line, chunk[pos : match.start()], overlong, max_line_bytes)
            yield (None if overlong else bytes(line)), True
            line.clear()
            overlong = False
            pos = match.end()
        overlong = _extend(line, chunk[pos:], overlong, max_line_bytes)
        after_cr = chunk.endswith(b"\r")
    if line or overlong:
        yield (None if overlong else bytes(line)), False


def _shown(text: str) -> str:
    """`repr(text)`, cut short: a problem never holds a runaway field."""
    if len(text) <= _SHOWN:
        return repr(text)
    return f"{text[:_SHOWN]!r}... ({len(text)} characters)"


def _check_timestamp(number: int, text: str, state: _FileState, add: _Add) -> None:
    try:
        if _TIMESTAMP.fullmatch(text) is None:
            raise ValueError("not the dataset's timestamp layout")
        stamp = datetime.fromisoformat(text)
    except ValueError:
        add(
            number,
            f"timestamp {_shown(text)} is not ISO 8601 with a UTC offset "
            "(e.g. 2022-09-13 18:38:50.301504-07:00)",
        )
        return
    if state.previous_time is not None and stamp <= state.previous_time[1]:
        add(
            number,
            f"timestamp {_shown(text)} is not after line {state.previous_time[0]}'s: out of order",
        )
    state.previous_time = (number, stamp)


def _check_forces(number: int, fields: list[str], add: _Add) -> None:
    for column, text in zip(FT_COLUMNS, fields, strict=True):
        try:
            value = _number(text)
        except ValueError:
            add(number, f"{column} {_shown(text)} is not a number")
            continue
        if not math.isfinite(value):
            add(number, f"{column} is {_shown(text)}: NaN or infinite")
        elif abs(value) > _FLOAT32_MAX:
            add(number, f"{column} {_shown(text)} is out of float32 range")


def _check_label(number: int, text: str, state: _FileState, add: _Add) -> None:
    if text not in ("0", "1"):
        add(number, f"label {_shown(text)} is not 0 or 1")
        return
    label = int(text)
    if state.first_label is None:
        state.first_label = (number, label)
    elif label != state.first_label[1]:
        add(
            number,
            f"label {label} differs from line {state.first_label[0]}'s {state.first_label[1]}",
        )


def _check_detector(number: int, text: str, state: _FileState, add: _Add) -> None:
    if text == REACTIVE_DETECTOR:
        state.detector_formats.add("reactive")
    elif text == PENDING_DETECTOR or _parse_probability_pair(text):
        state.detector_formats.add("preemptive")
    else:
        add(
            number,
            f"detector output {_shown(text)} is neither -50, (-50.0, -50.0) nor "
            "[P(success), P(failure)] with probabilities in [0, 1]",
        )


def _check_line(number: int, raw: bytes, state: _FileState, add: _Add) -> None:
    """Every fault of one line (its bytes, without the line break)."""
    try:
        line = raw.decode("utf-8")
    except UnicodeDecodeError as err:
        add(number, f"not UTF-8 text ({err})")
        return
    if not line.strip():
        add(number, "empty line")
        return
    if line.count('"') % 2:
        add(number, "unbalanced double quote (truncated detector output?)")
        return
    fields = next(csv.reader([line]))  # no line is longer than the csv module's field limit
    if len(fields) != N_FIELDS:
        add(number, f"{len(fields)} fields, expected {N_FIELDS} (truncated line?)")
        return
    _check_timestamp(number, fields[0], state, add)
    _check_forces(number, fields[1:7], add)
    _check_label(number, fields[7], state, add)
    _check_detector(number, fields[8], state, add)


def diagnose(source: bytes | BinaryIO, name: str, limits: Limits = DEFAULT_LIMITS) -> list[Problem]:
    """Line-by-line check naming every fault (slow; run only on a file that failed).

    `source` is the file's bytes or the open file. The lines are streamed (one held at a
    time) and at most `limits.max_problems` line problems kept, so a file of junk costs
    memory bounded by the limits.
    """
    stream = io.BytesIO(source) if isinstance(source, bytes) else source
    problems = _Problems(name, limits.max_problems)
    state = _FileState()
    blank = True  # nothing but whitespace so far
    for number, (raw, terminated) in enumerate(_lines(stream, limits.max_line_bytes), start=1):
        if not terminated:
            problems.add(
                number, "last line is not terminated by a newline: the file looks truncated"
            )
        if raw is None:
            blank = False
            problems.add(
                number,
                f"line over {limits.max_line_bytes} bytes: no field of the format is this "
                "long (limit: --max-line-bytes)",
            )
            continue
        blank = blank and not raw.strip()
        _check_line(number, raw, state, problems.add)
    if blank:
        return [Problem(name, 0, "empty file (fix: re-fetch the dataset)")]
    if len(state.detector_formats) > 1:
        problems.add(0, "mixes the reactive (-50) and preemptive (quoted) detector formats")
    return problems.result()


def parse_bytes(
    data: bytes, name: str, limits: Limits = DEFAULT_LIMITS
) -> tuple[ParsedAttempt | None, list[Problem]]:
    """Parse one attempt file's bytes: (attempt, []) or (None, the problems found)."""
    parsed, fault = _fast_parse(data, name, limits.max_line_bytes)
    if parsed is not None:
        return parsed, []
    problems = diagnose(data, name, limits)
    if not problems:  # the fast path saw something the diagnosis does not name
        problems = [Problem(name, 0, str(fault))]
    return None, problems


class _RefusedError(Exception):
    """A path that is not read at all (its message is the problem)."""


def _refusal(path: Path, mode: int) -> _RefusedError:
    kind = _KINDS.get(stat.S_IFMT(mode), "a special file")
    link = f" (a link to {path.resolve()})" if path.is_symlink() else ""
    return _RefusedError(f"{kind}{link}, not a regular file: refused unread")


def _too_big(what: str, limits: Limits) -> _RefusedError:
    return _RefusedError(
        f"{what}, over the {limits.max_file_mb:g} MiB limit (--max-file-mb): refused unread"
    )


def _open_regular(path: Path, limits: Limits) -> BinaryIO:
    """`path` opened for reading if it is a regular file within the size limit.

    Why stat before opening, and open non-blocking: reading a FIFO waits for ever and a
    device (a link to /dev/zero) never ends; fstat after opening catches a swap between.
    """
    mode = path.stat().st_mode
    if not stat.S_ISREG(mode):
        raise _refusal(path, mode)
    f = os.fdopen(os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0)), "rb")
    info = os.fstat(f.fileno())
    if stat.S_ISREG(info.st_mode) and info.st_size <= limits.max_file_bytes:
        return f
    f.close()
    if not stat.S_ISREG(info.st_mode):
        raise _refusal(path, info.st_mode)
    raise _too_big(f"{info.st_size / 2**20:.1f} MiB", limits)


def _parse_open(
    f: BinaryIO, name: str, limits: Limits
) -> tuple[ParsedAttempt | None, list[Problem]]:
    """Parse an open file, reading it whole only if its first chunk parses.

    Why the first chunk first: a large file of junk is then diagnosed streaming from disk
    and never held in memory. A file of one chunk or less (every real one) is read once.
    """
    data = f.read(_CHUNK)
    if len(data) == _CHUNK:  # more may follow
        cut = max(data.rfind(b"\n"), data.rfind(b"\r")) + 1
        head, fault = _fast_parse(data[:cut], name, limits.max_line_bytes)
        f.seek(0)
        if head is None:  # then the whole file fails too
            return None, diagnose(f, name, limits) or [Problem(name, 0, str(fault))]
        del head, data
        data = f.read(limits.max_file_bytes + 1)
    if len(data) > limits.max_file_bytes:
        raise _too_big("grew while read", limits)
    return parse_bytes(data, name, limits)


def parse_file(
    path: str | Path, name: str | None = None, limits: Limits = DEFAULT_LIMITS
) -> tuple[ParsedAttempt | None, list[Problem]]:
    """Read and parse one file; `name` (default: the path) is how problems name it."""
    path = Path(path)
    label = name if name is not None else str(path)
    try:
        with _open_regular(path, limits) as f:
            return _parse_open(f, label, limits)
    except _RefusedError as why:
        return None, [Problem(label, 0, str(why))]
    except OSError as err:
        return None, [Problem(label, 0, f"cannot read: {err}")]


def csv_files(paths: list[Path]) -> list[Path]:
    """The CSV files named by `paths` (files as given, folders searched recursively)."""
    found: list[Path] = []
    for path in paths:
        if path.is_dir():
            found.extend(sorted(path.rglob("*.csv")))
        else:
            found.append(path)
    return found


def validate_paths(
    paths: list[Path], limits: Limits = DEFAULT_LIMITS, progress: bool = True
) -> tuple[int, list[Problem]]:
    """Check every CSV under `paths`: (number of files checked, problems)."""
    files = csv_files(paths)
    problems: list[Problem] = []
    bar = tqdm(files, desc="validate", unit="file", disable=not progress or len(files) < 50)
    for path in bar:
        if not path.exists():
            problems.append(Problem(str(path), 0, "no such file"))
            continue
        problems.extend(parse_file(path, limits=limits)[1])
    return len(files), problems
