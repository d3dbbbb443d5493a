"""Fixtures of the data tests: one synthetic dataset (tree, manifest, archive) per session."""

from __future__ import annotations

from pathlib import Path

import pytest

from preempt.data.fetch import Source
from preempt.data.synthetic import REPO, SyntheticDataset, make_dataset


@pytest.fixture(scope="session")
def synthetic(tmp_path_factory: pytest.TempPathFactory) -> SyntheticDataset:
    return make_dataset(tmp_path_factory.mktemp("synthetic"), seed=0)


def source_for(commit: str, manifest: Path) -> Source:
    """A `data.source` for a synthetic archive (its upstream URL is never reachable)."""
    return Source(
        repo_url=f"https://example.invalid/correlllab/{REPO}",
        commit=commit,
        archive_url="{repo_url}/archive/{commit}.tar.gz",
        manifest=manifest,
        timeout_s=5,
        skip=(),
    )


@pytest.fixture(name="source_for")
def source_for_fixture():  # type: ignore[no-untyped-def]
    return source_for


@pytest.fixture
def source(synthetic: SyntheticDataset) -> Source:
    return source_for(synthetic.commit, synthetic.manifest)
