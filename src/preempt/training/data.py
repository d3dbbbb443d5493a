"""Windows of the training experiment, served without ever materialising them.

Every stride-1 window of every training attempt is about half a million windows of
350 x 6 floats (~4 GB): they are never copied out. An `AttemptSet` holds the trimmed
attempts concatenated (N, 6) with offsets; a training step receives a concatenation of a
few whole attempts plus the start indices of the windows it trains on, and the model
shares the convolutions between overlapping windows (see `preempt.models.fcn`).

Conventions (docs/models.md, "Training data and metrics"):
- An attempt is trimmed at its first contact (`contact_index` of the Store): the
  detector only runs after contact. Attempts without contact (`contact_index` -1) or
  shorter than one window after trimming have no window and are dropped (logged).
- A window's label is its attempt's outcome: 1 = failure, 0 = success.
- The split is at attempt level (at episode level where the Store has an `episode`
  column), seeded and stratified by outcome, so no attempt has windows on both sides.
- Only the experiment `training` is used; the verification experiments are held out.
- An *epoch* sees every stride-`train_stride` window (stride 1 by default) of every
  training attempt exactly once.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from typing import Any, Protocol

import lightning.pytorch as pl
import numpy as np
import pandas as pd
import torch
from torch.utils.data import DataLoader, Dataset

from preempt.data.index import ranges

log = logging.getLogger(__name__)


class StoreLike(Protocol):
    """What the training needs of `preempt.data.store.Store` (see its contract)."""

    attempts: pd.DataFrame
    ft: np.ndarray
    offsets: np.ndarray


@dataclass(frozen=True)
class AttemptSet:
    """Trimmed attempts concatenated along time: attempt i owns `ft[offsets[i]:offsets[i+1]]`."""

    ft: np.ndarray  # (N, 6) float32
    offsets: np.ndarray  # (n + 1,) int64
    failure: np.ndarray  # (n,) int64, 1 = failure
    attempt_ids: np.ndarray  # (n,) int64, the Store's attempt_id
    groups: np.ndarray  # (n,) int64, split unit (episode or attempt)

    def __len__(self) -> int:
        return len(self.failure)

    @property
    def lengths(self) -> np.ndarray:
        return np.diff(self.offsets)

    def n_windows(self, window: int, stride: int = 1) -> np.ndarray:
        """Windows per attempt at `stride` (those fully inside the attempt)."""
        return (self.lengths - window) // stride + 1

    def subset(self, index: np.ndarray) -> AttemptSet:
        """The attempts `index` (in that order), concatenated anew."""
        index = np.asarray(index, dtype=np.int64)
        lengths = self.lengths[index]
        offsets = np.concatenate([[0], np.cumsum(lengths)]).astype(np.int64)
        rows = ranges(self.offsets[index], lengths)
        return AttemptSet(
            ft=self.ft[rows],
            offsets=offsets,
            failure=self.failure[index],
            attempt_ids=self.attempt_ids[index],
            groups=self.groups[index],
        )


def attempt_set(store: StoreLike, experiment: str, window: int) -> AttemptSet:
    """The attempts of `experiment`, trimmed at contact, those with at least one window."""
    att = store.attempts
    for col in ("experiment", "success", "contact_index"):
        if col not in att.columns:
            raise ValueError(
                f"store attempts table lacks column '{col}' (see preempt/data/store.py); "
                "re-run `dvc repro preprocess`"
            )
    sel = np.flatnonzero((att["experiment"] == experiment).to_numpy())
    if len(sel) == 0:
        raise ValueError(f"store has no attempts of experiment '{experiment}'")
    offsets = np.asarray(store.offsets, dtype=np.int64)
    contact = att["contact_index"].to_numpy(dtype=np.int64)[sel]
    begin = offsets[sel] + np.clip(contact, 0, None)
    lengths = np.maximum(offsets[sel + 1] - begin, 0)
    no_contact = contact < 0  # the Store's marker for "no contact found"
    keep = (lengths >= window) & ~no_contact
    if not keep.all():
        log.warning(
            "'%s': %d of %d attempts have no window (%d without contact, %d shorter than "
            "%d samples after contact); dropped",
            experiment,
            int((~keep).sum()),
            len(sel),
            int(no_contact.sum()),
            int((~keep & ~no_contact).sum()),
            window,
        )
    if not keep.any():
        raise ValueError(
            f"no '{experiment}' attempt has a full window of {window} samples after contact; "
            "check data.window and the Store's contact_index"
        )
    sel, begin, lengths = sel[keep], begin[keep], lengths[keep]
    ids = att.index.to_numpy(dtype=np.int64)[sel]
    groups = att["episode"].to_numpy(dtype=np.int64)[sel] if "episode" in att.columns else ids
    ft = np.asarray(store.ft, dtype=np.float32)[ranges(begin, lengths)]
    return AttemptSet(
        ft=np.ascontiguousarray(ft),
        offsets=np.concatenate([[0], np.cumsum(lengths)]).astype(np.int64),
        failure=(~att["success"].to_numpy(dtype=bool)[sel]).astype(np.int64),
        attempt_ids=ids,
        groups=groups,
    )


def split(attempts: AttemptSet, val_fraction: float, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Seeded split of attempt indices into (train, val), by group, stratified by outcome.

    A group (episode, or the attempt itself) goes wholly to one side; its stratum is
    whether it contains a failure. Each stratum sends round(val_fraction * size) groups
    to validation (at least one when it has two or more).
    """
    if not 0.0 < val_fraction < 1.0:
        raise ValueError(f"train.val_fraction must lie in (0, 1), got {val_fraction}")
    rng = np.random.default_rng(seed)
    groups, inverse = np.unique(attempts.groups, return_inverse=True)
    has_failure = np.zeros(len(groups), dtype=bool)
    np.logical_or.at(has_failure, inverse, attempts.failure.astype(bool))
    val_groups = []
    for stratum in (False, True):
        members = rng.permutation(np.flatnonzero(has_failure == stratum))
        n_val = round(val_fraction * len(members))
        if len(members) >= 2:
            n_val = min(max(n_val, 1), len(members) - 1)
        val_groups.append(members[:n_val])
    is_val = np.isin(inverse, np.concatenate(val_groups))
    return np.flatnonzero(~is_val), np.flatnonzero(is_val)


def window_starts(attempts: AttemptSet, window: int, stride: int) -> tuple[np.ndarray, np.ndarray]:
    """(start row in the concatenation, attempt index) of every window at `stride`."""
    counts = attempts.n_windows(window, stride)
    owner = np.repeat(np.arange(len(attempts)), counts)
    local = np.arange(int(counts.sum())) - np.repeat(np.cumsum(counts) - counts, counts)
    return attempts.offsets[owner] + local * stride, owner


class TrainSteps(Dataset):
    """One item = one optimiser step: a stretch of F/T stream and the windows trained on.

    `sampling="stream"` with `segment` set (the default): the attempts are permuted
    (seeded by seed and epoch) and concatenated, and the stream is cut into segments of
    `segment` samples overlapping by window - 1, so that every window lies wholly in the
    segment that owns its start; a step trains on every window of its segment (the
    model's stream pass), windows that would straddle two attempts excluded. Every step
    has the same input shape (the last segment is zero-padded, its padding in no window),
    which matters on CPU: oneDNN builds a convolution primitive per input shape, and
    varying shapes halved the throughput. `segment` null: a step is a group of
    `attempts_per_step` whole attempts instead. `sampling="windows"`: the paper's
    mini-batches, `batch_size` random windows at a time, drawn without replacement from
    the windows of the current group of attempts. All see every window once per epoch.
    """

    def __init__(
        self,
        attempts: AttemptSet,
        window: int,
        stride: int,
        sampling: str,
        attempts_per_step: int,
        batch_size: int,
        seed: int,
        epoch: int,
        segment: int | None = None,
    ) -> None:
        if sampling not in ("stream", "windows"):
            raise ValueError(f"train.sampling must be 'stream' or 'windows', got {sampling!r}")
        if attempts_per_step < 1 or batch_size < 1 or stride < 1:
            raise ValueError("train.attempts_per_step, batch_size and stride must be >= 1")
        if segment is not None and segment < 2 * window:
            raise ValueError(f"train.segment ({segment}) must be at least 2 x window ({window})")
        self.attempts, self.window, self.stride = attempts, window, stride
        rng = np.random.default_rng([seed, epoch])
        order = rng.permutation(len(attempts))
        self.steps: list[tuple[np.ndarray, np.ndarray | None]] = []
        self.segment = segment if sampling == "stream" else None
        if self.segment is not None:
            self._plan_segments(attempts.subset(order), self.segment)
            return
        n_win = attempts.n_windows(window, stride)
        for lo in range(0, len(order), attempts_per_step):
            group = order[lo : lo + attempts_per_step]
            if sampling == "stream":
                self.steps.append((group, None))
                continue
            perm = rng.permutation(int(n_win[group].sum()))
            for b in range(0, len(perm), batch_size):
                self.steps.append((group, perm[b : b + batch_size]))

    def _plan_segments(self, stream: AttemptSet, segment: int) -> None:
        self.stream = stream
        starts, owner = window_starts(stream, self.window, self.stride)
        self.hop = segment - self.window + 1  # window starts owned by one segment
        seg_of = starts // self.hop  # starts ascend, so segments are contiguous runs
        ids, first = np.unique(seg_of, return_index=True)
        bounds = np.append(first, len(starts))
        self.segments = [
            (int(k), starts[bounds[j] : bounds[j + 1]], owner[bounds[j] : bounds[j + 1]])
            for j, k in enumerate(ids)
        ]

    def __len__(self) -> int:
        return len(self.segments) if self.segment is not None else len(self.steps)

    def __getitem__(self, i: int) -> dict[str, torch.Tensor]:
        if self.segment is not None:
            k, starts, owner = self.segments[i]
            lo = k * self.hop
            chunk = self.stream.ft[lo : lo + self.segment]
            x = np.zeros((chunk.shape[1], self.segment), dtype=np.float32)
            x[:, : len(chunk)] = chunk.T
            return {
                "x": torch.from_numpy(x),
                "starts": torch.from_numpy(starts - lo),
                "y": torch.from_numpy(self.stream.failure[owner]),
            }
        group, pick = self.steps[i]
        sub = self.attempts.subset(group)
        starts, owner = window_starts(sub, self.window, self.stride)
        if pick is not None:
            starts, owner = starts[pick], owner[pick]
        return {
            "x": torch.from_numpy(sub.ft.T.copy()),  # (C, P)
            "starts": torch.from_numpy(starts),
            "y": torch.from_numpy(sub.failure[owner]),
        }


class EvalAttempts(Dataset):
    """One item = one whole attempt, with every window at `stride` (for validation)."""

    def __init__(self, attempts: AttemptSet, window: int, stride: int) -> None:
        self.attempts, self.window, self.stride = attempts, window, stride

    def __len__(self) -> int:
        return len(self.attempts)

    def __getitem__(self, i: int) -> dict[str, torch.Tensor]:
        a, b = self.attempts.offsets[i], self.attempts.offsets[i + 1]
        n = (b - a - self.window) // self.stride + 1
        return {
            "x": torch.from_numpy(self.attempts.ft[a:b].T.copy()),
            "starts": torch.arange(n) * self.stride,
            "y": torch.full((n,), int(self.attempts.failure[i])),
            "attempt": torch.tensor(i),
        }


def limited(full: AttemptSet, max_attempts: int | None, seed: int) -> AttemptSet:
    """`full`, or a CI-sized subset of `max_attempts` of its attempts: a seeded,
    outcome-balanced choice (`train.max_attempts`; null = all)."""
    if max_attempts is None or max_attempts >= len(full):
        return full
    rng = np.random.default_rng(seed)
    by_outcome = [rng.permutation(np.flatnonzero(full.failure == k)) for k in (0, 1)]
    n_s = max_attempts // 2
    take = np.concatenate([by_outcome[0][:n_s], by_outcome[1][: max_attempts - n_s]])
    return full.subset(np.sort(take))


class WindowDataModule(pl.LightningDataModule):
    """Training/validation windows of one experiment of a Store, split by attempt."""

    def __init__(
        self,
        store: StoreLike,
        window: int = 350,
        experiment: str = "training",
        val_fraction: float = 0.2,
        seed: int = 0,
        sampling: str = "stream",
        attempts_per_step: int = 4,
        batch_size: int = 256,
        train_stride: int = 1,
        val_stride: int = 1,
        max_attempts: int | None = None,
        segment: int | None = None,
    ) -> None:
        super().__init__()
        self.segment = segment
        full = limited(attempt_set(store, experiment, window), max_attempts, seed)
        train_idx, val_idx = split(full, val_fraction, seed)
        self.train_set, self.val_set = full.subset(train_idx), full.subset(val_idx)
        self.window, self.seed = window, seed
        self.sampling, self.attempts_per_step, self.batch_size = (
            sampling,
            attempts_per_step,
            batch_size,
        )
        self.train_stride, self.val_stride = train_stride, val_stride
        mean = self.train_set.ft.mean(axis=0, dtype=np.float64)
        std = self.train_set.ft.std(axis=0, dtype=np.float64)
        self.channel_mean = mean.astype(np.float32)
        self.channel_std = np.where(std > 0, std, 1.0).astype(np.float32)
        log.info(
            "windows: %d train attempts (%d windows), %d val attempts (%d windows)",
            len(self.train_set),
            int(self.train_set.n_windows(window, train_stride).sum()),
            len(self.val_set),
            int(self.val_set.n_windows(window, val_stride).sum()),
        )

    def summary(self) -> dict[str, Any]:
        """Sizes of the split, for the metrics file."""
        return {
            "train_attempts": len(self.train_set),
            "val_attempts": len(self.val_set),
            "train_failures": int(self.train_set.failure.sum()),
            "val_failures": int(self.val_set.failure.sum()),
            "train_windows_per_epoch": int(
                self.train_set.n_windows(self.window, self.train_stride).sum()
            ),
            "val_windows": int(self.val_set.n_windows(self.window, self.val_stride).sum()),
            "val_attempt_ids": [int(i) for i in self.val_set.attempt_ids],
        }

    def train_dataloader(self) -> DataLoader:
        epoch = self.trainer.current_epoch if self.trainer is not None else 0
        steps = TrainSteps(
            self.train_set,
            self.window,
            self.train_stride,
            self.sampling,
            self.attempts_per_step,
            self.batch_size,
            self.seed,
            epoch,
            segment=self.segment,
        )
        return DataLoader(steps, batch_size=None, shuffle=False, num_workers=0)

    def val_dataloader(self) -> DataLoader:
        data = EvalAttempts(self.val_set, self.window, self.val_stride)
        return DataLoader(data, batch_size=None, shuffle=False, num_workers=0)
