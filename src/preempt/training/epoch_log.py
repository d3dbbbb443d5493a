"""Training progress a log file keeps, where no progress bar is shown.

Under `dvc repro` the stages train with `--no-progress`. A paper-size fit then ran for
many minutes without a line, and looked hung. `EpochLog` logs at most one INFO line
every `every_s` seconds at an epoch's end: the epoch, the monitored validation metric,
the time elapsed and an ETA from this run's epochs so far (a resumed run counts only its
own). A final line gives the epochs and time. It only reads the trainer's state.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable

import lightning.pytorch as pl
from lightning.pytorch.callbacks import Callback

from preempt.progress import duration_text

log = logging.getLogger(__name__)


class EpochLog(Callback):
    """Rate-limited epoch lines: 'paper_fcn fold_2: epoch 40/250, val/loss 0.412, ...'."""

    def __init__(
        self,
        desc: str,
        monitor: str,
        every_s: float = 30.0,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.desc, self.monitor, self.every_s, self.clock = desc, monitor, every_s, clock
        self._start = self._last = 0.0
        self._first_epoch = 0

    def on_train_start(self, trainer: pl.Trainer, pl_module: pl.LightningModule) -> None:
        self._start = self._last = self.clock()
        self._first_epoch = int(trainer.current_epoch)

    def _line(self, trainer: pl.Trainer, now: float) -> str:
        done, total = int(trainer.current_epoch) + 1, trainer.max_epochs
        value = trainer.callback_metrics.get(self.monitor)
        metric = "" if value is None else f", {self.monitor} {float(value):.4g}"
        elapsed = now - self._start
        line = f"{self.desc}: epoch {done}/{total}{metric}, {duration_text(elapsed)} elapsed"
        ran = done - self._first_epoch
        if total and total > 0 and ran > 0:
            line += f", ETA {duration_text(elapsed / ran * max(0, total - done))}"
        return line

    def on_train_epoch_end(self, trainer: pl.Trainer, pl_module: pl.LightningModule) -> None:
        now = self.clock()
        if now - self._last >= self.every_s:
            log.info("%s", self._line(trainer, now))
            self._last = now

    def on_train_end(self, trainer: pl.Trainer, pl_module: pl.LightningModule) -> None:
        ran = int(trainer.current_epoch) - self._first_epoch
        log.info("%s: %d epochs in %s", self.desc, ran, duration_text(self.clock() - self._start))
