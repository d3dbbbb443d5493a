"""A fit writes the same bytes when run again: every output file of the train stage's
entry point (`run_one`: the exported weights, the ONNX detector, the metrics JSON, the
DVCLive folder), compared byte for byte; and validating one set of weights gives the same
metrics at any thread count (a resumed run may validate on another count)."""

from __future__ import annotations

import warnings
from collections.abc import Iterator
from pathlib import Path

import lightning.pytorch as pl
import pytest
import torch
from builders import tiny_store

from preempt.models.fcn import DilatedFCN
from preempt.training.data import WindowDataModule
from preempt.training.module import WindowLitModule
from preempt.training.run import run_one

from .conftest import tiny_params

#: what the train stage writes and DVC hashes, relative to the run's folder. Lightning's
#: checkpoints (`WORK`) are not among them: they carry the fit's seconds (decision 0040
#: keeps them under models/.work, persisted but not hashed).
OUTPUTS = ("models", "metrics")
WORK = "work"


def output_files(root: Path) -> dict[str, bytes]:
    """Every file under the outputs of `root`, by its path relative to `root`."""
    return {
        p.relative_to(root).as_posix(): p.read_bytes()
        for top in OUTPUTS
        for p in sorted((root / top).rglob("*"))
        if p.is_file()
    }


def differing(a: Path, b: Path) -> list[str]:
    """The output files that differ between runs `a` and `b`, or are in only one of them."""
    fa, fb = output_files(a), output_files(b)
    return sorted(name for name in fa.keys() | fb.keys() if fa.get(name) != fb.get(name))


def _train(root: Path, store_dir: Path, threads: int, monkeypatch: pytest.MonkeyPatch) -> None:
    """One run of the train stage's entry point in `root`, with relative paths as dvc.yaml
    passes them (the metrics JSON lists the exported files by those paths)."""
    root.mkdir()
    monkeypatch.chdir(root)
    params = tiny_params("paper_fcn", f"train.threads={threads}", "train.trainer.max_epochs=3")
    run_one(
        params,
        store_dir,
        work_dir=Path(WORK),
        out_dir=Path("models/train"),
        metrics_path=Path("metrics/train.json"),
        live_dir=Path("metrics/train_live"),
        progress=False,
    )


@pytest.mark.parametrize("threads", [1, 2])
def test_a_fit_run_twice_writes_the_same_bytes(
    threads: int, store_dir: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    for run in ("a", "b"):
        _train(tmp_path / run, store_dir, threads, monkeypatch)
    names = output_files(tmp_path / "a").keys()
    assert {
        "models/train/model.pt",
        "models/train/detector.onnx",
        "metrics/train.json",
        "metrics/train_live/metrics.json",
        "metrics/train_live/plots/metrics/val/loss.tsv",
        "metrics/train_live/plots/metrics/val/window_auc.tsv",
    } <= names
    assert differing(tmp_path / "a", tmp_path / "b") == []


def test_the_comparison_names_each_file_that_differs_appears_or_vanishes(tmp_path: Path) -> None:
    for run in ("a", "b"):
        for name in ("models/model.pt", "metrics/train.json", "metrics/live/loss.tsv"):
            (tmp_path / run / name).parent.mkdir(parents=True, exist_ok=True)
            (tmp_path / run / name).write_bytes(b"0.9142929137\n")
    (tmp_path / "b" / "metrics/train.json").write_bytes(b"0.9142929145\n")
    (tmp_path / "b" / "metrics/live/loss.tsv").unlink()
    (tmp_path / "b" / "models/extra.onnx").write_bytes(b"")
    (tmp_path / "b" / WORK).mkdir()
    (tmp_path / "b" / WORK / "last.ckpt").write_bytes(b"seconds")  # not an output
    assert differing(tmp_path / "a", tmp_path / "b") == [
        "metrics/live/loss.tsv",
        "metrics/train.json",
        "models/extra.onnx",
    ]


@pytest.fixture
def restore_threads() -> Iterator[None]:
    before = torch.get_num_threads()
    yield
    torch.set_num_threads(before)


@pytest.mark.usefixtures("restore_threads")
def test_validation_of_one_network_does_not_depend_on_the_thread_count() -> None:
    """Attempts long enough that torch's convolutions take other kernels at 1 and at 2
    threads: before validation ran on one thread, its loss differed between them."""
    store = tiny_store({"training": 8}, min_len=800)
    metrics = []
    for threads in (1, 2):
        torch.manual_seed(0)
        lit = WindowLitModule(DilatedFCN(), torch.optim.SGD)
        dm = WindowDataModule(store, val_fraction=0.5, segment=None)
        torch.set_num_threads(threads)
        trainer = pl.Trainer(
            logger=False,
            enable_checkpointing=False,
            enable_progress_bar=False,
            enable_model_summary=False,
        )
        with warnings.catch_warnings():  # Lightning: no workers in the validation loader
            warnings.simplefilter("ignore")
            trainer.validate(lit, datamodule=dm, verbose=False)
        assert torch.get_num_threads() == threads  # validation restored the caller's count
        metrics.append(lit.last_val_metrics)
    assert metrics[0]["loss"] is not None
    assert metrics[0] == metrics[1]
