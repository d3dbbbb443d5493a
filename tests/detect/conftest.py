"""Fixtures of the detector tests: seeded networks, a synthetic store, the real store."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
from builders import real_detect_store, synthetic_detect_store

from preempt import config
from preempt.data.store import Store


@pytest.fixture(scope="session")
def params(project_root: Path) -> dict[str, Any]:
    return config.load_params(project_root / "params.yaml")


@pytest.fixture(scope="session")
def paper_net(params: dict[str, Any]) -> dict[str, Any]:
    return dict(params["model"]["net"])


@pytest.fixture(scope="session")
def synthetic_store(tmp_path_factory: pytest.TempPathFactory) -> Store:
    return synthetic_detect_store(tmp_path_factory.mktemp("synthetic_detect"))


@pytest.fixture(scope="session")
def real_store(mirror: Path, tmp_path_factory: pytest.TempPathFactory) -> Store:
    """The reactive and preemptive experiments of the real data, from the mirror."""
    return real_detect_store(mirror, tmp_path_factory.mktemp("real_detect"))
