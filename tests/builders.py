"""Builders shared by the whole suite (one module; test folders do not import each other)."""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import torch
import yaml

from preempt import config
from preempt.data.contact import ContactRule
from preempt.data.fetch import Source, fetch
from preempt.data.preprocess import Settings, build_store
from preempt.data.store import Store
from preempt.data.synthetic import FOLDERS, make_dataset
from preempt.detect.scorer import TorchScorer, build_net
from preempt.paths import PROJECT_ROOT
from preempt.training.fit import export
from preempt.training.module import Detector

#: the zoo at CI size on a tiny store: zoo=ci, its own CI training, one thread, short steps
TINY_ZOO_OVERRIDES = [
    "zoo=ci",
    "train@zoo.train=ci",
    "zoo.train.threads=1",
    "zoo.train.segment=1024",
    "zoo.train.attempts_per_step=2",
    "zoo.train.trainer.limit_train_batches=2",
]


def project_params() -> dict[str, Any]:
    """A fresh copy of the committed composition, params.yaml."""
    return yaml.safe_load((PROJECT_ROOT / "params.yaml").read_text())


def merged(base: dict[str, Any], changes: dict[str, Any]) -> dict[str, Any]:
    """`base` with `changes` merged in, nested mappings key by key (neither is modified)."""
    out = copy.deepcopy(base)
    for key, value in changes.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = merged(out[key], value)
        else:
            out[key] = copy.deepcopy(value)
    return out


def params_file(directory: Path, changes: dict[str, Any]) -> Path:
    """Write the project's params with `changes` merged in to DIRECTORY/params.yaml."""
    path = directory / "params.yaml"
    path.write_text(yaml.safe_dump(merged(project_params(), changes), sort_keys=False))
    return path


# ---- stores and detectors (detector, analysis, zoo and model tests) -----------------

#: per-channel scale of raw F/T values (forces ~ N, torques ~ 0.1 N m): a fixed
#: normalisation, so the untrained networks see inputs of unit size
STD = np.array([2.0, 2.0, 5.0, 0.1, 0.1, 0.1], dtype=np.float32)
MEAN = np.array([0.0, 0.0, -5.0, 0.0, 0.0, 0.0], dtype=np.float32)


def tiny_store(
    n_per_experiment: dict[str, int] | None = None, seed: int = 0, min_len: int = 400
) -> Store:
    """A valid `Store` of short attempts: failures carry a 2 Hz T_z oscillation after contact.

    Experiments alternate success/failure; `contact_index` is 20-40 samples in, and every
    attempt has a few dozen stride-1 windows of 350 after contact.
    """
    n_per_experiment = n_per_experiment or {"training": 16, "reactive": 4}
    rng = np.random.default_rng(seed)
    rows: list[dict[str, Any]] = []
    fts = []
    for exp, n in n_per_experiment.items():
        for k in range(n):
            length = int(rng.integers(min_len, min_len + 80))
            contact = int(rng.integers(20, 40))
            success = k % 2 == 0
            ft = rng.normal(0.0, 0.3, size=(length, 6)).astype(np.float32)
            ft[contact:, 2] -= 5.0
            if not success:
                t = np.arange(length - contact) * 0.02
                ft[contact:, 5] += 1.5 * np.sin(2 * np.pi * 2.0 * t)
            fts.append(ft)
            rows.append(
                {
                    "experiment": exp,
                    "file": f"{exp}/{k}.csv",
                    "start_time": pd.Timestamp("2022-09-09", tz="UTC") + pd.Timedelta(minutes=k),
                    "n_samples": length,
                    "duration_s": (length - 1) * 0.02,
                    "success": success,
                    "contact_index": contact,
                    "contact_time_s": contact * 0.02,
                }
            )
    ft = np.concatenate(fts)
    lengths = np.array([r["n_samples"] for r in rows])
    offsets = np.concatenate([[0], np.cumsum(lengths)]).astype(np.int64)
    t = np.concatenate([np.arange(n) * 0.02 for n in lengths])
    return Store(
        attempts=pd.DataFrame(rows),
        ft=ft,
        t=t,
        detector=np.full((len(ft), 2), np.nan, dtype=np.float32),
        offsets=offsets,
    )


def confident_scorer(net: dict[str, Any], seed: int, scale: float = 10.0) -> TorchScorer:
    """A seeded random network made confident (output layer x scale, no bias), so it
    crosses a 0.9 threshold at varying steps, Pos for some seeds and Neg for others."""
    model = build_net(net, seed)
    with torch.no_grad():
        model.out.weight.mul_(scale)
        model.out.bias.zero_()
    return TorchScorer(model, MEAN, STD)


def synthetic_detect_store(directory: Path) -> Store:
    """A synthetic dataset (training, reactive, preemptive with a recorded detector),
    preprocessed as the pipeline does."""
    labels = {
        "training": (0, 1, 1, 0),
        "reactive": (0, 1, 1, 0, 0, 1, 0, 1),
        "preemptive": (0, 0, 1, 1, 0, 1),
    }
    ds = make_dataset(directory, labels=labels, seed=3)
    return build_store(ds.tree, Settings(experiments=dict(FOLDERS), contact=ContactRule()))


def real_detect_store(mirror: Path, directory: Path) -> Store:
    """The reactive and preemptive experiments of the real data, from the mirror."""
    p = config.load_params(PROJECT_ROOT / "params.yaml")
    source = Source.from_params(p["data"]["source"])
    source = Source(**{**source.__dict__, "manifest": PROJECT_ROOT / source.manifest})
    raw = directory / "raw"
    fetch(source, raw, mirror)
    exps = {k: v for k, v in p["data"]["experiments"].items() if k in ("reactive", "preemptive")}
    return build_store(raw, Settings(experiments=exps, contact=ContactRule.from_params(p["data"])))


class _Lit:
    """What `preempt.training.fit.export` asks of a trained module: `detector()`."""

    def __init__(self, model: torch.nn.Module) -> None:
        self.model = model

    def detector(self) -> torch.nn.Module:
        return Detector(self.model, torch.from_numpy(MEAN), torch.from_numpy(STD)).eval()


def export_confident(params: dict[str, Any], seed: int, out: Path) -> Path:
    """`confident_scorer(params' net, seed)` exported into `out` as `preempt train` does."""
    export(_Lit(confident_scorer(params["model"]["net"], seed).model), params, out)
    return out
