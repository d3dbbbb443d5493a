"""Issue 17's pretraining ablation: a network fitted on the simulator's attempts starts
every fold's fit of the plain cross-fit's folds (stage crossfit_pretrain); stage
crossfit_pretrain_eval compares the two cross-fits paired."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import torch
from builders import TINY_ZOO_OVERRIDES, tiny_store

from preempt import config
from preempt.analysis import oof
from preempt.cli import main
from preempt.data.synthetic import make_dataset
from preempt.detect.scorer import load_scorer
from preempt.training import pretrain

OVERRIDES = [
    *TINY_ZOO_OVERRIDES,
    "zoo.budgets.khanna_fcn.train.max_attempts=null",
    "zoo.policies.bootstrap.replicates=50",
]
SIM_LABELS = (0, 1, 1, 0, 1, 0, 0, 1)


def _fit(root: Path, stage: str, out: str, *extra: str) -> list[str]:
    p = ["--params", str(root / "params.yaml"), "--store", str(root / "store"), "--no-progress"]
    return [
        stage,
        "khanna_fcn",
        *p,
        "--out",
        str(root / out),
        "--work-dir",
        str(root / f"ck_{out}"),
        *extra,
    ]


def _eval(root: Path, stage: str, models: str, *extra: str) -> list[str]:
    p = ["--params", str(root / "params.yaml"), "--store", str(root / "store")]
    paths = ["--models", str(root / models), "--traces", str(root / f"{models}.npz")]
    return [stage, "khanna_fcn", *p, *paths, "--metrics", str(root / f"{models}.json"), *extra]


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    root = tmp_path_factory.mktemp("pretrain")
    tiny_store({"training": 12, "reactive": 6}, min_len=420).save(root / "store")
    (root / "params.yaml").write_text(config.dump_params(config.compose(OVERRIDES)))
    sim = make_dataset(root / "sim", labels={"training": SIM_LABELS})
    assert main(_fit(root, "crossfit", "base")) == 0
    assert main(_eval(root, "crossfit_eval", "base")) == 0
    base = ["--base-models", str(root / "base")]
    assert main(_fit(root, "crossfit_pretrain", "pre", "--sim-raw", str(sim.tree), *base)) == 0
    base += ["--base-traces", str(root / "base.npz")]
    assert main(_eval(root, "crossfit_pretrain_eval", "pre", *base)) == 0
    return root


def test_the_simulated_attempts_are_read_as_training_attempts(tmp_path: Path) -> None:
    sim = make_dataset(tmp_path, labels={"training": SIM_LABELS})
    store = pretrain.simulated_store(sim.tree, config.compose([])["data"])
    assert set(store.attempts["experiment"]) == {"training"}
    assert store.attempts["success"].tolist() == [bool(x) for x in SIM_LABELS]


def test_the_stage_compares_both_cross_fits_on_the_same_attempts(run_dir: Path) -> None:
    metrics = json.loads((run_dir / "pre.json").read_text())
    assert metrics["pretrain"]["sim_attempts"] == len(SIM_LABELS)
    assert metrics["pretrain"]["sim_successes"] == sum(SIM_LABELS)
    assert metrics["pretrain"]["epochs"] >= 1 and "wall" not in json.dumps(metrics)
    base, pre = oof.load(run_dir / "base.npz"), oof.load(run_dir / "pre.npz")
    assert np.array_equal(base.traces.attempt_ids, pre.traces.attempt_ids)
    assert np.array_equal(base.fold, pre.fold)
    assert not np.allclose(base.traces.probs, pre.traces.probs)  # other starting weights
    for part, n in (("training", 12), ("verification", 6)):
        assert metrics[part]["attempts"] == n
        diff = metrics[part]["pretrained_minus_base"]["eq1"]
        values = (
            metrics[part]["pretrained"]["eq1"]["value_s"],
            metrics[part]["base"]["eq1"]["value_s"],
        )
        if None not in values:
            assert diff["value_s"] == pytest.approx(values[0] - values[1])
    assert {"base", "pretrained"} == set(metrics["oof"])
    folders = sorted(p.name for p in (run_dir / "pre").iterdir() if p.is_dir())
    assert folders == ["fold_0", "fold_1", "fold_2", "pretrain"]


def test_the_pretrained_model_is_not_a_fold_model(run_dir: Path) -> None:
    """The export of the pretrained network differs from every fold's (each was then
    fine-tuned on real attempts)."""
    pre = torch.load(run_dir / "pre" / "pretrain" / "model.pt", weights_only=True)
    for f in range(3):
        fold = torch.load(run_dir / "pre" / f"fold_{f}" / "model.pt", weights_only=True)
        assert any(
            not torch.equal(pre["state_dict"][k], fold["state_dict"][k]) for k in pre["state_dict"]
        )
    assert load_scorer(run_dir / "pre" / "pretrain").window == 350


def test_a_missing_simulated_folder_is_one_line_naming_the_stage(
    run_dir: Path, tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    base = ["--base-models", str(run_dir / "base")]
    argv = _fit(run_dir, "crossfit_pretrain", "x", "--sim-raw", str(tmp_path / "none"), *base)
    argv[argv.index("--out") + 1] = str(tmp_path / "o")
    argv[argv.index("--work-dir") + 1] = str(tmp_path / "w")
    assert main(argv) == 2
    (message,) = [r.getMessage() for r in caplog.records if r.levelname == "ERROR"]
    assert "\n" not in message and "dvc repro collect" in message
    assert not (tmp_path / "o").exists()


def test_minirocket_is_refused_before_any_training(
    run_dir: Path, tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    argv = _fit(run_dir, "crossfit_pretrain", "x", "--sim-raw", str(tmp_path / "none"))
    argv[1] = "minirocket"
    argv += ["--base-models", str(tmp_path / "b")]
    argv[argv.index("--work-dir") + 1] = str(tmp_path / "w")
    assert main(argv) == 2
    (message,) = [r.getMessage() for r in caplog.records if r.levelname == "ERROR"]
    assert "minirocket" in message and "no network weights" in message
    assert not (tmp_path / "w").exists()
