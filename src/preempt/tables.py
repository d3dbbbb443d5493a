"""Bounded reading of a user's CSV table (`preempt.readers` for the file, then pandas).

The header is read and checked first (at most `MAX_HEADER_BYTES`, `MAX_COLUMNS` names),
so a 100 000-column file is refused before pandas builds a column; pandas gets the open
regular file with `compression=None`, so `x.csv.gz` is read
as the bytes it holds, never inflated. Kept apart from `preempt.readers` so that reading
a YAML file does not import pandas.
"""

from __future__ import annotations

import csv
import io
from pathlib import Path
from typing import Any, BinaryIO

import pandas as pd

from preempt.readers import InputFileError, open_regular

#: the largest CSV table read (a scores file of `analysis.threshold.MAX_ROWS` rows)
MAX_TABLE_BYTES = 256 * 1024 * 1024
#: the longest header line of a CSV table, and the most columns it may name
MAX_HEADER_BYTES = 64 * 1024
MAX_COLUMNS = 1000


def header(handle: BinaryIO, path: Path, what: str) -> list[str]:
    """The first line of a CSV table as column names, bounded in bytes and columns; the
    handle is left at the start."""
    line = handle.readline(MAX_HEADER_BYTES + 1)
    handle.seek(0)
    try:
        text = line.decode("utf-8-sig")
    except UnicodeDecodeError as err:
        if err.start < len(line) - 4 or len(line) <= MAX_HEADER_BYTES:  # not a cut character
            raise InputFileError(
                f"{path}: line 1: not UTF-8 text; give {what} as plain CSV (a compressed "
                "file is not read)"
            ) from None
    if len(line) > MAX_HEADER_BYTES:
        raise InputFileError(
            f"{path}: line 1: the header is over {MAX_HEADER_BYTES} bytes; is it {what}?"
        )
    names = next(csv.reader([text]), [])
    if len(names) > MAX_COLUMNS:
        raise InputFileError(
            f"{path}: line 1: {len(names)} columns, over {MAX_COLUMNS}; is it {what}?"
        )
    return names


def table(
    path: Path | str, what: str, limit: int = MAX_TABLE_BYTES, **read_csv: Any
) -> pd.DataFrame:
    """A CSV table from a regular file (no compression, header bounded before any row is
    parsed); extra keyword arguments go to `pandas.read_csv`."""
    path = Path(path)
    with open_regular(path, what, limit) as handle:
        header(handle, path, what)
        try:
            text = io.TextIOWrapper(handle, encoding="utf-8-sig")
            return pd.read_csv(text, compression=None, **read_csv)
        except pd.errors.EmptyDataError:
            raise InputFileError(f"{path}: empty; {what} needs a header and rows") from None
        except (pd.errors.ParserError, UnicodeDecodeError, ValueError) as err:
            first = str(err).splitlines()[0] if str(err) else type(err).__name__
            raise InputFileError(f"{path}: not a readable CSV: {first[:200]}") from None
