"""`preempt validate`'s own limits are bounded (issue 28): --max-problems cannot ask for
an unbounded list, and a file of junk lines lists at most that many problems."""

from __future__ import annotations

from pathlib import Path

import pytest

from preempt import cli
from preempt.paths import PROJECT_ROOT
from preempt.stages.validate import MAX_LISTED

EXAMPLE = next((PROJECT_ROOT / "examples" / "attempts" / "my-training").glob("*.csv"))


def _code(argv: list[str]) -> int:
    try:
        return cli.main(argv)
    except SystemExit as exc:
        return int(exc.code or 0)


@pytest.mark.parametrize(
    ("flag", "value"),
    [("--max-problems", "1000000000"), ("--max-problems", "0"), ("--max-file-mb", "nan"),
     ("--max-file-mb", "1e12"), ("--max-line-bytes", "1e9")],
)  # fmt: skip
def test_an_unbounded_limit_is_refused(
    flag: str, value: str, capsys: pytest.CaptureFixture[str]
) -> None:
    assert _code(["validate", str(EXAMPLE), flag, value]) == 2
    err = capsys.readouterr().err
    assert f"{flag}: {value!r} is not" in err and "Traceback" not in err


def test_junk_lines_list_at_most_max_problems(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bad = tmp_path / "junk.csv"
    first = EXAMPLE.read_text().splitlines()[0]
    bad.write_text(first + "\n" + "x\n" * (3 * 50))
    assert _code(["validate", str(bad), "--max-problems", "50", "--no-progress"]) == 1
    listed = capsys.readouterr().out.splitlines()  # 50 alike, printed once, then the count
    assert len(listed) == 2 and listed[0].endswith("; the same on 49 more lines (3-51)")
    assert listed[-1].endswith("... 100 more")


def test_the_cap_is_the_help_range(capsys: pytest.CaptureFixture[str]) -> None:
    assert _code(["validate", str(EXAMPLE), "--max-problems", str(MAX_LISTED + 1)]) == 2
    assert _code(["validate", str(EXAMPLE), "--max-problems", str(MAX_LISTED)]) == 0
