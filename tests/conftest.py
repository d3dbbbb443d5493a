"""Shared fixtures: the dataset mirror (when present) and the project root."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from preempt.paths import PROJECT_ROOT


def mirror_dir() -> Path | None:
    """The offline dataset mirror: $PREEMPT_DATA_MIRROR, else ../shared/datasets if present."""
    env = os.environ.get("PREEMPT_DATA_MIRROR")
    if env:
        return Path(env)
    default = PROJECT_ROOT.parent / "shared" / "datasets"
    return default if default.is_dir() else None


@pytest.fixture(scope="session")
def mirror() -> Path:
    """The mirror folder, or skip the test when there is none (CI always has it)."""
    found = mirror_dir()
    if found is None or not found.is_dir():
        pytest.skip("dataset mirror not available (set PREEMPT_DATA_MIRROR)")
    return found


@pytest.fixture(scope="session")
def project_root() -> Path:
    return PROJECT_ROOT
