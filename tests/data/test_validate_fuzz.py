"""Fuzzing the CSV parser and validator: random rows never raise, only reported problems,
and no non-finite or out-of-range value is ever accepted."""

from __future__ import annotations

import io
import re

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from preempt.data import validate
from preempt.data.validate import Limits, diagnose, parse_bytes

VALID_ROW = [
    "2022-09-13 18:38:5{k}.301504-07:00",
    "0.6",
    "0.5",
    "-0.5",
    "-0.05",
    "0.09",
    "0.068",
    "1",
    '"[0.69, 0.31]"',
]
NON_FINITE = ["nan", "NaN", "-nan", "inf", "-inf", "Infinity", "1e400", "-1e39", "3.5e38"]
ODD_QUOTES = ['"', '""', '"a,b"', 'a"b', '"[0.5, 0.5]', '"(-50.0, -50.0)"', "(-50.0, -50.0)"]
PAIRS = ["[nan, 0.5]", "[0.5, inf]", "[1e400, 0]", "[0.5, 1.5]", "[-0.1, 0.5]", "[0.5]", "[]"]
#: fields of 60 kB to 200 kB (over the default line limit or near it)
HUGE = st.tuples(st.sampled_from(["0", "9", " ", "x", "0."]), st.integers(60_000, 200_000)).map(
    lambda t: t[0] * t[1] if t[0] != "0." else "0." + "0" * t[1] + "5"
)
FIELD = st.one_of(
    st.sampled_from(NON_FINITE + ODD_QUOTES + [f'"{p}"' for p in PAIRS] + ["-50", "0", ""]),
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.floats(width=32).map(str),
    st.text(max_size=30),
    st.binary(max_size=30).map(lambda b: b.decode("latin-1")),
    HUGE,
)


@st.composite
def files(draw: st.DrawFn) -> bytes:
    """A few rows: a valid row with some fields replaced, or raw bytes; random line ends."""
    n_rows = draw(st.integers(1, 5))
    rows = []
    for k in range(n_rows):
        if draw(st.integers(0, 19)) == 0:
            rows.append(draw(st.binary(max_size=100)))
            continue
        fields = [f.format(k=k) for f in VALID_ROW]
        for column in draw(st.lists(st.integers(0, 8), max_size=3)):
            fields[column] = draw(FIELD)
        text = ",".join(fields) if draw(st.integers(0, 19)) else ",".join(fields[:-1])
        rows.append(text.encode("utf-8", errors="surrogatepass"))
    ends = draw(st.lists(st.sampled_from([b"\r\n", b"\r\n", b"\n", b"\r", b""]), min_size=n_rows))
    return b"".join(row + end for row, end in zip(rows, ends, strict=False))


@settings(max_examples=200, deadline=None)
@given(data=files())
def test_random_rows_are_parsed_or_reported_never_raised(data: bytes) -> None:
    limits = Limits(max_problems=5)
    parsed, problems = parse_bytes(data, "f.csv", limits)
    if parsed is None:
        assert problems and all(p.file == "f.csv" and p.line >= 0 for p in problems)
        assert sum(p.line > 0 for p in problems) <= limits.max_problems
        assert all(len(p.message) < 1000 for p in problems)  # a field is never echoed whole
        return
    assert problems == [] and diagnose(data, "f.csv", limits) == []
    assert np.isfinite(parsed.ft).all()
    assert (np.diff(parsed.time_us) > 0).all() and parsed.label in (0, 1)
    live = ~np.isnan(parsed.detector)
    assert (live[:, 0] == live[:, 1]).all()
    assert ((parsed.detector[live] >= 0) & (parsed.detector[live] <= 1)).all()


@settings(max_examples=200, deadline=None)
@given(
    data=st.binary(max_size=200).map(lambda b: b.replace(b"a", b"\r").replace(b"b", b"\n")),
    chunk=st.integers(1, 8),
    max_line=st.integers(1, 40),
)
def test_streamed_lines_are_the_split_lines(data: bytes, chunk: int, max_line: int) -> None:
    """Whatever the chunk boundaries, the streamed lines are pyarrow's line split."""
    streamed = list(validate._lines(io.BytesIO(data), max_line, chunk))
    lines = re.split(rb"\r\n|\r|\n", data)
    expected = [(None if len(x) > max_line else x, True) for x in lines[:-1]]
    if lines[-1]:
        expected.append((None if len(lines[-1]) > max_line else lines[-1], False))
    assert streamed == expected
    assert validate._line_stats(data, chunk) == (len(lines) - 1, max(map(len, lines)))
