"""`dvc repro` on the real data (from the mirror) in a throw-away copy of the project.

The foundation's acceptance test: fetch -> preprocess -> experiment_stats -> report runs
through DVC, every results row gets a reproduced value, and a second `dvc repro` does
nothing. Skipped without the mirror; CI has it.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from pipeline_copy import copy_project, run_dvc

pytestmark = [pytest.mark.realdata, pytest.mark.slow]


@pytest.fixture(scope="module")
def repro(tmp_path_factory: pytest.TempPathFactory, mirror: Path) -> Path:
    repo = copy_project(tmp_path_factory.mktemp("project"))
    env = {"PREEMPT_DATA_MIRROR": str(mirror)}
    done = run_dvc(repo, "repro", "report", env=env)
    assert done.returncode == 0, done.stdout + done.stderr
    return repo


def test_every_row_reproduced(repro: Path) -> None:
    rows = json.loads((repro / "paper_figures/results.json").read_text())
    ids = {r["id"] for r in rows}
    assert {
        "training_failure_rate",
        "reactive_p_fail",
        "reactive_p_success",
        "reactive_mts_s",
        "reactive_mtf_s",
        "reactive_makespan_mean_s",
        "reactive_makespan_sd_s",
        "preemptive_makespan_mean_s",
        "preemptive_makespan_sd_s",
        "makespan_savings_pct",
        "kruskal_wallis_p",
        "eq9_reactive_predicted_s",
        "eq9_error_pct",
        "eq1_printed_vs_derived",
    } <= ids
    assert all(isinstance(r["reproduced"], int | float) for r in rows), rows
    stats = json.loads((repro / "metrics/experiment_stats.json").read_text())
    assert stats["reactive"]["episodes"] == 120 and stats["preemptive"]["episodes"] == 120
    assert stats["training"]["attempts"] == 250


def test_second_repro_does_nothing(repro: Path) -> None:
    status = run_dvc(repro, "status", "report")
    assert status.returncode == 0 and "up to date" in status.stdout.lower(), status.stdout
    again = run_dvc(repro, "repro", "report")
    assert again.returncode == 0
    assert "didn't change" in again.stdout or "up to date" in again.stdout, again.stdout
    assert "Running stage" not in again.stdout, again.stdout
