"""Tiny Store-like inputs for the model tests: a few short attempts with a learnable cue."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pytest

from preempt import config
from preempt.data.store import Store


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


def tiny_params(model: str = "paper_fcn", *overrides: str) -> dict[str, Any]:
    """Composed parameters, shrunk: 2 epochs over the tiny store, 1 thread."""
    base = [
        f"model={model}",
        "train=ci",
        "train.max_attempts=null",
        "train.threads=1",
        "train.attempts_per_step=2",
        "train.segment=1024",
        "train.trainer.limit_train_batches=3",
        "train.trainer.log_every_n_steps=1",
    ]
    return config.compose([*base, *overrides])


@pytest.fixture(scope="session")
def store() -> Store:
    return tiny_store()


@pytest.fixture(scope="session")
def store_dir(tmp_path_factory: pytest.TempPathFactory, store: Store) -> Path:
    path = tmp_path_factory.mktemp("store") / "store"
    store.save(path)
    return path
