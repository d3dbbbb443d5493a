"""`preempt experiment_stats` end to end on a small synthetic store."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from preempt import cli, config
from preempt.analysis.experiment_stats import compute
from preempt.data.contact import ContactRule
from preempt.data.preprocess import Settings, build_store
from preempt.data.store import Store
from preempt.data.synthetic import FOLDERS, make_dataset
from preempt.paths import PROJECT_ROOT
from preempt.stages.experiment_stats import conventions


@pytest.fixture(scope="module")
def store_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    labels = {
        "training": (0, 1, 1),
        "reactive": (0, 1, 1, 0, 0, 1),
        "preemptive": (0, 0, 1, 1, 0, 1),
    }
    root = tmp_path_factory.mktemp("experiment_stats")
    ds = make_dataset(root, labels=labels, seed=3)
    store = build_store(ds.tree, Settings(experiments=dict(FOLDERS), contact=ContactRule()))
    store.save(root / "store")
    return root / "store"


def test_stage_writes_the_statistics_of_its_store(store_dir: Path, tmp_path: Path) -> None:
    params_file = PROJECT_ROOT / "params.yaml"
    out = tmp_path / "experiment_stats.json"
    argv = ["experiment_stats", "--store", str(store_dir), "--params", str(params_file)]
    assert cli.main([*argv, "--out", str(out)]) == 0
    written = json.loads(out.read_text())
    expected = compute(Store.load(store_dir).attempts, conventions(config.load_params(params_file)))
    assert written == json.loads(json.dumps(expected))
    assert written["reactive"]["episodes"] == 3 and written["preemptive"]["episodes"] == 3
    assert written["training"]["failures"] == 1
    assert written["preemptive"]["multi_attempt_episodes"] == 2


def test_every_path_is_required(store_dir: Path, tmp_path: Path) -> None:
    with pytest.raises(SystemExit):
        cli.main(["experiment_stats", "--store", str(store_dir), "--out", str(tmp_path / "x")])
