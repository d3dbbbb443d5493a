"""The `makespan` stage runs inside `dvc repro` (in a throw-away copy of the project)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from pipeline_copy import copy_project, run_dvc

from preempt.report.makespan import fragment


@pytest.mark.slow
def test_dvc_repro_makespan(tmp_path: Path, stats_file: Path) -> None:
    repo = copy_project(tmp_path / "project")
    (repo / "metrics").mkdir(exist_ok=True)
    (repo / "metrics" / "experiment_stats.json").write_text(stats_file.read_text())
    result = run_dvc(repo, "repro", "--single-item", "makespan", timeout=300)
    assert result.returncode == 0, result.stdout + result.stderr
    metrics = json.loads((repo / "metrics" / "makespan.json").read_text())
    rows = {r.id for r in fragment({"makespan": metrics}, {}).rows}
    assert "eq9_error_pct" in rows
    assert not (repo / "metrics/results/makespan.json").exists()
    assert metrics["reactive"]["measured_s"] == 101.6
    again = run_dvc(repo, "status", "makespan", timeout=120)
    assert "up to date" in again.stdout, again.stdout
