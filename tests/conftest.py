"""Shared fixtures: the dataset mirror (when present) and the project root."""

from __future__ import annotations

import logging
import os
from collections.abc import Callable
from pathlib import Path

import pytest

from preempt.cli import main
from preempt.paths import PROJECT_ROOT

#: `refused(argv, what)`: run a command that must refuse; returns its one error line
Refused = Callable[[list[str], object], str]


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


@pytest.fixture
def refused(caplog: pytest.LogCaptureFixture) -> Refused:
    """Run a command that must refuse: exit 2, one error line, naming `what`."""

    def check(argv: list[str], what: object) -> str:
        caplog.clear()
        with caplog.at_level(logging.ERROR):
            assert main(argv) == 2
        errors = [r.getMessage() for r in caplog.records if r.levelno >= logging.ERROR]
        assert len(errors) == 1 and "\n" not in errors[0], errors
        assert str(what) in errors[0], errors
        return errors[0]

    return check


#: The longest modules, started first so that `pytest -n 2` (make test) does not end on one of
#: them while the other worker idles; then every other module with a slow test, then the rest.
START_FIRST = ("test_pipeline_real.py", "test_dvc_experiments.py")


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """Long modules first. Whole modules move: a module's tests keep their order (some
    share a module-scoped fixture whose state the next test reads)."""
    rank: dict[Path, int] = {}
    for item in items:
        name = item.path.name
        if name in START_FIRST:
            rank[item.path] = START_FIRST.index(name)
        elif item.get_closest_marker("slow"):
            rank[item.path] = len(START_FIRST)
        else:
            rank.setdefault(item.path, len(START_FIRST) + 1)
    items.sort(key=lambda item: rank[item.path])
