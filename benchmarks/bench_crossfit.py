"""Cross-fitted training against K single trainings, at a tiny size.

`crossfit_vs_k_single_trainings`: the wall time of `preempt.training.crossfit.cross_fit`
with K = 3 (three fold models, each trained on the other folds' attempts, plus the
out-of-fold traces of every attempt; no refit) against three single trainings on all the
attempts (`preempt.training.fit.fit`, what K trainings cost without cross-fitting), side
by side, best of 2 each. Training: the paper FCN, train=ci with 2 epochs of at most 4
steps, one thread. Data: 30 synthetic training attempts of 500-580 samples (a failure
carries a 2 Hz T_z oscillation after contact). The ratio (K singles / cross-fit) is near
1: cross-fitting costs K trainings plus the traces; with `train.max_attempts` (CI-sized)
each fold trains on as many attempts as a single training. `--tiny`: one epoch, one
measurement each.
"""

from __future__ import annotations

import logging
import tempfile
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import torch

from benchmarks.common import best_of, entry, sized
from preempt import config
from preempt.data.store import Store
from preempt.training import crossfit
from preempt.training.fit import fit

log = logging.getLogger(__name__)
K = 3
ATTEMPTS = 30


def _store(seed: int = 0) -> Store:
    """ATTEMPTS training attempts, alternating success and failure."""
    rng = np.random.default_rng(seed)
    lengths = rng.integers(500, 580, ATTEMPTS)
    contact = rng.integers(20, 40, ATTEMPTS)
    fts = []
    for k, (n, c) in enumerate(zip(lengths, contact, strict=True)):
        ft = rng.normal(0.0, 0.3, size=(n, 6)).astype(np.float32)
        ft[c:, 2] -= 5.0
        if k % 2:
            ft[c:, 5] += 1.5 * np.sin(2 * np.pi * 2.0 * np.arange(n - c) * 0.02)
        fts.append(ft)
    attempts = pd.DataFrame(
        {
            "experiment": "training",
            "file": [f"training/{k}.csv" for k in range(ATTEMPTS)],
            "start_time": pd.Timestamp("2022-09-09", tz="UTC"),
            "n_samples": lengths,
            "duration_s": (lengths - 1) * 0.02,
            "success": np.arange(ATTEMPTS) % 2 == 0,
            "contact_index": contact,
            "contact_time_s": contact * 0.02,
        }
    )
    ft = np.concatenate(fts)
    return Store(
        attempts=attempts,
        ft=ft,
        t=np.concatenate([np.arange(n) * 0.02 for n in lengths]),
        detector=np.full((len(ft), 2), np.nan, dtype=np.float32),
        offsets=np.concatenate([[0], np.cumsum(lengths)]).astype(np.int64),
    )


def run(tiny: bool = False) -> list[dict[str, Any]]:
    overrides = ["train=ci", "train.threads=1", "train.segment=1024", "train.max_attempts=null"]
    params = config.compose(overrides + sized(tiny, [], ["train.trainer.max_epochs=1"]))
    store = _store()
    fold_plan = crossfit.plan(params, store, K, seed=0, limit=None)
    threads = torch.get_num_threads()
    try:
        with tempfile.TemporaryDirectory(prefix="bench-crossfit-") as tmp:
            work = Path(tmp)
            counter = iter(range(1_000))  # a fresh work dir per call: nothing is resumed

            def cross() -> None:
                crossfit.cross_fit(params, store, fold_plan, work / f"c{next(counter)}", False)

            def singles() -> None:
                for _ in range(K):
                    fit(params, store, work / f"s{next(counter)}", progress=False)

            cross_s = best_of(cross, repeat=sized(tiny, 2, 1))
            singles_s = best_of(singles, repeat=sized(tiny, 2, 1))
    finally:
        torch.set_num_threads(threads)
    log.info("cross-fit K=%d %.2f s, %d single trainings %.2f s", K, cross_s, K, singles_s)
    return [
        entry(
            "crossfit_vs_k_single_trainings",
            cross_s,
            "s",
            baseline=singles_s,
            ratio=singles_s / cross_s,
        )
    ]
