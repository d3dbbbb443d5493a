"""Fixtures of the makespan tests: a plausible operating point and experiment statistics."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from preempt.makespan.params import PreemptiveParams, ReactiveParams


@pytest.fixture
def reactive_params() -> ReactiveParams:
    return ReactiveParams(p_success=0.498, mts_s=41.0, mtf_s=58.0)


@pytest.fixture
def preemptive_params() -> PreemptiveParams:
    return PreemptiveParams(
        p_tp=0.30,
        p_fn=0.05,
        p_tn=0.25,
        p_fp=0.05,
        p_ncs=0.15,
        p_ncf=0.20,
        mts_s=41.0,
        mtf_s=58.0,
        mtn_s=36.26,
    )


@pytest.fixture
def stats_file(tmp_path: Path) -> Path:
    """An experiment_stats.json with the keys the stage reads (written by the test)."""
    stats = {
        "training": {},
        "reactive": {
            "p_success": 0.498,
            "p_fail": 0.502,
            "mts_s": 41.0,
            "mtf_s": 58.0,
            "makespan_mean_s": 101.6,
        },
        "preemptive": {"makespan_mean_s": 83.4},
    }
    path = tmp_path / "experiment_stats.json"
    path.write_text(json.dumps(stats))
    return path
