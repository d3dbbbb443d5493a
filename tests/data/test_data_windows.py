"""Windows at contact: equal to naive slicing, never crossing attempts."""

from __future__ import annotations

import numpy as np
import pytest

from preempt.data.contact import ContactRule
from preempt.data.preprocess import Settings, build_store
from preempt.data.store import Store
from preempt.data.synthetic import FOLDERS, SyntheticDataset
from preempt.data.windows import WindowIndex


@pytest.fixture(scope="module")
def store(synthetic: SyntheticDataset) -> Store:
    return build_store(synthetic.tree, Settings(dict(FOLDERS), ContactRule()))


def naive(store: Store, ids, length: int, stride: int) -> tuple[list[np.ndarray], list[int]]:
    windows, owners = [], []
    for i in ids:
        a = store.attempt(int(i))
        c = int(a.info["contact_index"])
        for s in range(c, a.ft.shape[0] - length + 1, stride):
            windows.append(a.ft[s : s + length])
            owners.append(int(i))
    return windows, owners


@pytest.mark.parametrize(("length", "stride"), [(350, 1), (350, 7), (100, 50), (600, 3)])
def test_windows_equal_naive_slicing(store: Store, length: int, stride: int) -> None:
    ids = np.arange(store.n_attempts)
    index = WindowIndex.build(store, ids, length=length, stride=stride)
    expected, owners = naive(store, ids, length, stride)
    assert len(index) == len(expected) and index.attempt.tolist() == owners
    batch = np.random.default_rng(0).choice(len(index), size=min(64, len(index)), replace=False)
    got = index.gather(batch)
    assert got.shape == (len(batch), length, 6) and got.dtype == np.float32
    for k, b in enumerate(batch):
        assert np.array_equal(got[k], expected[b])
    success = store.attempts["success"].to_numpy()
    assert index.labels(batch).tolist() == [int(success[owners[b]]) for b in batch]


def test_subset_and_skipped(store: Store) -> None:
    ids = store.ids("preemptive")
    index = WindowIndex.build(store, ids, length=350, stride=10)
    assert set(index.attempt.tolist()) <= set(ids.tolist())
    attempts = store.attempts.copy()
    attempts.loc[ids[0], "contact_index"] = -1
    broken = Store(attempts, store.ft, store.t, store.detector, store.offsets)
    index2 = WindowIndex.build(broken, ids, length=350, stride=10)
    assert index2.skipped == (int(ids[0]),) and ids[0] not in index2.attempt


def test_gather_does_not_materialise_everything(store: Store) -> None:
    index = WindowIndex.build(store, length=350, stride=1)
    got = index.gather(slice(0, 3))
    assert got.shape == (3, 350, 6) and not np.shares_memory(got, store.ft)
    with pytest.raises(ValueError):
        WindowIndex.build(store, stride=0)
