"""`load_scorer` on the train stage's export, and its refusal of foreign files."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest
import torch
from builders import MEAN, STD, confident_scorer, export_confident

from preempt.detect.scorer import ModelFileError, load_scorer

#: a seed whose confident untrained network decides some synthetic attempts
SEED = 6


@pytest.fixture(scope="module")
def exported(tmp_path_factory: pytest.TempPathFactory, params: dict[str, Any]) -> Path:
    return export_confident(params, SEED, tmp_path_factory.mktemp("model"))


def test_load_scorer_reads_the_train_export(exported: Path, params: dict[str, Any]) -> None:
    scorer = load_scorer(exported / "model.pt")
    ref = confident_scorer(params["model"]["net"], SEED)
    ft = np.random.default_rng(0).normal(size=(400, 6)).astype(np.float32) * STD + MEAN
    np.testing.assert_allclose(scorer.stream_probs(ft), ref.stream_probs(ft), atol=1e-7)
    np.testing.assert_array_equal(scorer.mean, MEAN)


def test_load_scorer_refuses_foreign_files(tmp_path: Path, params: dict[str, Any]) -> None:
    with pytest.raises(ModelFileError, match="dvc repro train"):
        load_scorer(tmp_path / "missing.pt")
    bad = tmp_path / "bad.pt"
    torch.save({"weights": 1}, bad)
    with pytest.raises(ModelFileError, match="state_dict"):
        load_scorer(bad)
    net = {**params["model"]["net"], "_target_": "os.system"}
    torch.save({"state_dict": {}, "model": {"net": net}}, bad)
    with pytest.raises(ModelFileError, match=r"preempt\.models"):
        load_scorer(bad)
