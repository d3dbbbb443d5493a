"""DVC experiments on the real data (from the mirror), CI-sized, in a throw-away copy.

`dvc exp run -S train=ci -S model=khanna_fcn train` recomposes params.yaml through DVC's
Hydra integration and retrains (the target `train`: fetch, preprocess and train only, to
keep it short); `dvc exp run --queue -S 'model=paper_fcn,khanna_fcn' -S train=ci train`
queues one experiment per model and `dvc queue start -j 2` runs them. Skipped without the
mirror; CI has it.
"""

from __future__ import annotations

import json
import subprocess
import time
from pathlib import Path
from typing import Any

import pytest
import yaml
from pipeline_copy import copy_project, run_dvc

pytestmark = [pytest.mark.realdata, pytest.mark.slow]

PAPER_FCN, KHANNA_FCN = 63992, 34792  # parameters (tests/models pin both)


@pytest.fixture(scope="module")
def repo(tmp_path_factory: pytest.TempPathFactory, mirror: Path) -> Path:
    return copy_project(tmp_path_factory.mktemp("project"))


def _dvc(repo: Path, mirror: Path, *args: str, timeout: float = 600) -> str:
    done = run_dvc(repo, *args, env={"PREEMPT_DATA_MIRROR": str(mirror)}, timeout=timeout)
    assert done.returncode == 0, (
        f"dvc {' '.join(args)}:\n{done.stdout[-3000:]}{done.stderr[-3000:]}"
    )
    return done.stdout


def _experiments(repo: Path, mirror: Path) -> list[dict[str, Any]]:
    """Every experiment of `dvc exp show --json` (not the baseline): name, params, and its
    metrics/train.json (an output, not a DVC metric: read from the experiment's commit)."""
    shown = json.loads(_dvc(repo, mirror, "exp", "show", "--json"))
    rows = []
    for commit in shown:
        for exp in commit.get("experiments") or []:
            for rev in exp.get("revs") or []:
                data = rev.get("data") or {}
                params = (data.get("params") or {}).get("params.yaml", {}).get("data", {})
                train = subprocess.run(
                    ["git", "show", f"{rev['rev']}:metrics/train.json"],
                    cwd=repo,
                    capture_output=True,
                    text=True,
                    check=True,
                ).stdout
                rows.append(
                    {"name": rev.get("name"), "params": params, "metrics": json.loads(train)}
                )
    return rows


def test_exp_run_switches_the_model_through_hydra(repo: Path, mirror: Path) -> None:
    committed = json.loads((repo / "metrics/train.json").read_text())  # the paper's run
    _dvc(repo, mirror, "exp", "run", "-S", "train=ci", "-S", "model=khanna_fcn", "train")
    params = yaml.safe_load((repo / "params.yaml").read_text())
    assert params["model"]["name"] == "khanna_fcn" and params["train"]["name"] == "ci"
    metrics = json.loads((repo / "metrics/train.json").read_text())
    assert metrics["model"] == "khanna_fcn" and metrics["parameters"] == KHANNA_FCN
    assert metrics["train"] == "ci" and metrics["epochs"] == 2
    assert metrics["val_loss"] != committed["val_loss"]
    assert "fit_wall_s" not in metrics  # seconds: the timings record's (decision 0040)
    exps = _experiments(repo, mirror)
    assert [e["metrics"]["parameters"] for e in exps] == [KHANNA_FCN]
    assert exps[0]["params"]["model"]["name"] == "khanna_fcn"


def test_queue_runs_one_experiment_per_model(repo: Path, mirror: Path) -> None:
    before = len(_experiments(repo, mirror))
    _dvc(
        repo,
        mirror,
        "exp", "run", "--queue", "-S", "model=paper_fcn,khanna_fcn", "-S", "train=ci", "train",
    )  # fmt: skip
    _dvc(repo, mirror, "queue", "start", "-j", "2")
    deadline = time.monotonic() + 420
    while True:
        status = _dvc(repo, mirror, "queue", "status")
        if "Queued" not in status and "Running" not in status:
            break
        assert time.monotonic() < deadline, status
        time.sleep(5)
    assert status.count("Success") == 2, status
    exps = _experiments(repo, mirror)
    assert len(exps) == before + 2
    new = [e for e in exps if e["params"]["train"]["name"] == "ci"]
    by_model = {e["params"]["model"]["name"]: e["metrics"] for e in new}
    assert {"paper_fcn", "khanna_fcn"} <= set(by_model)
    assert by_model["paper_fcn"]["parameters"] == PAPER_FCN
    assert by_model["khanna_fcn"]["parameters"] == KHANNA_FCN
    assert by_model["paper_fcn"]["val_loss"] != by_model["khanna_fcn"]["val_loss"]


#: the simulated cell, CI-sized: 12 training attempts, 3 reactive and 3 preemptive episodes
SIM_CI = [
    "dataset=sim",
    "train=ci",
    "sim.collect.training_attempts=12",
    "sim.collect.reactive_episodes=3",
    "train@sim.closed_loop.train=ci",
    "sim.closed_loop.max_epochs=1",
    "sim.closed_loop.reactive_episodes=1",
    "sim.closed_loop.preemptive_episodes=3",
]


def test_exp_run_on_the_simulated_dataset(repo: Path, mirror: Path) -> None:
    # collect -> sim_closed_loop (writes the preemptive episodes) -> preprocess -> train -> detect,
    # all on simulated attempts; the real download is not needed for any of it
    overrides = [arg for item in SIM_CI for arg in ("-S", item)]
    out = _dvc(repo, mirror, "exp", "run", *overrides, "detect", timeout=900)
    ran = [line.split("'")[1] for line in out.splitlines() if line.startswith("Running stage")]
    assert ran[:2] == ["collect", "sim_closed_loop"] and "fetch" not in ran, ran
    assert {"preprocess", "experiment_stats", "train", "detect"} <= set(ran), ran
    params = yaml.safe_load((repo / "params.yaml").read_text())
    assert params["dataset"]["store"] == "data/sim/store"
    lock = yaml.safe_load((repo / "dvc.lock").read_text())["stages"]
    roots = {d["path"] for d in lock["preprocess"]["deps"] if d["path"].startswith("data/")}
    assert roots == {"data/sim/raw", "data/sim/preemptive_raw"}
    stats = json.loads((repo / "metrics/experiment_stats.json").read_text())
    assert stats["training"]["attempts"] == 12
    assert stats["reactive"]["episodes"] == 3 and stats["preemptive"]["episodes"] == 3
    live = json.loads((repo / "metrics/sim/closed_loop.json").read_text())["preemptive"]
    assert stats["preemptive"]["makespan_mean_s"] == pytest.approx(live["makespan"]["mean_s"])
    detect = json.loads((repo / "metrics/detect.json").read_text())
    held_out = detect["held_out"]
    assert sum(held_out["counts"].values()) == stats["reactive"]["attempts"]
    train = json.loads((repo / "metrics/train.json").read_text())
    assert train["train"] == "ci"
