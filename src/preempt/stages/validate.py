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


def run(args: argparse.Namespace) -> int:
    limits = Limits(args.max_line_bytes, args.max_file_mb, args.max_problems)
    n_files, problems = validate_paths(args.paths, limits, progress=not args.no_progress)
    if n_files == 0:
        log.error("no CSV files under %s", " ".join(map(str, args.paths)))
        return 1
    for problem in problems:
        sys.stdout.write(problem_line(problem) + "\n")
    bad = len({p.file for p in problems})
    if problems:
        log.error("%d of %d files have problems (%d listed)", bad, n_files, len(problems))
        return 1
    log.info("%d files checked: all in the dataset's format", n_files)
    return 0
