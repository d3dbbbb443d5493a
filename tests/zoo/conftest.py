"""Fixtures of the zoo tests: a tiny store with a learnable cue, saved to disk."""

from __future__ import annotations

from pathlib import Path

import pytest
from models.conftest import tiny_store  # tests/models: the same learnable cue

from preempt.data.store import Store


@pytest.fixture(scope="session")
def store() -> Store:
    return tiny_store({"training": 20, "reactive": 8}, min_len=420)


@pytest.fixture(scope="session")
def store_dir(tmp_path_factory: pytest.TempPathFactory, store: Store) -> Path:
    path = tmp_path_factory.mktemp("zoo_store") / "store"
    store.save(path)
    return path
