"""`preempt ablation`'s sweep command line (the train stage's Hydra app over arms x seeds)
and its seconds, which go to the timings record, never to an output."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from preempt import cli, timings
from preempt.io import MARKER
from preempt.paths import PROJECT_ROOT
from preempt.stages import ablation as stage
from preempt.stages.ablation import pinned_overrides, sweep_command

PARAMS = PROJECT_ROOT / "params.yaml"


def _params() -> dict:
    return yaml.safe_load(PARAMS.read_text())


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


def test_the_jobs_get_the_ablation_and_window_params_only() -> None:
    params = _params()
    params["ablation"]["name"] = "my grid"
    pinned = pinned_overrides(params)
    assert 'ablation.name="my grid"' in pinned  # strings quoted for Hydra
    assert f"data.window={params['data']['window']}" in pinned
    assert not any(p.startswith("ablation.arms=") for p in pinned)  # lists left out
    # the fit does not run the rule: detect's params are ablation_eval's, not the jobs'
    assert not any(p.startswith(("detect.", "stats.")) for p in pinned)


def _fake_sweep(seconds: dict[int, float], calls: list[list[str]]) -> object:
    """A `subprocess.run` standing in for the sweep: each job records its fit seconds
    where `+timings=DIR` says, as `preempt.stages.train.sweep_job` does."""

    def run(cmd: list[str], **kwargs: object) -> subprocess.CompletedProcess[str]:
        calls.append(cmd)
        folder = [c.removeprefix("+timings=") for c in cmd if c.startswith("+timings=")]
        for num, fit_s in seconds.items():
            for f in folder:
                timings.record(Path(f) / f"{num}.json", "train", {"total": fit_s})
        return subprocess.CompletedProcess(cmd, 0)

    return run


def test_the_seconds_go_to_the_timings_record(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    calls: list[list[str]] = []
    monkeypatch.setattr(stage.subprocess, "run", _fake_sweep({0: 3.5, 1: 4.0, 10: 2.0}, calls))
    argv = ["ablation", "--store", str(tmp_path / "store"), "--params", str(PARAMS)]
    argv += ["--runs", str(tmp_path / "runs"), "--work-dir", str(tmp_path / "work")]
    record = tmp_path / "timings" / "ablation.json"
    assert cli.main([*argv, "--timings", str(record)]) == 0
    seconds = json.loads(record.read_text())["seconds"]
    assert list(seconds["jobs"]) == ["0", "1", "10"]  # by job number, as the job folders
    assert seconds["jobs"]["10"] == {"total": 2.0} and seconds["total"] >= 0
    assert cli.main(argv) == 0  # without --timings the sweep times nothing
    assert not any(c.startswith("+timings=") for c in calls[-1])
    assert sorted(p.name for p in (tmp_path / "runs").iterdir()) == [MARKER]


@pytest.mark.parametrize("command", ["ablation", "ablation_eval"])
def test_every_path_is_required(command: str, tmp_path: Path) -> None:
    argv = [command, "--params", str(PARAMS), "--runs", str(tmp_path)]
    extra = ["--out", str(tmp_path / "out")] if command == "ablation_eval" else []
    with pytest.raises(SystemExit) as exit_info:
        cli.main([*argv, *extra])  # no --store
    assert exit_info.value.code == 2
