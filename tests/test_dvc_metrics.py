"""Metrics a person can read: the DVC metrics files are the headlines, a handful of keys.

The paper's headline (stage report) and the headlines of the stages a targeted experiment
ends at (detect, makespan: tests/test_headline_metrics.py); every other metrics JSON is
declared as an output, so `dvc metrics show` and `dvc exp show` list the headline numbers
and not thousands of columns.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest
import yaml

from preempt.paths import PROJECT_ROOT
from preempt.report.rows import HEADLINE

pytestmark = pytest.mark.slow  # integration: `dvc metrics show` on the project


def _paths(entries: list[Any]) -> list[str]:
    return [e if isinstance(e, str) else next(iter(e)) for e in entries]


def _declared(kind: str) -> list[str]:
    """Every path that a stage of dvc.yaml declares under `kind` (foreach bodies included)."""
    stages = yaml.safe_load((PROJECT_ROOT / "dvc.yaml").read_text())["stages"]
    found = []
    for stage in stages.values():
        body = stage.get("do", stage)
        found += _paths(body.get(kind) or [])
    return found


def test_the_headlines_are_the_only_metrics_files() -> None:
    assert sorted(_declared("metrics")) == [
        "metrics/detect_headline.json",
        "metrics/makespan_headline.json",
        "paper_figures/headline.json",
    ]
    outs = _declared("outs")
    for path in ("paper_figures/metrics.json", "metrics/train.json", "metrics/detect.json"):
        assert path in outs  # still tracked, as outputs


def test_metrics_show_is_one_row_per_headline() -> None:
    """The header and one row per headline file, each short key one column: wider than one
    terminal row (`dvc exp show --only-changed` is the narrow view of an experiment)."""
    dvc = Path(sys.executable).with_name("dvc")
    shown = subprocess.run(
        [str(dvc), "metrics", "show"],
        cwd=PROJECT_ROOT,
        capture_output=True,
        text=True,
        check=True,
        timeout=120,
    ).stdout.splitlines()
    assert len(shown) == 1 + 3, shown
    assert max(len(line) for line in shown) <= 200, shown
    assert set(HEADLINE) <= set(shown[0].split()[1:])
