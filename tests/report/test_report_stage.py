"""The report stage: a bad input is one line naming it (exit 2), not a traceback."""

from __future__ import annotations

from pathlib import Path

import pytest

from preempt import cli
from preempt.paths import PROJECT_ROOT


@pytest.mark.parametrize("twice", [False, True])
def test_a_bad_metrics_input_is_one_line(
    tmp_path: Path, caplog: pytest.LogCaptureFixture, twice: bool
) -> None:
    bad = tmp_path / "detect.json"
    bad.write_text("{}" if twice else "{not json")
    inputs = ["--input", f"detect={bad}"] * (2 if twice else 1)
    out = [f"--{k}={tmp_path / k}" for k in ("json", "md", "metrics", "headline")]
    params = ["--params", str(PROJECT_ROOT / "params.yaml")]
    assert cli.main(["report", *inputs, *params, *out]) == 2
    assert ("given twice" if twice else "cannot read metrics") in caplog.text
    assert not (tmp_path / "json").exists()
