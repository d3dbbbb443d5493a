"""`preempt validate --no-progress`: the bar it hides is real (shown from 50 files on)."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from preempt import cli
from preempt.paths import PROJECT_ROOT

#: a valid attempt CSV the suite already runs (docs/formats.md)
EXAMPLE = next((PROJECT_ROOT / "examples" / "attempts" / "my-training").glob("*.csv"))
#: as many files as the bar needs before it shows (`preempt.data.validate.validate_paths`)
N_FILES = 50


def test_no_progress_hides_the_bar(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    for k in range(N_FILES):
        shutil.copyfile(EXAMPLE, tmp_path / f"attempt_{k:02d}.csv")
    assert cli.main(["validate", str(tmp_path)]) == 0
    shown = capsys.readouterr()
    assert f"{N_FILES}/{N_FILES}" in shown.err and "file/s" in shown.err
    assert cli.main(["validate", str(tmp_path), "--no-progress"]) == 0
    hidden = capsys.readouterr()
    assert f"{N_FILES}/{N_FILES}" not in hidden.err and "file/s" not in hidden.err
    assert shown.out == hidden.out == ""  # nothing to report either way
