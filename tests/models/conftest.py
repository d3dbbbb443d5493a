"""Tiny Store-like inputs for the model tests: a few short attempts with a learnable cue."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
from builders import tiny_store

from preempt import config
from preempt.data.store import Store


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
