"""`dvc repro fetch preprocess` through DVC, in a throw-away copy, on the synthetic dataset."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml
from pipeline_copy import copy_project, run_dvc

from preempt.data.store import Store
from preempt.data.synthetic import SyntheticDataset

pytestmark = pytest.mark.slow


def test_dvc_repro_fetch_preprocess(synthetic: SyntheticDataset, tmp_path: Path) -> None:
    repo = copy_project(tmp_path / "project")
    params = yaml.safe_load((repo / "params.yaml").read_text())
    # the synthetic archive stands for the pinned commit: its manifest replaces the real one
    (repo / params["data"]["source"]["manifest"]).write_text(synthetic.manifest.read_text())
    params["data"]["source"]["commit"] = synthetic.commit
    (repo / "params.yaml").write_text(yaml.safe_dump(params, sort_keys=False))
    env = {"PREEMPT_DATA_MIRROR": str(synthetic.mirror)}
    result = run_dvc(repo, "repro", "preprocess", env=env, timeout=300)
    assert result.returncode == 0, result.stdout + result.stderr
    store = Store.load(repo / "data" / "store")
    assert store.n_attempts == sum(len(v) for v in synthetic.attempts.values())
    assert (repo / "data" / ".gitignore").read_text().split() == ["/raw", "/store"]
    lock = yaml.safe_load((repo / "dvc.lock").read_text())
    assert {"fetch", "preprocess"} <= set(lock["stages"])
    again = run_dvc(repo, "repro", "preprocess", env=env, timeout=300)
    assert again.returncode == 0 and "didn't change, skipping" in again.stdout, again.stdout
