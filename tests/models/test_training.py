"""Training through the real Lightning Trainer on tiny data: smoke, determinism, resume,
export, the rivals, the `train` and `zoo_train` stages (fit only: no rule, no seconds in
their outputs) and a Hydra sweep of the train module with the aggregation."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import onnxruntime as ort
import pytest
import torch
import yaml
from builders import TINY_ZOO_OVERRIDES

from preempt import config
from preempt.cli import main as cli_main
from preempt.data.store import Store
from preempt.io import MARKER
from preempt.training.fit import FIT_SECONDS, export, fit
from preempt.training.run import VAL_ATTEMPTS

from .conftest import tiny_params

VAL_KEYS = {
    f"val_{scope}_{m}"
    for scope in ("window", "attempt", "attempt_last")
    for m in ("acc", "bacc", "auc")
}


def _last_weights(work: Path) -> dict[str, torch.Tensor]:
    state = torch.load(work / "checkpoints" / "last.ckpt", map_location="cpu", weights_only=True)
    return state["state_dict"]


def test_two_epoch_smoke_training_reports_window_and_attempt_metrics(
    store: Store, tmp_path: Path
) -> None:
    params = tiny_params()
    metrics, lit = fit(params, store, tmp_path / "w", live_dir=tmp_path / "live", progress=False)
    assert metrics["epochs"] == 2 and metrics["global_steps"] == 6
    assert metrics["parameters"] == 63992
    assert metrics.keys() >= VAL_KEYS
    assert 0.0 <= metrics["val_window_acc"] <= 1.0
    assert metrics["train_attempts"] + metrics["val_attempts"] == 16
    assert (tmp_path / "w" / "checkpoints" / "best.ckpt").exists()
    live = json.loads((tmp_path / "live" / "metrics.json").read_text())
    assert "val" in live and "loss" in live["val"]
    assert list((tmp_path / "live" / "plots" / "metrics").rglob("loss.tsv"))
    # the exported detector (ONNX) gives the torch detector's probabilities
    paths = export(lit, params, tmp_path / "out")
    x = np.random.default_rng(0).normal(size=(4, 6, 350)).astype(np.float32)
    session = ort.InferenceSession(str(paths[1]))
    onnx_p = session.run(None, {"ft_window": x})[0]
    with torch.no_grad():
        torch_p = lit.detector()(torch.from_numpy(x)).numpy()
    np.testing.assert_allclose(onnx_p, torch_p, atol=1e-5)
    np.testing.assert_allclose(onnx_p.sum(axis=1), 1.0, atol=1e-5)
    saved = torch.load(paths[0], weights_only=True)
    assert saved["model"]["name"] == "paper_fcn"


def test_same_seed_gives_same_weights_and_metrics(store: Store, tmp_path: Path) -> None:
    params = tiny_params("khanna_fcn")
    m1, _ = fit(params, store, tmp_path / "a", progress=False)
    m2, _ = fit(params, store, tmp_path / "b", progress=False)
    w1, w2 = _last_weights(tmp_path / "a"), _last_weights(tmp_path / "b")
    assert all(torch.equal(w1[k], w2[k]) for k in w1)
    drop = {FIT_SECONDS}
    assert {k: v for k, v in m1.items() if k not in drop} == {
        k: v for k, v in m2.items() if k not in drop
    }
    _m3, _ = fit(tiny_params("khanna_fcn", "seed=1"), store, tmp_path / "c", progress=False)
    w3 = _last_weights(tmp_path / "c")
    assert not all(torch.equal(w1[k], w3[k]) for k in w1)


def test_interrupted_run_resumes_from_last_checkpoint(store: Store, tmp_path: Path) -> None:
    fit(tiny_params("khanna_fcn"), store, tmp_path / "straight", progress=False)
    one = tiny_params("khanna_fcn", "train.trainer.max_epochs=1")
    fit(one, store, tmp_path / "resumed", progress=False)  # "interrupted" after epoch 1
    metrics, _ = fit(tiny_params("khanna_fcn"), store, tmp_path / "resumed", progress=False)
    assert metrics["global_steps"] == 6
    w_straight, w_resumed = (
        _last_weights(tmp_path / "straight"),
        _last_weights(tmp_path / "resumed"),
    )
    assert all(torch.equal(w_straight[k], w_resumed[k]) for k in w_straight)


def test_last_checkpoint_is_the_last_epoch_not_the_best(store: Store, tmp_path: Path) -> None:
    """The best epoch is the first here (monitoring the *highest* validation loss), so a
    `last.ckpt` refreshed only on a new best would hold epoch 0 and a resume would redo
    everything after it."""
    params = tiny_params("khanna_fcn", "train.trainer.max_epochs=3", "train.monitor_mode=max")
    fit(params, store, tmp_path, progress=False)
    load = {"map_location": "cpu", "weights_only": True}
    best = torch.load(tmp_path / "checkpoints" / "best.ckpt", **load)
    last = torch.load(tmp_path / "checkpoints" / "last.ckpt", **load)
    assert last["epoch"] == 2 and best["epoch"] < last["epoch"]
    metrics, _ = fit(params, store, tmp_path, progress=False)  # a rerun only resumes
    assert metrics["global_steps"] == 9


def test_export_is_byte_reproducible(store: Store, tmp_path: Path) -> None:
    _, lit = fit(tiny_params("khanna_fcn", "train.trainer.max_epochs=1"), store, tmp_path / "w")
    params = tiny_params("khanna_fcn")
    (tmp_path / "a").mkdir()
    (tmp_path / "b").mkdir()
    export(lit, params, tmp_path / "a")
    export(lit, params, tmp_path / "b")
    for name in ("model.pt", "detector.onnx"):
        assert (tmp_path / "a" / name).read_bytes() == (tmp_path / "b" / name).read_bytes()


def test_checkpoints_of_other_parameters_are_not_resumed(store: Store, tmp_path: Path) -> None:
    fit(tiny_params("khanna_fcn", "train.trainer.max_epochs=1"), store, tmp_path, progress=False)
    metrics, _ = fit(tiny_params("paper_fcn"), store, tmp_path, progress=False)
    assert metrics["global_steps"] == 6  # trained from scratch, not resumed
    assert metrics["parameters"] == 63992


def test_checkpoints_of_other_data_are_not_resumed(store: Store, tmp_path: Path) -> None:
    """`dvc exp run -S dataset=sim` keeps the work dir of the real data's finished run: a
    checkpoint trained on other attempts must be discarded, not "resumed" at its end."""
    from .conftest import tiny_store

    done = tiny_params("khanna_fcn")
    fit(done, store, tmp_path, progress=False)
    again, _ = fit(done, store, tmp_path, progress=False)
    assert again["global_steps"] == 6  # same data: the finished run is only resumed
    old = _last_weights(tmp_path)
    other, _ = fit(done, tiny_store(seed=1), tmp_path, progress=False)
    assert other["global_steps"] == 6
    new = _last_weights(tmp_path)  # trained afresh on the other attempts
    assert not all(torch.equal(old[k], new[k]) for k in old)


def test_fcn_learns_the_failure_cue(store: Store, tmp_path: Path) -> None:
    """A real learning check: Adam for a few epochs separates the synthetic outcomes."""
    params = tiny_params(
        "paper_fcn",
        "model.standardize=true",
        "model.optimizer._target_=torch.optim.Adam",
        "~model.optimizer.momentum",
        "model.optimizer.lr=0.003",
        "train.trainer.max_epochs=6",
        "train.trainer.limit_train_batches=null",
        "train.attempts_per_step=1",
        "train.segment=null",
    )
    metrics, _ = fit(params, store, tmp_path / "w", progress=False)
    assert metrics["val_window_auc"] > 0.9
    assert metrics["val_attempt_auc"] > 0.9


@pytest.mark.parametrize("name", ["gru", "transformer", "minirocket"])
def test_rivals_train_and_report_the_same_metrics(name: str, store: Store, tmp_path: Path) -> None:
    extra = ["model.net.n_kernels=84"] if name == "minirocket" else []
    metrics, _ = fit(tiny_params(name, *extra), store, tmp_path / "w", progress=False)
    assert metrics["model"] == name
    assert metrics.keys() >= VAL_KEYS


def _no_clock_nor_rule(metrics: dict) -> None:
    """A fit stage's metrics: neither seconds (the timings record's) nor the rule's numbers
    (the evaluation stages')."""
    assert not [k for k in metrics if "wall" in k or k.startswith(("test_", "detect_"))]
    assert not [k for k in metrics if k.startswith(("val_detect", "val_eq"))]


def _train_argv(store_dir: Path, tmp_path: Path) -> list[str]:
    params_file = tmp_path / "params.yaml"
    params_file.write_text(config.dump_params(tiny_params()))
    return [
        "train",
        "--store", str(store_dir),
        "--params", str(params_file),
        "--out", str(tmp_path / "models"),
        "--work-dir", str(tmp_path / "ckpt"),
        "--metrics", str(tmp_path / "metrics" / "train.json"),
        "--live-dir", str(tmp_path / "live"),
        "--no-progress",
    ]  # fmt: skip


def test_train_stage_writes_the_model_and_its_metrics(store_dir: Path, tmp_path: Path) -> None:
    record = tmp_path / "timings" / "train.json"
    assert cli_main([*_train_argv(store_dir, tmp_path), "--timings", str(record)]) == 0
    exported = {p.name for p in (tmp_path / "models").iterdir()}
    assert exported == {"model.pt", "detector.onnx", MARKER}
    metrics = json.loads((tmp_path / "metrics" / "train.json").read_text())
    assert metrics["model"] == "paper_fcn" and metrics.keys() >= VAL_KEYS
    assert metrics["parameters"] == 63992
    _no_clock_nor_rule(metrics)
    timed = json.loads(record.read_text())
    assert timed["stage"] == "train" and timed["seconds"]["total"] > 0
    assert (tmp_path / "live" / "metrics.json").is_file()
    assert not (tmp_path / "results").exists()  # the rows are the report stage's


def test_zoo_train_stage_only_fits_and_times_itself(store_dir: Path, tmp_path: Path) -> None:
    params_file = tmp_path / "params.yaml"
    params_file.write_text(config.dump_params(config.compose(TINY_ZOO_OVERRIDES)))
    metrics, record = tmp_path / "khanna_fcn.json", tmp_path / "timings" / "khanna_fcn.json"
    argv = ["zoo_train", "khanna_fcn", "--store", str(store_dir), "--params", str(params_file)]
    argv += ["--out", str(tmp_path / "zoo"), "--metrics", str(metrics), "--no-progress"]
    assert cli_main([*argv, "--timings", str(record)]) == 0
    _no_clock_nor_rule(json.loads(metrics.read_text()))
    timed = json.loads(record.read_text())
    assert timed["stage"] == "zoo_train@khanna_fcn"
    assert timed["seconds"]["total"] >= timed["seconds"]["fit"] > 0
    assert (tmp_path / "zoo" / "model.pt").is_file()


@pytest.mark.parametrize("flag", ["--store", "--work-dir", "--live-dir", "--params"])
def test_train_stage_requires_every_path(flag: str, store_dir: Path, tmp_path: Path) -> None:
    argv = _train_argv(store_dir, tmp_path)
    at = argv.index(flag)
    with pytest.raises(SystemExit) as exit_info:
        cli_main(argv[:at] + argv[at + 2 :])
    assert exit_info.value.code == 2  # argparse: a required argument is missing
    assert not (tmp_path / "models").exists()


@pytest.mark.slow  # over ~7 s: make test runs it, make check does not
def test_multirun_grid_and_aggregation(store_dir: Path, tmp_path: Path) -> None:
    sweep = tmp_path / "sweep"
    cmd = [
        sys.executable, "-m", "preempt.stages.train", "-m",
        "model=paper_fcn,khanna_fcn", "seed=0", "train=ci", "train.max_attempts=null",
        "train.threads=1", "train.trainer.max_epochs=1", "train.trainer.limit_train_batches=2",
        f"+store={store_dir}", f"hydra.sweep.dir={sweep}",
    ]  # fmt: skip
    done = subprocess.run(cmd, cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr[-2000:]
    jobs = sorted(sweep.glob("*/metrics.json"))
    assert [json.loads(j.read_text())["model"] for j in jobs] == ["paper_fcn", "khanna_fcn"]
    for job in jobs:  # what an evaluation of the job's export needs, beside it
        _no_clock_nor_rule(json.loads(job.read_text()))
        assert (job.parent / "model" / "model.pt").is_file()
        assert json.loads((job.parent / VAL_ATTEMPTS).read_text())["val_attempt_ids"]
    assert yaml.safe_load((sweep / "multirun.yaml").read_text())["hydra"]["mode"] == "MULTIRUN"
    assert cli_main(["train_aggregate", str(sweep), "--out", str(sweep)]) == 0
    summary = (sweep / "summary.md").read_text()
    assert "| model=khanna_fcn | 1 |" in summary and "| model=paper_fcn | 1 |" in summary
    assert (sweep / "summary.png").stat().st_size > 1000


def test_model_epoch_cap_and_stride_precedence() -> None:
    from preempt.training.fit import _stride, _trainer_kwargs

    gru = config.compose(["model=gru"])
    assert _trainer_kwargs(gru["train"], gru["model"])["max_epochs"] == 20
    ci = config.compose(["model=gru", "train=ci"])
    assert _trainer_kwargs(ci["train"], ci["model"])["max_epochs"] == 2
    assert _stride(ci["train"], ci["model"], "train_stride") == 25  # the model's
    assert _stride(ci["train"], ci["model"], "val_stride") == 5  # train=ci's
    paper = config.compose([])
    assert _trainer_kwargs(paper["train"], paper["model"])["max_epochs"] == 250
    assert _stride(paper["train"], paper["model"], "train_stride") == 1
