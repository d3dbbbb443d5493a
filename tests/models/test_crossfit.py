"""K-fold cross-fitting on tiny data: folds, honesty (a fold never sees its own attempts),
out-of-fold traces scored from the exported fold models, the fold ensemble, and the files
of stages `crossfit` (fitting) and `crossfit_eval` (the traces and calibration)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import torch
import yaml
from builders import tiny_store

from preempt import config
from preempt.analysis import calibration, oof
from preempt.analysis.zoo import build_traces
from preempt.cli import main as cli_main
from preempt.data import folds
from preempt.data.store import Store
from preempt.detect.ensemble import EnsembleScorer, load_ensemble
from preempt.detect.rule import DecisionRule
from preempt.detect.scorer import load_scorer
from preempt.io import MARKER
from preempt.paths import PROJECT_ROOT
from preempt.stages.crossfit import export
from preempt.training import crossfit

from .conftest import tiny_params

ONE_EPOCH = ("train.trainer.max_epochs=1", "train.trainer.limit_train_batches=2")


@pytest.fixture(scope="module")
def cf_store() -> Store:
    return tiny_store({"training": 18, "reactive": 4})


def test_plan_deals_every_attempt_once_stratified_and_seeded(cf_store: Store) -> None:
    params = tiny_params()
    a = crossfit.plan(params, cf_store, 3, seed=0, limit=None)
    assert a.attempt_ids.tolist() == cf_store.ids("training").tolist()
    success = cf_store.attempts.loc[a.attempt_ids, "success"].to_numpy()
    for f in range(3):
        held = a.held_ids(f)
        assert held.size == 6 and np.intersect1d(held, a.train_ids(f)).size == 0
        assert success[a.fold == f].sum() == 3  # stratified: 3 successes per fold
    again = crossfit.plan(params, cf_store, 3, seed=0, limit=None)
    np.testing.assert_array_equal(a.fold, again.fold)
    other = crossfit.plan(params, cf_store, 3, seed=1, limit=None)
    assert not np.array_equal(a.fold, other.fold)
    small = crossfit.plan(params, cf_store, 2, seed=0, limit=8)
    assert small.attempt_ids.size == 8
    assert cf_store.attempts.loc[small.attempt_ids, "success"].sum() == 4


def test_restricted_store_hides_the_held_out_attempts(cf_store: Store) -> None:
    keep = cf_store.ids("training")[:5]
    view = crossfit.restricted(cf_store, keep, "training")
    assert view.ids("training").tolist() == keep.tolist()
    assert view.ids(crossfit.HELD_OUT).size == 13
    assert view.ids("reactive").tolist() == cf_store.ids("reactive").tolist()
    assert np.shares_memory(view.ft, cf_store.ft)  # a view: the samples are not copied
    assert (cf_store.attempts["experiment"] != crossfit.HELD_OUT).all()  # original untouched


def test_a_fold_model_never_sees_its_own_attempts(cf_store: Store, tmp_path: Path) -> None:
    """Fold 0's model is identical whatever fold 0's attempts contain (samples replaced
    by noise, outcomes flipped); another fold's model, which trains on them, is not."""
    params = tiny_params("khanna_fcn", *ONE_EPOCH)
    fold_plan = crossfit.plan(params, cf_store, 3, seed=0, limit=None)
    ft = cf_store.ft.copy()
    attempts = cf_store.attempts.copy()
    for aid in fold_plan.held_ids(0):
        rows = cf_store.rows(int(aid))
        ft[rows] = np.random.default_rng(int(aid)).normal(size=ft[rows].shape)
        attempts.loc[aid, "success"] = not attempts.loc[aid, "success"]
    spoiled = Store(attempts, ft, cf_store.t, cf_store.detector, cf_store.offsets)
    a = crossfit.cross_fit(params, cf_store, fold_plan, tmp_path / "a", refit=False)
    b = crossfit.cross_fit(params, spoiled, fold_plan, tmp_path / "b", refit=False)
    wa, wb = (r.fold_models[0].model.state_dict() for r in (a, b))
    assert all(torch.equal(wa[k], wb[k]) for k in wa)
    w1a, w1b = (r.fold_models[1].model.state_dict() for r in (a, b))
    assert not all(torch.equal(w1a[k], w1b[k]) for k in w1a)
    for f, model in enumerate(a.fold_models):  # its validation split is its training folds'
        assert set(model.val_attempt_ids.tolist()) <= set(fold_plan.train_ids(f).tolist())


def test_out_of_fold_traces_come_from_the_fold_that_held_the_attempt(
    cf_store: Store, tmp_path: Path
) -> None:
    params = tiny_params("paper_fcn", *ONE_EPOCH)
    fold_plan = crossfit.plan(params, cf_store, 3, seed=0, limit=None)
    result = crossfit.cross_fit(params, cf_store, fold_plan, tmp_path / "work", refit=True)
    out = tmp_path / "out"
    out.mkdir()
    export(result, params, out)
    plan, fits = folds.load(out)
    assert plan.same_folds(fold_plan) and fits["model"] == "paper_fcn"
    assert [f["held_out_attempts"] for f in fits["fold_fits"]] == [6, 6, 6]
    assert "fit_wall_s" not in json.dumps(fits)  # seconds go to the timings record
    rule = DecisionRule.from_params(params["detect"], window=350)
    scored = oof.score(cf_store, out, plan, rule, "samples", 0.02, "paper_fcn")
    tr = scored.traces
    np.testing.assert_array_equal(tr.attempt_ids, fold_plan.attempt_ids)
    np.testing.assert_array_equal(scored.fold, fold_plan.fold)
    assert (tr.lengths > 0).all()
    scorers = [load_scorer(out / folds.FOLD_DIR.format(f)) for f in range(3)]
    for j in (0, 7, 17):
        aid, f = int(tr.attempt_ids[j]), int(scored.fold[j])
        start = int(cf_store.attempts.loc[aid, "contact_index"])
        expected = scorers[f].stream_probs(cf_store.ft[cf_store.rows(aid)][start:])
        np.testing.assert_allclose(tr.probs[tr.offsets[j] : tr.offsets[j + 1]], expected)
    for source in ("samples", "timestamps"):  # the zoo's traces, to the bit
        ids = cf_store.ids("reactive")
        ours = oof.held_out_traces(cf_store, ids, scorers[0], rule, source, 0.02)
        zoo = build_traces(cf_store, ids, scorers[0], rule, source, 0.02)
        for name in oof.TRACE_ARRAYS:
            np.testing.assert_array_equal(getattr(ours, name), getattr(zoo, name))
    assert result.refit_metrics is not None and fits["refit"] is not None
    assert result.refit_metrics["train_attempts"] + result.refit_metrics["val_attempts"] == 18
    assert len(result.wall_s["folds_fit"]) == 3 and result.wall_s["refit_fit"] > 0
    # the fold ensemble is the members' mean
    x = cf_store.ft[cf_store.rows(int(cf_store.ids("reactive")[0]))]
    mean = np.mean([s.stream_probs(x) for s in scorers], axis=0)
    np.testing.assert_allclose(EnsembleScorer(scorers).stream_probs(x), mean)
    np.testing.assert_allclose(load_ensemble(out, 3).stream_probs(x), mean)


def test_with_no_budget_the_refit_repeats_the_zoo_training(cf_store: Store, tmp_path: Path) -> None:
    """Why stage crossfit does not train the refit when the budget is empty and every
    attempt is dealt: the same parameters on the same attempts give the same weights."""
    from preempt.training.fit import fit

    params = tiny_params("khanna_fcn", *ONE_EPOCH)
    fold_plan = crossfit.plan(params, cf_store, 3, seed=0, limit=None)
    cf = crossfit.cross_fit(params, cf_store, fold_plan, tmp_path / "cf", refit=True)
    _metrics, zoo_model = fit(params, cf_store, tmp_path / "zoo", progress=False)
    a, b = cf.refit_model.model.state_dict(), zoo_model.model.state_dict()
    assert all(torch.equal(a[k], b[k]) for k in a)
    assert crossfit.refit_is_the_zoo_model({"budget": {}, "max_attempts": None})
    assert not crossfit.refit_is_the_zoo_model({"budget": {}, "max_attempts": 24})
    assert not crossfit.refit_is_the_zoo_model({"budget": {"train": {}}, "max_attempts": None})


def test_a_plan_that_is_not_one_is_refused(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match=r"plan\.json"):
        folds.load(tmp_path)
    (tmp_path / folds.PLAN_FILE).write_text(json.dumps({"format": "other"}))
    with pytest.raises(ValueError, match="expected preempt-crossfit-plan"):
        folds.load(tmp_path)


def test_ensemble_refuses_members_that_differ(cf_store: Store) -> None:
    from preempt.detect.scorer import PeriodicScorer, untrained_scorer

    net = tiny_params()["model"]["net"]
    a = untrained_scorer(net, seed=0)
    with pytest.raises(ValueError, match="differ"):
        EnsembleScorer([a, PeriodicScorer(untrained_scorer(net, seed=1), 5)])
    with pytest.raises(ValueError, match="at least one"):
        EnsembleScorer([])


def test_minirocket_cross_fits_and_exports(cf_store: Store, tmp_path: Path) -> None:
    params = tiny_params("minirocket", "model.net.n_kernels=84", "model.train_stride=20")
    fold_plan = crossfit.plan(params, cf_store, 2, seed=0, limit=None)
    result = crossfit.cross_fit(params, cf_store, fold_plan, tmp_path, refit=False)
    assert len(result.fold_models) == 2 and result.refit_model is None
    crossfit.export_model(result.fold_models[0], params, tmp_path)
    scorer = load_scorer(tmp_path)
    assert scorer.decision_period == 25  # conf/model/minirocket.yaml's, kept on export


def _stage_argvs(tmp_path: Path, store_dir: Path) -> tuple[list[str], list[str]]:
    params = config.compose(
        [
            "train@zoo.train=ci",
            "zoo=ci",
            "zoo.train.threads=1",
            "zoo.train.segment=1024",
            *(f"zoo.{o}" for o in ONE_EPOCH),
            "zoo.crossfit.max_attempts=12",
            "zoo.crossfit.folds=2",
            "zoo.crossfit.refit=true",
        ]
    )
    params["zoo"]["crossfit"]["budget"] = {"train": {"trainer": {"max_epochs": 1}}}
    (tmp_path / "params.yaml").write_text(config.dump_params(params))
    common = ["--store", str(store_dir), "--params", str(tmp_path / "params.yaml")]
    fit = [
        "crossfit", "paper_fcn", *common,
        "--out", str(tmp_path / "models"),
        "--work-dir", str(tmp_path / "work"),
        "--timings", str(tmp_path / "timings" / "crossfit.json"),
        "--no-progress",
    ]  # fmt: skip
    evaluate = [
        "crossfit_eval", "paper_fcn", *common,
        "--models", str(tmp_path / "models"),
        "--traces", str(tmp_path / "oof.npz"),
        "--metrics", str(tmp_path / "metrics.json"),
    ]  # fmt: skip
    return fit, evaluate


def test_crossfit_stages_write_models_then_traces_and_calibration(
    tmp_path: Path, store_dir: Path
) -> None:
    fit, evaluate = _stage_argvs(tmp_path, store_dir)
    assert cli_main(fit) == 0
    names = {p.name for p in (tmp_path / "models").iterdir()}
    assert names == {"fold_0", "fold_1", "refit", folds.PLAN_FILE, MARKER}
    assert {p.name for p in (tmp_path / "models" / "fold_1").iterdir()} == {
        "model.pt",
        "detector.onnx",
    }
    seconds = json.loads((tmp_path / "timings" / "crossfit.json").read_text())["seconds"]
    assert seconds["total"] > 0 and len(seconds["folds_fit"]) == 2
    assert cli_main(evaluate) == 0
    back = oof.load(tmp_path / "oof.npz")
    assert back.traces.n == 12 and back.header == {
        "format": oof.FORMAT,
        "model": "paper_fcn",
        "folds": 2,
        "seed": 0,
    }
    metrics = json.loads((tmp_path / "metrics.json").read_text())
    assert metrics["attempts"] == 12 and metrics["failures"] == 6
    assert [f["held_out_attempts"] for f in metrics["fold"]] == [6, 6]
    assert "wall" not in json.dumps(metrics)
    cal = metrics["calibration"]
    for method in calibration.METHODS:
        fitted = calibration.from_dict(cal[method]["calibrator"])
        assert fitted.method == method
        for level in ("window", "attempt"):
            scores = cal[method]["cross_fitted"][level]
            assert 0 <= scores["brier"] <= 1 and 0 <= scores["ece"] <= 1
            assert len(scores["reliability"]["edges"]) == cal["bins"] + 1
    raw = cal["identity"]["cross_fitted"]["window"]["brier"]
    expected = calibration.scores(back.traces, back.traces.probs[:, 1])["window"]["brier"]
    assert raw == pytest.approx(expected)
    # evaluating again writes the same bytes: the outputs are a function of the weights
    first = (tmp_path / "oof.npz").read_bytes(), (tmp_path / "metrics.json").read_bytes()
    assert cli_main(evaluate) == 0
    again = (tmp_path / "oof.npz").read_bytes(), (tmp_path / "metrics.json").read_bytes()
    assert first == again
    # an existing folder preempt did not write is refused before any training
    (tmp_path / "models2").mkdir()
    (tmp_path / "models2" / "mine.txt").write_text("x")
    fit[fit.index("--out") + 1] = str(tmp_path / "models2")
    assert cli_main(fit) == 2
    assert (tmp_path / "models2" / "mine.txt").exists()
    # a folder without a plan is one line naming the stage to run
    evaluate[evaluate.index("--models") + 1] = str(tmp_path / "work")
    assert cli_main(evaluate) == 2


def test_the_crossfit_budget_is_merged_over_the_zoo_model() -> None:
    from preempt.stages.crossfit import effective_params

    params = config.compose(["zoo=ci"])
    assert params["zoo"]["crossfit"]["budget"] == {}  # the default: train as the zoo does
    eff = effective_params(params, "khanna_fcn")
    assert eff["model"]["name"] == "khanna_fcn"
    assert eff["train"]["max_attempts"] == 24  # zoo=ci's budget for khanna_fcn
    assert eff["train"]["trainer"]["max_epochs"] == 1
    params["zoo"]["crossfit"]["budget"] = {"train": {"trainer": {"max_epochs": 2}}}
    eff = effective_params(params, "khanna_fcn")
    assert eff["train"]["trainer"]["max_epochs"] == 2  # merged over the zoo's budget
    assert eff["train"]["max_attempts"] == 24
    params["zoo"]["crossfit"]["budget"] = {"detect": {"threshold": 0.5}}
    with pytest.raises(config.ConfigError, match="only model/train"):
        effective_params(params, "khanna_fcn")


def test_every_zoo_model_is_cross_fitted_and_read_where_it_is_chosen() -> None:
    """dvc.yaml's crossfit foreach is params zoo.models, and the zoo (the choice), the
    report and fig_calibration read every one of those cross-fits (decision 0035)."""
    stages = yaml.safe_load((PROJECT_ROOT / "dvc.yaml").read_text())["stages"]
    params = yaml.safe_load((PROJECT_ROOT / "params.yaml").read_text())
    models = params["zoo"]["models"]
    assert stages["crossfit"]["foreach"] == stages["crossfit_eval"]["foreach"] == models
    zoo_deps = set(stages["zoo"]["deps"])
    for m in models:
        assert {f"models/crossfit/{m}", f"metrics/crossfit/{m}_oof.npz"} <= zoo_deps, m
        for stage in ("report", "fig_calibration"):
            assert f"metrics/crossfit/{m}.json" in stages[stage]["deps"], (stage, m)
            assert f"=metrics/crossfit/{m}.json" in stages[stage]["cmd"], (stage, m)
