"""The shared logging set-up: Lightning's per-fit banners and tips and one deprecation
inside Lightning are kept out of a stage's log unless `-v`."""

from __future__ import annotations

import logging
import warnings

import pytest

from preempt import log as plog

RANK_ZERO = logging.getLogger("lightning.pytorch.utilities.rank_zero")


@pytest.fixture(autouse=True)
def _restore_level():
    before = RANK_ZERO.level
    yield
    RANK_ZERO.setLevel(before)


def test_lightning_banners_are_quiet_unless_verbose() -> None:
    plog.setup(0)
    assert not RANK_ZERO.isEnabledFor(logging.INFO)
    assert RANK_ZERO.isEnabledFor(logging.WARNING)
    plog.setup(1)
    assert RANK_ZERO.level == logging.NOTSET


def test_only_lightnings_leafspec_deprecation_is_filtered() -> None:
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        plog.setup(0)
        message = "`isinstance(treespec, LeafSpec)` is deprecated, use something else"
        warnings.warn(message, FutureWarning, stacklevel=1)
        warnings.warn("another deprecation", FutureWarning, stacklevel=1)
    assert [str(w.message) for w in caught] == ["another deprecation"]
