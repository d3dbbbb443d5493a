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
"""

from __future__ import annotations

import csv
import math
import re
from dataclasses import dataclass
from datetime import datetime
from pathlib import Path

import numpy as np

from preempt.columns import FT_COLUMNS

N_FIELDS = 9
REACTIVE_DETECTOR = "-50"
PENDING_DETECTOR = "(-50.0, -50.0)"
#: The layout pyarrow's timestamp parser accepts (fromisoformat alone is more lenient).
_TIMESTAMP = re.compile(
    r"\d{4}-\d{2}-\d{2}[ T]\d{2}:\d{2}:\d{2}(\.\d{1,6})?(Z|[+-]([01]\d|2[0-3])(:?[0-5]\d)?)"
)
_FLOAT32_MAX = float(np.finfo(np.float32).max)
_LINE_BREAK = re.compile(r"\r\n|\r|\n")
#: At most this many problems are listed per file (then a count of the rest).
MAX_PROBLEMS_PER_FILE = 20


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


def _fast_parse(data: bytes, name: str) -> tuple[ParsedAttempt | None, str | None]:
    """pyarrow path: the parsed attempt, or None and the first fault found."""
    import pyarrow as pa
    import pyarrow.compute as pc
    import pyarrow.csv as pcsv

    if not data:
        return None, "empty file"
    if not data.endswith((b"\n", b"\r")):
        return None, "last line is not terminated"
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
    breaks = data.count(b"\n") + data.count(b"\r") - data.count(b"\r\n")
    if table.num_rows != breaks:  # a quoted field spans lines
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


def diagnose(data: bytes, name: str) -> list[Problem]:
    """Line-by-line check naming every fault (slow; run only on a file that failed)."""
    problems: list[Problem] = []

    def add(line: int, message: str) -> None:
        problems.append(Problem(name, line, message))

    if not data.strip():
        add(0, "empty file (fix: re-fetch the dataset)")
        return problems
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as err:
        add(0, f"not UTF-8 text ({err})")
        return problems
    lines = _LINE_BREAK.split(text)  # the line breaks pyarrow knows (not str.splitlines')
    if lines and lines[-1] == "":
        lines.pop()
    if not data.endswith((b"\n", b"\r")):
        add(len(lines), "last line is not terminated by a newline: the file looks truncated")
    first_label: tuple[int, int] | None = None
    previous_time: tuple[int, datetime] | None = None
    detector_formats: set[str] = set()
    for number, line in enumerate(lines, start=1):
        if not line.strip():
            add(number, "empty line")
            continue
        if line.count('"') % 2:
            add(number, "unbalanced double quote (truncated detector output?)")
            continue
        fields = next(csv.reader([line]))
        if len(fields) != N_FIELDS:
            add(number, f"{len(fields)} fields, expected {N_FIELDS} (truncated line?)")
            continue
        try:
            if _TIMESTAMP.fullmatch(fields[0]) is None:
                raise ValueError("not the dataset's timestamp layout")
            stamp = datetime.fromisoformat(fields[0])
            if previous_time is not None and stamp <= previous_time[1]:
                add(
                    number,
                    f"timestamp {fields[0]!r} is not after line {previous_time[0]}'s: out of order",
                )
            previous_time = (number, stamp)
        except ValueError:
            add(
                number,
                f"timestamp {fields[0]!r} is not ISO 8601 with a UTC offset "
                "(e.g. 2022-09-13 18:38:50.301504-07:00)",
            )
        for column, field in zip(FT_COLUMNS, fields[1:7], strict=True):
            try:
                value = _number(field)
            except ValueError:
                add(number, f"{column} {field!r} is not a number")
                continue
            if not math.isfinite(value):
                add(number, f"{column} is {field!r}: NaN or infinite")
            elif abs(value) > _FLOAT32_MAX:
                add(number, f"{column} {field!r} is out of float32 range")
        if fields[7] not in ("0", "1"):
            add(number, f"label {fields[7]!r} is not 0 or 1")
        else:
            label = int(fields[7])
            if first_label is None:
                first_label = (number, label)
            elif label != first_label[1]:
                add(number, f"label {label} differs from line {first_label[0]}'s {first_label[1]}")
        detector = fields[8]
        if detector == REACTIVE_DETECTOR:
            detector_formats.add("reactive")
        elif detector == PENDING_DETECTOR or _parse_probability_pair(detector):
            detector_formats.add("preemptive")
        else:
            add(
                number,
                f"detector output {detector!r} is neither -50, (-50.0, -50.0) nor "
                "[P(success), P(failure)] with probabilities in [0, 1]",
            )
    if len(detector_formats) > 1:
        add(0, "mixes the reactive (-50) and preemptive (quoted) detector formats")
    return sorted(problems, key=lambda p: p.line)


def parse_bytes(data: bytes, name: str) -> tuple[ParsedAttempt | None, list[Problem]]:
    """Parse one attempt file's bytes: (attempt, []) or (None, every problem found)."""
    parsed, fault = _fast_parse(data, name)
    if parsed is not None:
        return parsed, []
    problems = diagnose(data, name)
    if not problems:  # the fast path saw something the diagnosis does not name
        problems = [Problem(name, 0, str(fault))]
    if len(problems) > MAX_PROBLEMS_PER_FILE:
        rest = len(problems) - MAX_PROBLEMS_PER_FILE
        problems = [*problems[:MAX_PROBLEMS_PER_FILE], Problem(name, 0, f"... {rest} more")]
    return None, problems


def parse_file(
    path: str | Path, name: str | None = None
) -> tuple[ParsedAttempt | None, list[Problem]]:
    """Read and parse one file; `name` (default: the path) is how problems name it."""
    path = Path(path)
    label = name if name is not None else str(path)
    try:
        data = path.read_bytes()
    except OSError as err:
        return None, [Problem(label, 0, f"cannot read: {err}")]
    return parse_bytes(data, label)


def csv_files(paths: list[Path]) -> list[Path]:
    """The CSV files named by `paths` (files as given, folders searched recursively)."""
    found: list[Path] = []
    for path in paths:
        if path.is_dir():
            found.extend(sorted(path.rglob("*.csv")))
        else:
            found.append(path)
    return found


def validate_paths(paths: list[Path]) -> tuple[int, list[Problem]]:
    """Check every CSV under `paths`: (number of files checked, problems)."""
    from tqdm import tqdm

    files = csv_files(paths)
    problems: list[Problem] = []
    for path in tqdm(files, desc="validate", unit="file", disable=len(files) < 50):
        if not path.exists():
            problems.append(Problem(str(path), 0, "no such file"))
            continue
        problems.extend(parse_file(path)[1])
    return len(files), problems
