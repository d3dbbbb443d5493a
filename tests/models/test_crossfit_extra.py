"""Issue 17's extra-data ablation: the preemptive experiment's attempts its recorded
detector let run join every fold's training, never its out-of-fold set; stage
crossfit_extra fits the folds, crossfit_extra_eval compares the two cross-fits paired."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest
from builders import TINY_ZOO_OVERRIDES, tiny_store

from preempt import config
from preempt.analysis import oof
from preempt.cli import main
from preempt.data import folds
from preempt.data.store import Store
from preempt.training import crossfit, extra_data

OVERRIDES = [
    *TINY_ZOO_OVERRIDES,
    "zoo.budgets.khanna_fcn.train.max_attempts=null",
    "zoo.policies.bootstrap.replicates=50",
]


def _store() -> Store:
    """Training 12, reactive 6, preemptive 8 attempts; preemptive 1, 3 and 5 preempted."""
    store = tiny_store({"training": 12, "reactive": 6, "preemptive": 8}, min_len=420)
    decision = np.where(store.attempts["success"], "success", "none").astype(object)
    preemptive = np.flatnonzero((store.attempts["experiment"] == "preemptive").to_numpy())
    decision[preemptive[[1, 3, 5]]] = extra_data.PREEMPTED
    store.attempts["detector_decision"] = decision
    return store


def test_completed_attempts_are_the_not_preempted_ones() -> None:
    store = _store()
    ids = extra_data.completed_ids(store, "preemptive", 350)
    preemptive = store.ids("preemptive")
    assert ids.tolist() == sorted(set(preemptive) - set(preemptive[[1, 3, 5]]))
    view = extra_data.as_training(store, ids, "training")
    assert set(view.ids("training")) == set(store.ids("training")) | set(ids)
    assert (store.attempts.loc[ids, "experiment"] == "preemptive").all()  # not mutated


def test_extra_attempts_are_trained_on_by_every_fold_and_never_held_out() -> None:
    params = config.compose(OVERRIDES)
    store = _store()
    plain = crossfit.plan(params, store, 3, 0, None)
    extra = np.array([100, 101], dtype=np.int64)
    plan = dataclasses.replace(plain, extra_ids=extra)
    for f in range(plan.k):
        assert set(extra) <= set(plan.train_ids(f))
        assert not set(extra) & set(plan.held_ids(f))
        assert set(plan.train_ids(f)) - set(extra) == set(plain.train_ids(f))


def _argv(root: Path) -> dict[str, list[str]]:
    """The three stages' command lines: the plain cross-fit and its evaluation, the arm's
    fit and the arm's evaluation against the plain one."""
    p = ["--params", str(root / "params.yaml"), "--store", str(root / "store")]
    base, extra = str(root / "base"), str(root / "extra")
    base_traces = str(root / "base.npz")
    return {
        "base": [
            "crossfit", "khanna_fcn", *p, "--out", base,
            "--work-dir", str(root / "ck_base"), "--no-progress",
        ],
        "base_eval": [
            "crossfit_eval", "khanna_fcn", *p, "--models", base,
            "--traces", base_traces, "--metrics", str(root / "base.json"),
        ],
        "extra": [
            "crossfit_extra", "khanna_fcn", *p, "--base-models", base, "--out", extra,
            "--work-dir", str(root / "ck_extra"), "--no-progress",
        ],
        "extra_eval": [
            "crossfit_extra_eval", "khanna_fcn", *p, "--base-models", base,
            "--base-traces", base_traces, "--models", extra,
            "--traces", str(root / "extra.npz"), "--metrics", str(root / "extra.json"),
        ],
    }  # fmt: skip


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    root = tmp_path_factory.mktemp("extra")
    _store().save(root / "store")
    (root / "params.yaml").write_text(config.dump_params(config.compose(OVERRIDES)))
    for argv in _argv(root).values():
        assert main(argv) == 0, argv[0]
    return root


def test_the_stage_compares_both_cross_fits_on_the_same_attempts(run_dir: Path) -> None:
    metrics = json.loads((run_dir / "extra.json").read_text())
    assert metrics["extra"] == {
        "experiment": "preemptive",
        "selection": "not preempted by the experiment's recorded detector, full window",
        "attempts": 5,
        "successes": 4,
        "failures": 1,
    }
    assert metrics["folds"] == 3 and "wall" not in json.dumps(metrics)
    plan, _fits = folds.load(run_dir / "extra")
    assert plan.extra_ids.size == 5
    base, extra = oof.load(run_dir / "base.npz"), oof.load(run_dir / "extra.npz")
    assert np.array_equal(base.traces.attempt_ids, extra.traces.attempt_ids)
    assert np.array_equal(base.fold, extra.fold)
    assert not np.allclose(base.traces.probs, extra.traces.probs)  # other training data
    for part, n in (("training", 12), ("verification", 6)):
        assert metrics[part]["attempts"] == n
        diff = metrics[part]["extra_minus_base"]["eq1"]
        values = (metrics[part]["extra"]["eq1"]["value_s"], metrics[part]["base"]["eq1"]["value_s"])
        if None not in values:
            assert diff["value_s"] == pytest.approx(values[0] - values[1])
    assert sorted(p.name for p in (run_dir / "extra").iterdir() if p.is_dir()) == [
        "fold_0",
        "fold_1",
        "fold_2",
    ]
    assert (run_dir / "ck_extra").is_dir()


def test_a_base_of_other_folds_is_refused_before_training(run_dir: Path, tmp_path: Path) -> None:
    plan, fits = folds.load(run_dir / "base")
    other = tmp_path / "base"
    other.mkdir()
    folds.save(other, dataclasses.replace(plan, fold=(plan.fold + 1) % plan.k), fits)
    argv = _argv(run_dir)["extra"]
    argv[argv.index("--base-models") + 1] = str(other)
    argv[argv.index("--out") + 1] = str(tmp_path / "o")
    argv[argv.index("--work-dir") + 1] = str(tmp_path / "w")
    assert main(argv) == 2
    assert not (tmp_path / "o").exists() and not (tmp_path / "w").exists()


def test_base_traces_of_other_attempts_are_refused(run_dir: Path, tmp_path: Path) -> None:
    base = oof.load(run_dir / "base.npz")
    oof.save(
        tmp_path / "other.npz",
        oof.OutOfFold(base.traces.subset(np.arange(6)), base.fold[:6], base.header),
    )
    argv = _argv(run_dir)["extra_eval"]
    argv[argv.index("--base-traces") + 1] = str(tmp_path / "other.npz")
    argv[argv.index("--traces") + 1] = str(tmp_path / "t.npz")
    argv[argv.index("--metrics") + 1] = str(tmp_path / "m.json")
    assert main(argv) == 2
    assert not (tmp_path / "t.npz").exists() and not (tmp_path / "m.json").exists()
