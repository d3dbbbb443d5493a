"""Lazy access to the classifier's 350x6 windows, which start at contact.

All stride-1 windows of the dataset would take 1.6 M x 350 x 6 x 4 B = 13 GB; so a
`WindowIndex` holds only (attempt, start row) pairs and `gather` copies out a batch from a
strided view of the store's `ft` (`sliding_window_view`, no copy until indexed). Windows
of an attempt start at its contact index and step by `stride`; one whose end passes the
attempt's last sample is not made, so no window crosses two attempts. Attempts without a
detected contact (contact_index = -1) have no windows; `skipped` lists them.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np
from numpy.lib.stride_tricks import sliding_window_view

from preempt.data.store import Store

log = logging.getLogger(__name__)


@dataclass(frozen=True, eq=False)
class WindowIndex:
    """Window k covers store rows `start[k] : start[k] + length` of attempt `attempt[k]`."""

    store: Store
    attempt: np.ndarray  # (K,) int64 attempt ids
    start: np.ndarray  # (K,) int64 global row of each window's first sample
    length: int
    skipped: tuple[int, ...] = ()

    @classmethod
    def build(
        cls,
        store: Store,
        attempt_ids: np.ndarray | list[int] | None = None,
        length: int = 350,
        stride: int = 1,
    ) -> WindowIndex:
        """Index the windows of `attempt_ids` (default: all attempts), vectorised."""
        if length < 1 or stride < 1:
            raise ValueError("window length and stride must be >= 1")
        ids = np.arange(store.n_attempts) if attempt_ids is None else np.asarray(attempt_ids)
        ids = ids.astype(np.int64)
        contact = store.attempts["contact_index"].to_numpy()[ids]
        skipped = tuple(int(i) for i in ids[contact < 0])
        if skipped:
            log.warning("no contact detected, so no windows, for attempts %s", list(skipped))
        ids, contact = ids[contact >= 0], contact[contact >= 0]
        n = np.diff(store.offsets)[ids]
        counts = np.maximum(0, (n - contact - length) // stride + 1)
        attempt = np.repeat(ids, counts)
        first = np.repeat(store.offsets[ids] + contact, counts)
        # k-th window of its attempt: arange over the concatenation, minus each block's start
        block_start = np.repeat(np.cumsum(counts) - counts, counts)
        step = np.arange(attempt.size, dtype=np.int64) - block_start
        return cls(store, attempt, first + step * stride, length, skipped)

    def __len__(self) -> int:
        return int(self.start.size)

    def gather(self, batch: np.ndarray | list[int] | slice) -> np.ndarray:
        """Windows `batch` (indices into this index) as a (B, length, 6) float32 copy."""
        view = sliding_window_view(self.store.ft, self.length, axis=0)  # (N-L+1, 6, L)
        return np.ascontiguousarray(view[self.start[batch]].transpose(0, 2, 1))

    def labels(self, batch: np.ndarray | list[int] | slice) -> np.ndarray:
        """Success (1) / failure (0) of each window's attempt, int64."""
        success = self.store.attempts["success"].to_numpy()
        return success[self.attempt[batch]].astype(np.int64)
