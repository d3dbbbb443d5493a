"""The CSV format: parsing quirks of the real files and every fault the validator names."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from preempt import cli
from preempt.data.validate import _fast_parse, diagnose, parse_bytes

GOOD = (
    "2022-09-13 18:38:50.301504-07:00,0.6,0.5,-0.5,-0.05,0.09,0.068,1,-50\r\n"
    "2022-09-13 18:38:51-07:00,0.6,0.5,-0.5,-0.05,0.09,0.068,1,-50\r\n"
    "2022-09-13 18:38:51.020001-07:00,0.6,0.5,-2.5,-0.05,0.09,0.068,1,-50\r\n"
)
PREEMPTIVE = (
    '2022-09-13 18:38:50.301504-07:00,0.6,0.5,-0.5,-0.05,0.09,0.068,0,"(-50.0, -50.0)"\r\n'
    '2022-09-13 18:38:51-07:00,0.6,0.5,-0.5,-0.05,0.09,0.068,0,"[0.69, 0.31]"\r\n'
    "2022-09-13 18:38:51.02-07:00,0.6,0.5,-0.5,-0.05,0.09,0.068,0,"
    '"[4.415301373228431e-05, 0.9999558925628662]"\r\n'
)


def problems_of(text: str) -> list[str]:
    parsed, problems = parse_bytes(text.encode(), "f.csv")
    assert parsed is None, "a faulty file must not parse"
    return [str(p) for p in problems]


def test_reactive_file_with_mixed_timestamp_formats() -> None:
    parsed, problems = parse_bytes(GOOD.encode(), "f.csv")
    assert problems == [] and parsed is not None
    assert parsed.fmt == "reactive" and parsed.label == 1 and parsed.n_samples == 3
    # 18:38:50.301504-07:00 is 01:38:50.301504 UTC the next day; deltas in microseconds
    assert np.diff(parsed.time_us).tolist() == [698_496, 20_001]
    assert parsed.ft.dtype == np.float32 and parsed.ft[2, 2] == np.float32(-2.5)
    assert np.isnan(parsed.detector).all()


def test_lf_line_endings_parse_like_crlf() -> None:
    a, _ = parse_bytes(GOOD.encode(), "a")
    b, _ = parse_bytes(GOOD.replace("\r\n", "\n").encode(), "b")
    assert a is not None and b is not None
    assert np.array_equal(a.time_us, b.time_us) and np.array_equal(a.ft, b.ft)


def test_preemptive_detector_field() -> None:
    parsed, problems = parse_bytes(PREEMPTIVE.encode(), "p.csv")
    assert problems == [] and parsed is not None
    assert parsed.fmt == "preemptive" and parsed.label == 0
    assert np.isnan(parsed.detector[0]).all()
    np.testing.assert_allclose(parsed.detector[1], [0.69, 0.31], rtol=1e-6)
    np.testing.assert_allclose(parsed.detector[2], [4.415301373228431e-05, 0.99995589], rtol=1e-6)


def _replace_line(text: str, number: int, line: str) -> str:
    lines = text.splitlines(keepends=True)
    lines[number - 1] = line
    return "".join(lines)


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        (_replace_line(GOOD, 2, "2022-09-13 18:38:51-07:00,0.6,0.5\r\n"), "f.csv:2: 3 fields"),
        (GOOD.replace("-2.5", "abc"), "f.csv:3: F_z 'abc' is not a number"),
        (GOOD.replace("-2.5", "nan"), "f.csv:3: F_z is 'nan': NaN or infinite"),
        (
            GOOD.replace(
                "0.09,0.068,1,-50\r\n2022-09-13 18:38:51-",
                "inf,0.068,1,-50\r\n2022-09-13 18:38:51-",
            ),
            "f.csv:1: T_y is 'inf': NaN or infinite",
        ),
        (
            GOOD.replace("18:38:51-07:00", "18:38:5x-07:00"),
            "f.csv:2: timestamp '2022-09-13 18:38:5x-07:00' is not ISO 8601",
        ),
        (
            GOOD.replace("18:38:51-07:00", "18:38:51"),
            "f.csv:2: timestamp '2022-09-13 18:38:51' is not ISO 8601 with a UTC offset",
        ),
        (
            GOOD.replace("18:38:51.020001", "18:38:50.020001"),
            "f.csv:3: timestamp '2022-09-13 18:38:50.020001-07:00' is not after line 2's: "
            "out of order",
        ),
        ("", "f.csv:0: empty file"),
        (GOOD[:-10], "f.csv:3: last line is not terminated by a newline: the file looks truncated"),
        (
            GOOD[: GOOD.index("\r\n", 80) - 30] + "\r\n" + GOOD[GOOD.index("\r\n", 80) + 2 :],
            "f.csv:2:",
        ),
        (
            GOOD.replace(",1,-50\r\n2022-09-13 18:38:51-", ",2,-50\r\n2022-09-13 18:38:51-"),
            "f.csv:1: label '2' is not 0 or 1",
        ),
        (
            _replace_line(GOOD, 3, GOOD.splitlines(keepends=True)[2].replace(",1,-50", ",0,-50")),
            "f.csv:3: label 0 differs from line 1's 1",
        ),
        (
            PREEMPTIVE.replace("[0.69, 0.31]", "[0.69; 0.31]"),
            "f.csv:2: detector output '[0.69; 0.31]' is neither",
        ),
        (
            PREEMPTIVE.replace("[0.69, 0.31]", "[0.69, 1.31]"),
            "f.csv:2: detector output '[0.69, 1.31]' is neither",
        ),
        (
            PREEMPTIVE.replace('"(-50.0, -50.0)"', "-50"),
            "f.csv:0: mixes the reactive (-50) and preemptive",
        ),
        (_replace_line(GOOD, 2, "\r\n"), "f.csv:2: empty line"),
    ],
)
def test_each_fault_is_named_with_file_and_line(text: str, expected: str) -> None:
    found = problems_of(text)
    assert any(p.startswith(expected) for p in found), found


def test_every_faulty_line_is_listed() -> None:
    text = GOOD.replace("0.6,0.5", "x,0.5")  # three lines with a non-numeric F_x
    found = problems_of(text)
    assert [p.split(":")[1] for p in found] == ["1", "2", "3"]


def test_validate_command_exit_status_and_output(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    (tmp_path / "ok.csv").write_text(GOOD)
    assert cli.main(["validate", str(tmp_path)]) == 0
    (tmp_path / "sub").mkdir()
    bad = tmp_path / "sub" / "bad.csv"
    bad.write_text(GOOD.replace("-2.5", "nan"))
    capsys.readouterr()
    assert cli.main(["validate", str(tmp_path / "ok.csv"), str(tmp_path / "sub")]) == 1
    assert f"{bad}:3: F_z is 'nan': NaN or infinite" in capsys.readouterr().out


def test_synthetic_files_have_the_real_quirks(synthetic) -> None:  # type: ignore[no-untyped-def]
    files = sorted(synthetic.tree.rglob("*.csv"))
    assert len(files) == sum(len(v) for v in synthetic.attempts.values())
    data = b"".join(f.read_bytes() for f in files)
    assert data.count(b"\r\n") == data.count(b"\n")  # CRLF throughout
    assert b'"(-50.0, -50.0)"' in data and b',"[0.' in data and b",-50\r\n" in data
    stamps = [line.split(b",")[0] for line in data.splitlines()]
    assert sum(b"." not in s for s in stamps) >= len(files)  # rows without a fraction
    formats = {parse_bytes(f.read_bytes(), f.name)[0].fmt for f in files}  # type: ignore[union-attr]
    assert formats == {"reactive", "preemptive"}


EDITS = st.lists(
    st.tuples(
        st.sampled_from(["replace", "insert", "delete"]),
        st.floats(min_value=0.0, max_value=0.999),
        st.sampled_from(list(b'0123456789.,-+:eE []()"naif \r\nxTZ_\t')),
    ),
    min_size=1,
    max_size=2,
)


@settings(max_examples=400, deadline=None)
@given(base=st.sampled_from([GOOD, PREEMPTIVE]), edits=EDITS)
def test_fast_and_line_by_line_checks_agree(base: str, edits: list) -> None:
    """Corrupted files: the fast path accepts one iff the line-by-line diagnosis finds nothing.

    This is what makes `preprocess` (fast path) and `validate` refuse the same files.
    """
    data = bytearray(base.encode())
    for op, where, byte in edits:
        pos = int(where * len(data))
        if op == "replace":
            data[pos] = byte
        elif op == "insert":
            data.insert(pos, byte)
        else:
            del data[pos]
    parsed, _ = _fast_parse(bytes(data), "f.csv")
    diagnosed = diagnose(bytes(data), "f.csv")
    assert (parsed is not None) == (diagnosed == []), (bytes(data), diagnosed)


def test_value_beyond_float32_is_refused() -> None:
    assert problems_of(GOOD.replace("-2.5", "1e50")) == [
        "f.csv:3: F_z '1e50' is out of float32 range"
    ]
