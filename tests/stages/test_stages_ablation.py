"""`preempt ablation`'s sweep command line: the train stage's Hydra app over arms x seeds."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest
import yaml

from preempt import cli
from preempt.paths import PROJECT_ROOT
from preempt.stages.ablation import pinned_overrides, sweep_command


def _params() -> dict:
    return yaml.safe_load((PROJECT_ROOT / "params.yaml").read_text())


def test_the_sweep_runs_the_train_module_over_arms_and_seeds(tmp_path: Path) -> None:
    ablation = {**_params()["ablation"], "arms": ["a", "b"], "seeds": [0, 2], "n_jobs": 1}
    cmd = sweep_command(ablation, tmp_path / "store", tmp_path / "runs", ["x=1"])
    assert cmd[:4] == [sys.executable, "-m", "preempt.stages.train", "-m"]
    assert "+ablation/arm=a,b" in cmd and "seed=0,2" in cmd
    assert f"+store={(tmp_path / 'store').resolve()}" in cmd
    assert f"hydra.sweep.dir={(tmp_path / 'runs').resolve()}" in cmd
    assert f"train.threads={ablation['threads']}" in cmd and cmd[-1] == "x=1"
    assert not any(c.startswith("hydra/launcher") for c in cmd)
    parallel = sweep_command({**ablation, "n_jobs": 3}, tmp_path, tmp_path)
    assert parallel[-2:] == ["hydra/launcher=joblib_local", "hydra.launcher.n_jobs=3"]
    with pytest.raises(ValueError, match="must not be empty"):
        sweep_command({**ablation, "seeds": []}, tmp_path, tmp_path)


def test_the_jobs_get_the_runs_detect_and_timing_params() -> None:
    params = _params()
    params["detect"]["start"] = "first contact"
    pinned = pinned_overrides(params)
    assert f"detect.threshold={params['detect']['threshold']!r}" in pinned
    assert 'detect.start="first contact"' in pinned  # strings quoted for Hydra
    assert f"data.window={params['data']['window']}" in pinned
    assert not any(p.startswith("ablation.arms=") for p in pinned)  # lists left out


def test_every_path_is_required(tmp_path: Path) -> None:
    argv = ["ablation", "--params", str(PROJECT_ROOT / "params.yaml"), "--runs", str(tmp_path)]
    with pytest.raises(SystemExit) as exit_info:
        cli.main([*argv, "--out", str(tmp_path / "out")])  # no --store
    assert exit_info.value.code == 2
