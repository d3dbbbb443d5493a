"""The columnar store written by stage `preprocess` and read by every later stage.

On disk (`data/store/`): `attempts.parquet`, one row per attempt, and
`samples.parquet`, the F/T samples of all attempts, contiguous per attempt, in
`attempt_id` then time order. In memory: a `Store`, whose arrays are sliced by
`offsets`, so a window is an index range and never a copy.

CONTRACT (other parts code against it; docs/architecture.md states it: change both):
- `attempts` is indexed by `attempt_id` (0..n-1, in experiment then start-time order) and
  has at least: `experiment` (str key of conf data.experiments), `file` (path relative to
  the dataset root), `start_time` (tz-aware UTC timestamp of the first sample),
  `n_samples` (int), `duration_s` (last minus first timestamp, s), `success` (bool; the
  file's label, 1 = success), `contact_index` (int, sample index of first contact within
  the attempt), `contact_time_s` (s from the attempt's first sample).
- `ft` (N, 6) float32 F_x F_y F_z T_x T_y T_z; `t` (N,) float64 seconds since the
  attempt's first sample; `detector` (N, 2) float32 recorded P(success), P(failure),
  NaN where the file has none (reactive files; before the live detector started).
- `offsets` (n_attempts + 1,) int64: attempt i owns rows `offsets[i]:offsets[i+1]`.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from preempt import io
from preempt.columns import FT_COLUMNS

ATTEMPTS_FILE = "attempts.parquet"
SAMPLES_FILE = "samples.parquet"
META_FILE = "store.json"
DETECTOR_COLUMNS = ("p_success", "p_failure")
#: the contract's columns (more follow them: see `preempt.data.preprocess`)
CONTRACT_COLUMNS = (
    "experiment",
    "file",
    "start_time",
    "n_samples",
    "duration_s",
    "success",
    "contact_index",
    "contact_time_s",
)
STORE_VERSION = 1


class StoreError(ValueError):
    """The store is missing, from another version, or inconsistent."""


@dataclass(frozen=True)
class Attempt:
    """One attempt: its row of the attempts table and views into the sample arrays."""

    attempt_id: int
    info: pd.Series
    ft: np.ndarray
    t: np.ndarray
    detector: np.ndarray


@dataclass(frozen=True, eq=False)
class Store:
    """The parsed dataset in memory (see the module docstring for the contract).

    `contact_index` is -1 (and `contact_time_s` NaN, `contact_found` False) for an attempt
    whose trace shows no contact step (2 of the 821 real attempts); `preempt.data.windows`
    gives such attempts no windows and logs them.
    """

    attempts: pd.DataFrame
    ft: np.ndarray
    t: np.ndarray
    detector: np.ndarray
    offsets: np.ndarray

    def __post_init__(self) -> None:
        n = len(self.attempts)
        problems = []
        if self.offsets.shape != (n + 1,) or self.offsets[0] != 0:
            problems.append("offsets must have n_attempts + 1 entries starting at 0")
        elif self.offsets[-1] != self.ft.shape[0]:
            problems.append("offsets[-1] must equal the number of samples")
        elif (np.diff(self.offsets) != self.attempts["n_samples"].to_numpy()).any():
            problems.append("offsets disagree with attempts.n_samples")
        if self.ft.ndim != 2 or self.ft.shape[1] != 6:
            problems.append("ft must be (N, 6)")
        if self.t.shape != (self.ft.shape[0],) or self.detector.shape != (self.ft.shape[0], 2):
            problems.append("t must be (N,) and detector (N, 2)")
        if not (self.attempts.index.to_numpy() == np.arange(n)).all():
            problems.append("attempts must be indexed by attempt_id 0..n-1")
        missing = [c for c in CONTRACT_COLUMNS if c not in self.attempts.columns]
        if missing:
            problems.append(f"attempts lacks columns {missing}")
        if problems:
            raise StoreError("inconsistent store: " + "; ".join(problems))

    @property
    def n_attempts(self) -> int:
        return len(self.attempts)

    def rows(self, attempt_id: int) -> slice:
        """The rows of `ft`, `t` and `detector` that belong to one attempt."""
        return slice(int(self.offsets[attempt_id]), int(self.offsets[attempt_id + 1]))

    def attempt(self, attempt_id: int) -> Attempt:
        """One attempt's metadata and array views (no copies)."""
        if not 0 <= attempt_id < self.n_attempts:
            raise IndexError(f"attempt_id {attempt_id} out of range 0..{self.n_attempts - 1}")
        r = self.rows(attempt_id)
        return Attempt(
            attempt_id=attempt_id,
            info=self.attempts.loc[attempt_id],
            ft=self.ft[r],
            t=self.t[r],
            detector=self.detector[r],
        )

    def select(self, experiment: str) -> pd.DataFrame:
        """The attempts of one experiment (conf key, e.g. "reactive"), in time order."""
        known = self.attempts["experiment"].unique().tolist()
        if experiment not in known:
            raise KeyError(f"no experiment {experiment!r} in the store (it has {known})")
        return self.attempts[self.attempts["experiment"] == experiment]

    def ids(self, experiment: str) -> np.ndarray:
        """The attempt ids of one experiment, in time order."""
        return self.select(experiment).index.to_numpy()

    def save(self, directory: str | Path) -> None:
        """Write the store atomically (the whole directory is replaced, or nothing)."""
        attempt_id = np.repeat(np.arange(self.n_attempts, dtype=np.int32), np.diff(self.offsets))
        columns: dict[str, Any] = {"attempt_id": attempt_id, "t": self.t}
        columns.update({name: self.ft[:, k] for k, name in enumerate(FT_COLUMNS)})
        columns.update({name: self.detector[:, k] for k, name in enumerate(DETECTOR_COLUMNS)})
        samples = pa.table(columns)
        with io.atomic_dir(directory) as tmp:
            self.attempts.rename_axis("attempt_id").to_parquet(tmp / ATTEMPTS_FILE)
            pq.write_table(samples, tmp / SAMPLES_FILE)
            meta = {
                "version": STORE_VERSION,
                "n_attempts": self.n_attempts,
                "n_samples": int(self.ft.shape[0]),
            }
            (tmp / META_FILE).write_text(json.dumps(meta, indent=2) + "\n")

    @classmethod
    def load(cls, directory: str | Path) -> Store:
        """Read a store written by `save` (stage `preprocess`)."""
        directory = Path(directory)
        try:
            meta = json.loads((directory / META_FILE).read_text())
            attempts = pd.read_parquet(directory / ATTEMPTS_FILE)
            table = pq.read_table(directory / SAMPLES_FILE)
        except (OSError, ValueError) as err:
            raise StoreError(
                f"{directory}: no readable store ({err}); run `dvc repro preprocess`"
            ) from err
        if meta.get("version") != STORE_VERSION:
            raise StoreError(
                f"{directory}: store version {meta.get('version')}, expected {STORE_VERSION}; "
                "rerun `dvc repro preprocess`"
            )
        n = table.num_rows
        ft = np.empty((n, 6), dtype=np.float32)
        for k, name in enumerate(FT_COLUMNS):
            ft[:, k] = table.column(name).to_numpy()
        detector = np.empty((n, 2), dtype=np.float32)
        for k, name in enumerate(DETECTOR_COLUMNS):
            detector[:, k] = table.column(name).to_numpy()
        t = table.column("t").to_numpy()
        offsets = np.zeros(len(attempts) + 1, dtype=np.int64)
        offsets[1:] = np.cumsum(attempts["n_samples"].to_numpy())
        attempt_id = table.column("attempt_id").to_numpy()
        if attempt_id.shape[0] != offsets[-1] or (
            attempt_id.size and (np.diff(attempt_id) < 0).any()
        ):
            raise StoreError(
                f"{directory}: samples are not contiguous per attempt; rerun preprocess"
            )
        return cls(attempts=attempts, ft=ft, t=t, detector=detector, offsets=offsets)
