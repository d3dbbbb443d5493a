"""Training progress as log lines where no bar is shown (`--no-progress`, dvc repro)."""

from __future__ import annotations

import logging
from pathlib import Path
from types import SimpleNamespace

import pytest

from preempt.data.store import Store
from preempt.training.epoch_log import EpochLog
from preempt.training.fit import fit

from .conftest import tiny_params


class Clock:
    def __init__(self) -> None:
        self.now = 0.0

    def __call__(self) -> float:
        return self.now


def _trainer(epoch: int, loss: float | None = 0.5) -> SimpleNamespace:
    metrics = {} if loss is None else {"val_loss": loss}
    return SimpleNamespace(current_epoch=epoch, max_epochs=10, callback_metrics=metrics)


def test_lines_are_rate_limited_and_carry_an_eta(caplog: pytest.LogCaptureFixture) -> None:
    caplog.set_level(logging.INFO, logger="preempt.training.epoch_log")
    clock = Clock()
    cb = EpochLog("khanna_fcn (fold_0)", "val_loss", every_s=30.0, clock=clock)
    cb.on_train_start(_trainer(2), None)  # resumed after 2 epochs
    for epoch, t in ((2, 10.0), (3, 31.0), (4, 40.0), (5, 65.0)):
        clock.now = t
        cb.on_train_epoch_end(_trainer(epoch), None)
    lines = [r.getMessage() for r in caplog.records]
    assert lines == [
        "khanna_fcn (fold_0): epoch 4/10, val_loss 0.5, 31 s elapsed, ETA 1 min 33 s",
        "khanna_fcn (fold_0): epoch 6/10, val_loss 0.5, 1 min 5 s elapsed, ETA 1 min 5 s",
    ]


def test_a_fit_without_a_bar_logs_its_epochs(
    store: Store, tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    caplog.set_level(logging.INFO, logger="preempt.training.epoch_log")
    fit(tiny_params("khanna_fcn"), store, tmp_path / "w", progress=False)
    (line,) = [r.getMessage() for r in caplog.records if r.name == "preempt.training.epoch_log"]
    assert line.startswith("khanna_fcn: 2 epochs in ")
    caplog.clear()
    fit(tiny_params("khanna_fcn"), store, tmp_path / "bar", progress=True)
    assert not [r for r in caplog.records if r.name == "preempt.training.epoch_log"]
