"""Check attempt CSVs (files, or folders searched recursively) against the dataset's
format; print `file:line: problem` for every fault and exit 1 if there is any.

Checks: column count, numbers (no NaN or infinity), ISO 8601 timestamps with offset in
increasing order, label 0/1 and constant within a file, detector output (-50,
"(-50.0, -50.0)" or "[P(success), P(failure)]"), empty or truncated files.

Limits (a malformed input is a problem, never a crash or unbounded memory): anything
but a regular file (a FIFO, a device, a link to one, a directory named .csv) is refused
unread; so is a file over --max-file-mb; a line over --max-line-bytes is a problem of
that line; at most --max-problems problems (itself capped) are listed per file, the rest
counted.

Example:
  preempt validate data/raw/Twist-Training my_attempts/new.csv
"""

from __future__ import annotations

import argparse
import logging
import sys
from pathlib import Path

from preempt.data.validate import (
    CSV_FIELD_LIMIT,
    MAX_FILE_MB,
    MAX_LINE_BYTES,
    MAX_PROBLEMS_PER_FILE,
    Limits,
    Problem,
    validate_paths,
)
from preempt.stages.arguments import integer, real

log = logging.getLogger(__name__)


#: the most problems --max-problems may list per file: each costs memory until printed
MAX_LISTED = 10_000
#: the largest --max-file-mb: a file is streamed, but its problems are kept per file
MAX_FILE_MB_LIMIT = 4096


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("paths", nargs="+", type=Path, help="CSV files or folders")
    parser.add_argument(
        "--max-line-bytes",
        type=integer(1, CSV_FIELD_LIMIT),
        default=MAX_LINE_BYTES,
        help=f"longest line accepted, in [1, {CSV_FIELD_LIMIT}] (default {MAX_LINE_BYTES})",
    )
    parser.add_argument(
        "--max-file-mb",
        type=real(0.0, MAX_FILE_MB_LIMIT, low_open=True),
        default=MAX_FILE_MB,
        help=f"largest file read, MiB, in (0, {MAX_FILE_MB_LIMIT}] (default {MAX_FILE_MB})",
    )
    parser.add_argument(
        "--max-problems",
        type=integer(1, MAX_LISTED),
        default=MAX_PROBLEMS_PER_FILE,
        help=f"problems listed per file, in [1, {MAX_LISTED}] (default {MAX_PROBLEMS_PER_FILE}; "
        "the rest are counted)",
    )
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")


def problem_line(problem: Problem) -> str:
    """`file:line: problem` as one printable line: a file name or message holding a newline
    (or another unprintable character, or bytes that are not UTF-8) is quoted with Python's
    escapes, so that it cannot fake lines of its own."""
    file, message = (t if t.isprintable() else ascii(t) for t in (problem.file, problem.message))
    return f"{file}:{problem.line}: {message}"


#: line 1 with at least this many field faults, one a name where a number belongs, is a header
HEADER_FAULTS = 3
HEADER_HINT = (
    "a header row? the dataset's CSVs have none: delete line 1 (its fields are names, "
    "not values; the columns are in docs/formats.md)"
)


def _is_header(line_one: list[Problem]) -> bool:
    """Line 1 faults in most fields, with text where a number belongs: a header row."""
    return len(line_one) >= HEADER_FAULTS and any(
        p.message.endswith("is not a number") for p in line_one
    )


def summarized(problems: list[Problem]) -> list[Problem]:
    """The problems as a person reads them: a header row named once instead of a fault per
    field, and a fault repeated verbatim on many lines (a wrong column count) listed once
    with the count and range of the lines it is on."""
    out: list[Problem] = []
    for file in dict.fromkeys(p.file for p in problems):
        mine = [p for p in problems if p.file == file]
        line_one = [p for p in mine if p.line == 1]
        if _is_header(line_one):
            mine = [Problem(file, 1, HEADER_HINT)] + [p for p in mine if p.line != 1]
        lines: dict[str, list[int]] = {}
        for p in mine:
            lines.setdefault(p.message, []).append(p.line)
        for message, at in lines.items():
            if len(at) == 1 or at[0] == 0:
                out.extend(Problem(file, line, message) for line in at)
                continue
            more = (
                f"; the same on line {at[1]}"
                if len(at) == 2
                else f"; the same on {len(at) - 1} more lines ({at[1]}-{at[-1]})"
            )
            out.append(Problem(file, at[0], message + more))
    return out


def run(args: argparse.Namespace) -> int:
    limits = Limits(args.max_line_bytes, args.max_file_mb, args.max_problems)
    n_files, problems = validate_paths(args.paths, limits, progress=not args.no_progress)
    if n_files == 0:
        log.error("no CSV files under %s", " ".join(map(str, args.paths)))
        return 1
    for problem in summarized(problems):
        sys.stdout.write(problem_line(problem) + "\n")
    bad = len({p.file for p in problems})
    if problems:
        log.error("%d of %d files have problems (%d found)", bad, n_files, len(problems))
        return 1
    log.info("%d files checked: all in the dataset's format", n_files)
    return 0
