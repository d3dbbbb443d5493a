"""The timings record: seconds out of every DVC output, into a table a person reads."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from preempt import timings
from preempt.cli import main


def test_a_record_reads_back_into_the_table(tmp_path: Path) -> None:
    timings.record(tmp_path / "crossfit@gru.json", "crossfit@gru", {"total": 336.4, "folds": [1]})
    timings.record(tmp_path / "zoo.json", "zoo", {"total": 65.0})
    written = json.loads((tmp_path / "zoo.json").read_text())
    assert written["host"]["cpus"] and written["finished"].endswith("+00:00")
    records = timings.load(tmp_path)
    assert [r["stage"] for r in records] == ["crossfit@gru", "zoo"]
    table = timings.markdown(records)
    assert table.startswith(timings.HEADER)
    assert "| `crossfit@gru` | 5 min 36 s |" in table and "| `zoo` | 1 min 05 s |" in table
    assert "In all: 6 min 41 s over 2 stage runs." in table


def test_a_file_that_is_no_record_is_named(tmp_path: Path) -> None:
    (tmp_path / "x.json").write_text('{"stage": "x", "seconds": {}}')
    with pytest.raises(ValueError, match=r"x\.json: not a timings record"):
        timings.load(tmp_path)


def test_the_tool_writes_the_table_and_refuses_a_missing_record(tmp_path: Path) -> None:
    timings.record(tmp_path / "rec" / "train.json", "train", {"total": 552.0})
    assert (
        main(["timings", "--record", str(tmp_path / "rec"), "--out", str(tmp_path / "t.md")]) == 0
    )
    assert "| `train` | 9 min 12 s |" in (tmp_path / "t.md").read_text()
    assert main(["timings", "--record", str(tmp_path / "no"), "--out", str(tmp_path / "u.md")]) == 2
    assert not (tmp_path / "u.md").exists()
