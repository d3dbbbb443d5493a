"""Fixtures of the detector tests: seeded networks, a synthetic store, the real store."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest
import torch

from preempt import config
from preempt.data.contact import ContactRule
from preempt.data.preprocess import Settings, build_store
from preempt.data.store import Store
from preempt.data.synthetic import FOLDERS, make_dataset
from preempt.detect.scorer import TorchScorer, build_net

#: per-channel scale of raw F/T values (forces ~ N, torques ~ 0.1 N m): a fixed
#: normalisation, so the untrained networks see inputs of unit size
STD = np.array([2.0, 2.0, 5.0, 0.1, 0.1, 0.1], dtype=np.float32)
MEAN = np.array([0.0, 0.0, -5.0, 0.0, 0.0, 0.0], dtype=np.float32)


@pytest.fixture(scope="session")
def params(project_root: Path) -> dict[str, Any]:
    return config.load_params(project_root / "params.yaml")


def confident_scorer(net: dict[str, Any], seed: int, scale: float = 10.0) -> TorchScorer:
    """A seeded random network made confident (output layer x scale, no bias), so it
    crosses a 0.9 threshold at varying steps, Pos for some seeds and Neg for others."""
    model = build_net(net, seed)
    with torch.no_grad():
        model.out.weight.mul_(scale)
        model.out.bias.zero_()
    return TorchScorer(model, MEAN, STD)


@pytest.fixture(scope="session")
def paper_net(params: dict[str, Any]) -> dict[str, Any]:
    return dict(params["model"]["net"])


@pytest.fixture(scope="session")
def synthetic_store(tmp_path_factory: pytest.TempPathFactory) -> Store:
    labels = {
        "training": (0, 1, 1, 0),
        "reactive": (0, 1, 1, 0, 0, 1, 0, 1),
        "preemptive": (0, 0, 1, 1, 0, 1),
    }
    ds = make_dataset(tmp_path_factory.mktemp("synthetic_detect"), labels=labels, seed=3)
    return build_store(ds.tree, Settings(experiments=dict(FOLDERS), contact=ContactRule()))


@pytest.fixture(scope="session")
def real_store(mirror: Path, tmp_path_factory: pytest.TempPathFactory, project_root: Path) -> Store:
    """The reactive and preemptive experiments of the real data, from the mirror."""
    from preempt.data.fetch import Source, fetch

    p = config.load_params(project_root / "params.yaml")
    source = Source.from_params(p["data"]["source"])
    source = Source(**{**source.__dict__, "manifest": project_root / source.manifest})
    raw = tmp_path_factory.mktemp("real_detect") / "raw"
    fetch(source, raw, mirror)
    exps = {k: v for k, v in p["data"]["experiments"].items() if k in ("reactive", "preemptive")}
    return build_store(raw, Settings(experiments=exps, contact=ContactRule.from_params(p["data"])))
