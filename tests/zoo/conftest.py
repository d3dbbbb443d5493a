"""Fixtures of the zoo tests: a tiny store with a learnable cue, saved to disk."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pytest

from preempt.data.store import Store


def tiny_store(n: dict[str, int] | None = None, seed: int = 0, min_len: int = 420) -> Store:
    """Short attempts (contact 20-40 samples in); failures carry a 2 Hz T_z oscillation."""
    n = n or {"training": 20, "reactive": 8}
    rng = np.random.default_rng(seed)
    rows: list[dict[str, Any]] = []
    fts = []
    for exp, count in n.items():
        for k in range(count):
            length = int(rng.integers(min_len, min_len + 60))
            contact = int(rng.integers(20, 40))
            success = k % 2 == 0
            ft = rng.normal(0.0, 0.3, size=(length, 6)).astype(np.float32)
            ft[contact:, 2] -= 5.0
            if not success:
                t = np.arange(length - contact) * 0.02
                ft[contact:, 5] += 1.5 * np.sin(2 * np.pi * 2.0 * t)
            fts.append(ft)
            rows.append(
                {
                    "experiment": exp,
                    "file": f"{exp}/{k}.csv",
                    "start_time": pd.Timestamp("2022-09-09", tz="UTC") + pd.Timedelta(minutes=k),
                    "n_samples": length,
                    "duration_s": (length - 1) * 0.02,
                    "success": success,
                    "contact_index": contact,
                    "contact_time_s": contact * 0.02,
                }
            )
    ft = np.concatenate(fts)
    lengths = np.array([r["n_samples"] for r in rows])
    return Store(
        attempts=pd.DataFrame(rows),
        ft=ft,
        t=np.concatenate([np.arange(m) * 0.02 for m in lengths]),
        detector=np.full((len(ft), 2), np.nan, dtype=np.float32),
        offsets=np.concatenate([[0], np.cumsum(lengths)]).astype(np.int64),
    )


@pytest.fixture(scope="session")
def store() -> Store:
    return tiny_store()


@pytest.fixture(scope="session")
def store_dir(tmp_path_factory: pytest.TempPathFactory, store: Store) -> Path:
    path = tmp_path_factory.mktemp("zoo_store") / "store"
    store.save(path)
    return path
