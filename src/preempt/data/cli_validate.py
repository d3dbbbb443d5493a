"""Check attempt CSVs (files, or folders searched recursively) against the dataset's
format; print `file:line: problem` for every fault and exit 1 if there is any.

Checks: column count, numbers (no NaN or infinity), ISO 8601 timestamps with offset in
increasing order, label 0/1 and constant within a file, detector output (-50,
"(-50.0, -50.0)" or "[P(success), P(failure)]"), empty or truncated files.
"""

from __future__ import annotations

import argparse
import logging
import sys
from pathlib import Path

log = logging.getLogger(__name__)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("paths", nargs="+", type=Path, help="CSV files or folders")


def run(args: argparse.Namespace) -> int:
    from preempt.data.validate import validate_paths

    n_files, problems = validate_paths(args.paths)
    if n_files == 0:
        log.error("no CSV files under %s", " ".join(map(str, args.paths)))
        return 1
    for problem in problems:
        sys.stdout.write(f"{problem}\n")
    bad = len({p.file for p in problems})
    if problems:
        log.error("%d of %d files have problems (%d listed)", bad, n_files, len(problems))
        return 1
    log.info("%d files checked: all in the dataset's format", n_files)
    return 0
