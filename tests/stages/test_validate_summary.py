"""What validate prints for the two mistakes a person makes most: a header row, and a file
with the wrong number of columns: each once, naming the fix or the lines affected."""

from __future__ import annotations

from pathlib import Path

import pytest

from preempt.cli import main
from preempt.data.validate import Problem
from preempt.stages.validate import HEADER_HINT, summarized

EXAMPLE = Path(__file__).parents[2] / "examples" / "attempts" / "my-training"


def _a_good_file() -> Path:
    return next(iter(sorted(EXAMPLE.glob("*.csv"))))


def _validate(capsys: pytest.CaptureFixture[str], *paths: Path) -> list[str]:
    assert main(["validate", *map(str, paths), "--no-progress"]) == 1
    return capsys.readouterr().out.splitlines()


def test_a_header_row_is_named_once(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    good = _a_good_file().read_text()
    path = tmp_path / "with_header.csv"
    path.write_text("Timestamp,F_x,F_y,F_z,T_x,T_y,T_z,Label,Detector\n" + good)
    assert _validate(capsys, path) == [f"{path}:1: {HEADER_HINT}"]


def test_a_wrong_column_count_is_listed_once_with_its_lines(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    rows = _a_good_file().read_text().splitlines()[:8]
    path = tmp_path / "eight_columns.csv"
    path.write_text("".join(row.rsplit(",", 1)[0] + "\n" for row in rows))
    out = _validate(capsys, path)
    assert out == [
        f"{path}:1: 8 fields, expected 9 (truncated line?); the same on 7 more lines (2-8)"
    ]


def test_different_faults_and_files_stay_apart() -> None:
    problems = [
        Problem("a.csv", 3, "label '7' is not 0 or 1"),
        Problem("a.csv", 5, "label '7' is not 0 or 1"),
        Problem("a.csv", 4, "F_x 'q' is not a number"),
        Problem("b.csv", 3, "label '7' is not 0 or 1"),
        Problem("b.csv", 0, "... 4 more"),
    ]
    assert summarized(problems) == [
        Problem("a.csv", 3, "label '7' is not 0 or 1; the same on line 5"),
        Problem("a.csv", 4, "F_x 'q' is not a number"),
        Problem("b.csv", 3, "label '7' is not 0 or 1"),
        Problem("b.csv", 0, "... 4 more"),
    ]


def test_one_bad_field_on_line_one_is_not_a_header() -> None:
    problems = [Problem("a.csv", 1, "F_x 'q' is not a number")]
    assert summarized(problems) == problems
