"""Index arithmetic that fitting and evaluation share: row ranges and cross-fit folds.

Both sides need them (the training gathers rows, the cross-fit deals folds, and the
policy search re-deals the same folds), so they live below both: evaluation code reads
them without importing the training (and Lightning), and the training without importing
the evaluation.
"""

from __future__ import annotations

import numpy as np


def ranges(starts: np.ndarray, lengths: np.ndarray) -> np.ndarray:
    """Concatenated `arange(s, s + n)` for each (s, n), vectorised."""
    total = int(lengths.sum())
    if total == 0:
        return np.zeros(0, dtype=np.int64)
    ends = np.cumsum(lengths)
    base = np.repeat(starts - (ends - lengths), lengths)
    return base + np.arange(total, dtype=np.int64)


def cv_folds(success: np.ndarray, k: int, seed: int) -> np.ndarray:
    """Fold id (0..k-1) per attempt: seeded, stratified by outcome, sizes within one."""
    s = np.asarray(success, dtype=bool)
    if k < 2 or k > s.size:
        raise ValueError(f"folds = {k}: need 2 <= folds <= attempts ({s.size})")
    rng = np.random.default_rng(seed)
    fold = np.empty(s.size, dtype=np.int64)
    start = 0
    for stratum in (True, False):  # deal each stratum round-robin, continuing the count
        members = rng.permutation(np.flatnonzero(s == stratum))
        fold[members] = (start + np.arange(members.size)) % k
        start += members.size
    return fold
