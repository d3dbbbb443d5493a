"""Fixtures for the figure tests: a small synthetic store and a PNG checker."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from preempt.data.contact import ContactRule
from preempt.data.preprocess import Settings, build_store
from preempt.data.store import Store
from preempt.data.synthetic import FOLDERS, make_dataset
from preempt.figures.style import Style


@pytest.fixture(scope="session")
def synthetic_store(tmp_path_factory: pytest.TempPathFactory) -> Store:
    """A synthetic store (episodes of 1-3 attempts per policy)."""
    labels = {
        "training": (0, 1),
        "reactive": (0, 0, 1, 1, 0, 1, 0, 0, 0, 1),
        "preemptive": (0, 0, 1, 0, 1, 1, 0, 0, 1),
    }
    ds = make_dataset(tmp_path_factory.mktemp("synthetic_figures"), labels=labels, seed=5)
    return build_store(ds.tree, Settings(experiments=dict(FOLDERS), contact=ContactRule()))


@pytest.fixture(scope="session")
def synthetic_attempts(synthetic_store: Store) -> pd.DataFrame:
    """The synthetic store's attempts table."""
    return synthetic_store.attempts


@pytest.fixture()
def style() -> Style:
    return Style(dpi=60, formats=("png",))


@pytest.fixture()
def readable_png() -> Callable[[Path], None]:
    """`readable_png(path)` asserts the PNG is a real picture (see `assert_readable_png`)."""
    return assert_readable_png


def assert_readable_png(path: Path, min_colours: int = 8, min_ink: float = 0.01) -> None:
    """The PNG exists, is not blank: several distinct colours and some non-white pixels."""
    from matplotlib.image import imread

    assert path.exists(), path
    img = imread(path)[..., :3]
    flat = (img.reshape(-1, 3) * 255).round().astype(np.uint8)
    colours = len(np.unique(flat, axis=0))
    ink = float((flat.min(axis=1) < 240).mean())
    assert colours >= min_colours, f"{path}: only {colours} colours"
    assert ink >= min_ink, f"{path}: {ink:.3%} non-white pixels"
