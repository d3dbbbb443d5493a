"""`fit` from given weights (fine-tuning), its training time across resumes, and
MiniRocket's `train.max_attempts`."""

from __future__ import annotations

from pathlib import Path

import pytest
import torch

from preempt.data.store import Store
from preempt.training.fit import fit, run_fingerprint
from preempt.training.pretrain import net_state

from .conftest import tiny_params

FROZEN = "model.optimizer.lr=0.0"  # SGD without a step size: the weights stay where they start


def _same(a: dict[str, torch.Tensor], b: dict[str, torch.Tensor]) -> bool:
    return a.keys() == b.keys() and all(torch.equal(a[k], b[k]) for k in a)


def test_a_fit_starts_from_the_given_weights(store: Store, tmp_path: Path) -> None:
    _, other = fit(tiny_params("khanna_fcn", "seed=7"), store, tmp_path / "a", progress=False)
    start = net_state(other)
    frozen = tiny_params("khanna_fcn", FROZEN, "train.trainer.max_epochs=1")
    _, tuned = fit(frozen, store, tmp_path / "b", progress=False, init_state=start)
    assert _same(net_state(tuned), start)
    _, scratch = fit(frozen, store, tmp_path / "c", progress=False)
    assert not _same(net_state(scratch), start)  # the seeded initialisation otherwise


def test_a_checkpoint_from_other_starting_weights_is_not_resumed(
    store: Store, tmp_path: Path
) -> None:
    params = tiny_params("khanna_fcn")
    _, other = fit(tiny_params("khanna_fcn", "seed=7"), store, tmp_path / "a", progress=False)
    start = net_state(other)
    assert run_fingerprint(params, store) != run_fingerprint(params, store, start)
    fit(params, store, tmp_path / "w", progress=False)  # from scratch, finished
    metrics, _ = fit(params, store, tmp_path / "w", progress=False, init_state=start)
    assert metrics["global_steps"] == 6  # trained again from `start`, not "resumed"


def test_minirocket_has_no_weights_to_start_from(store: Store, tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="no network weights"):
        fit(tiny_params("minirocket"), store, tmp_path, progress=False, init_state={})
    with pytest.raises(ValueError, match="no weights"):
        net_state(object())


def test_a_resumed_fit_reports_the_whole_training_time(store: Store, tmp_path: Path) -> None:
    """Resuming a finished run trains nothing; its fit_wall_s is still the first run's
    training time (carried in the checkpoint), not the resume's own seconds."""
    params = tiny_params("khanna_fcn", "train.trainer.max_epochs=3")
    first, _ = fit(params, store, tmp_path, progress=False)
    again, _ = fit(params, store, tmp_path, progress=False)
    assert again["global_steps"] == first["global_steps"]
    assert again["fit_wall_s"] >= 0.8 * first["fit_wall_s"]


def test_minirocket_takes_train_max_attempts(store: Store, tmp_path: Path) -> None:
    limited, _ = fit(tiny_params("minirocket", "train.max_attempts=6"), store, tmp_path)
    assert limited["train_attempts"] + limited["val_attempts"] == 6
    full, _ = fit(tiny_params("minirocket"), store, tmp_path)
    assert full["train_attempts"] + full["val_attempts"] > 6
