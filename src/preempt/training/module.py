"""The LightningModule: a window classifier, its loss, and per-window/per-attempt metrics.

Loss: cross-entropy summed over the step's windows and divided by `batch_size` (the
paper's 256). With `sampling=windows` a step has 256 windows and this is the mean; with
`sampling=stream` a step holds all windows of a few whole attempts, and its gradient is
the sum of the gradients the paper's mini-batches would have at the same weights (the
linear-scaling rule), so one stream step stands in for ~n/256 paper steps.

Per-attempt outcome (validation): the mean P(failure) over the attempt's windows
(`attempt_*`), and the last window's P(failure) (`attempt_last_*`), thresholded at 0.5.

Validation is a function of the weights alone, so a re-run (or a resumed run on another
thread count) writes the same metrics and picks the same best epoch: each step's forward
runs on one thread (on the CPU, torch picks a convolution's implementation by the thread
count and MKL splits a GEMM's work by it, so the same weights gave other logits at
another count), and the epoch's numbers are reduced in float64 by numpy, in the loader's
(attempt) order, rather than by torch's thread pool.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any

import lightning.pytorch as pl
import numpy as np
import torch
import torch.nn.functional as nnf
from sklearn.metrics import balanced_accuracy_score, roc_auc_score
from torch import nn

from preempt.models.base import FAILURE, WindowClassifier


def binary_metrics(y: np.ndarray, p_fail: np.ndarray) -> dict[str, float | None]:
    """Accuracy, balanced accuracy and ROC AUC of P(failure) against labels (1 = failure)."""

    pred = (p_fail > 0.5).astype(int)
    both = len(np.unique(y)) == 2
    return {
        "acc": float((pred == y).mean()) if len(y) else None,
        "bacc": float(balanced_accuracy_score(y, pred)) if both else None,
        "auc": float(roc_auc_score(y, p_fail)) if both else None,
    }


def evaluation_metrics(
    y: np.ndarray, p_fail: np.ndarray, attempt: np.ndarray
) -> dict[str, float | None]:
    """Per-window and per-attempt (mean and last window) metrics, flat `val`-style keys."""
    out: dict[str, float | None] = {}
    for k, v in binary_metrics(y, p_fail).items():
        out[f"window_{k}"] = v
    ids, first, counts = np.unique(attempt, return_index=True, return_counts=True)
    mean_p = np.bincount(np.searchsorted(ids, attempt), weights=p_fail) / counts
    last = first + counts - 1  # windows of one attempt are contiguous and in time order
    for k, v in binary_metrics(y[first], mean_p).items():
        out[f"attempt_{k}"] = v
    for k, v in binary_metrics(y[first], p_fail[last]).items():
        out[f"attempt_last_{k}"] = v
    return out


@contextmanager
def one_thread() -> Iterator[None]:
    """Run the block on one intra-op thread (the count every machine has), then restore
    the caller's count: the block's floating-point results then do not depend on it."""
    before = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        yield
    finally:
        torch.set_num_threads(before)


@dataclass(frozen=True)
class StepOutputs:
    """One validation step (one attempt): per-window float64 cross-entropy, P(failure) as
    the detector emits it (float32 softmax, widened), labels and the attempt's index."""

    ce: np.ndarray
    p_fail: np.ndarray
    y: np.ndarray
    attempt: int


def validation_outputs(logits: torch.Tensor, y: torch.Tensor, attempt: int) -> StepOutputs:
    """A step's per-window outputs, as numpy arrays that no later torch kernel reduces."""
    logits = logits.detach()
    ce = nnf.cross_entropy(logits.double(), y, reduction="none")
    p_fail = torch.softmax(logits, dim=-1)[:, FAILURE]
    return StepOutputs(ce.numpy(), p_fail.double().numpy(), y.numpy(), attempt)


def epoch_metrics(steps: list[StepOutputs]) -> dict[str, float | None]:
    """Loss (the mean of the windows' cross-entropy, numpy's fixed-order float64 sum) and
    `evaluation_metrics` over every window of `steps`, in their order."""
    y = np.concatenate([s.y for s in steps])
    p_fail = np.concatenate([s.p_fail for s in steps])
    attempt = np.concatenate([np.full(len(s.y), s.attempt, dtype=np.int64) for s in steps])
    loss = float(np.mean(np.concatenate([s.ce for s in steps])))
    return {"loss": loss, **evaluation_metrics(y, p_fail, attempt)}


class Detector(nn.Module):
    """What is deployed: raw F/T windows (N, 6, window) -> [P(success), P(failure)]."""

    def __init__(self, model: WindowClassifier, mean: torch.Tensor, std: torch.Tensor) -> None:
        super().__init__()
        self.model = model
        self.register_buffer("mean", mean.reshape(1, -1, 1).clone())
        self.register_buffer("std", std.reshape(1, -1, 1).clone())

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return torch.softmax(self.model((x - self.mean) / self.std), dim=-1)


class WindowLitModule(pl.LightningModule):
    """Trains a `WindowClassifier` on the steps of `WindowDataModule`."""

    def __init__(
        self,
        model: WindowClassifier,
        optimizer: Callable[..., torch.optim.Optimizer],
        batch_size: int = 256,
        channel_mean: np.ndarray | None = None,
        channel_std: np.ndarray | None = None,
        seed: int = 0,
    ) -> None:
        super().__init__()
        self.seed = seed
        self.model = model
        self.optimizer_factory = optimizer
        self.batch_size = batch_size
        c = model.in_channels
        mean = torch.zeros(c) if channel_mean is None else torch.as_tensor(channel_mean)
        std = torch.ones(c) if channel_std is None else torch.as_tensor(channel_std)
        self.register_buffer("channel_mean", mean.float().reshape(1, c, 1))
        self.register_buffer("channel_std", std.float().reshape(1, c, 1))
        self._val: list[StepOutputs] = []
        self.last_val_metrics: dict[str, float | None] = {}

    def _logits(self, batch: dict[str, torch.Tensor]) -> torch.Tensor:
        x = (batch["x"][None] - self.channel_mean) / self.channel_std
        return self.model.window_logits(x, batch["starts"])

    def on_train_batch_start(self, batch: Any, batch_idx: int) -> None:
        # Dropout's random stream restarts from (seed, epoch) at each epoch's first step
        # (after the data loader drew its own seed), so a run resumed from an epoch's
        # checkpoint draws the masks the uninterrupted run drew: Lightning does not
        # checkpoint torch's RNG state.
        if batch_idx == 0:
            entropy = np.random.SeedSequence([self.seed, self.current_epoch]).generate_state(1)
            torch.manual_seed(int(entropy[0]))

    def training_step(self, batch: dict[str, torch.Tensor], batch_idx: int) -> torch.Tensor:
        logits = self._logits(batch)
        loss = nnf.cross_entropy(logits, batch["y"], reduction="sum") / self.batch_size
        n = float(len(batch["y"]))
        # train/loss is the objective (sum / batch_size); train/window_ce the per-window mean
        self.log("train/loss", loss, prog_bar=True, on_step=True, on_epoch=False)
        mean_ce = loss.detach() * self.batch_size / n
        self.log("train/window_ce", mean_ce, on_step=False, on_epoch=True, batch_size=int(n))
        return loss

    def validation_step(self, batch: dict[str, torch.Tensor], batch_idx: int) -> None:
        with one_thread():
            logits = self._logits(batch)
            self._val.append(validation_outputs(logits, batch["y"], int(batch["attempt"])))

    def on_validation_epoch_end(self) -> None:
        if not self._val:
            return
        metrics = epoch_metrics(self._val)
        self._val.clear()
        self.last_val_metrics = metrics
        for k, v in metrics.items():
            if v is not None:
                self.log(f"val/{k}", v, prog_bar=k in ("loss", "window_auc"))

    def configure_optimizers(self) -> torch.optim.Optimizer:
        return self.optimizer_factory(self.model.parameters())

    def detector(self) -> Detector:
        """The deployable detector (normalisation folded in), in eval mode."""
        det = Detector(self.model, self.channel_mean.flatten(), self.channel_std.flatten())
        return det.eval()
