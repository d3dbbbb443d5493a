"""The zoo end to end on a tiny store: zoo_train, then the zoo stage, its outputs and the
rows the report builds from its metrics."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest
from builders import TINY_ZOO_OVERRIDES, tiny_store

from preempt import config, io
from preempt.cli import main
from preempt.data.store import Store
from preempt.detect.confusion import Confusion
from preempt.detect.offline import decide
from preempt.detect.rule import DecisionRule
from preempt.detect.scorer import load_scorer
from preempt.figures.style import FigureInputError, Style
from preempt.figures.threshold import draw
from preempt.report import zoo as report
from preempt.training.reuse import train_difference
from preempt.training.zoo_params import model_params

OVERRIDES = [
    *TINY_ZOO_OVERRIDES,
    "zoo.budgets.paper_fcn.train.trainer.limit_train_batches=2",
    "zoo.models=[paper_fcn,khanna_fcn,minirocket]",
    "zoo.crossfit.refit=true",  # zoo=ci spares the suite the refit; tested here
    "zoo.deployed=[ensemble,refit]",
]
MODELS = ("paper_fcn", "khanna_fcn", "minirocket")


@pytest.fixture(scope="module")
def store_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A tiny store with a learnable cue, saved to disk."""
    path = tmp_path_factory.mktemp("zoo_store") / "store"
    tiny_store({"training": 20, "reactive": 8}, min_len=420).save(path)
    return path


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory: pytest.TempPathFactory, store_dir: Path) -> Path:
    root = tmp_path_factory.mktemp("zoo_run")
    params = config.compose(OVERRIDES)
    (root / "params.yaml").write_text(config.dump_params(params))
    p = ["--params", str(root / "params.yaml"), "--store", str(store_dir), "--no-progress"]
    for name in MODELS:
        args = ["zoo_train", name, *p, "--out", str(root / "zoo" / name)]
        args += ["--live-dir", str(root / f"{name}_live")]
        assert main([*args, "--metrics", str(root / f"{name}.json")]) == 0
    assert (root / "zoo" / "minirocket" / "model.npz").is_file()
    assert (root / "zoo" / "khanna_fcn" / "model.pt").is_file()
    out = ["--out", str(root / "zoo.json"), "--table", str(root / "zoo.csv")]
    out += ["--curves", str(root / "curves.json")]
    stats = ["--experiment-stats", str(root / "missing.json")]  # measured makespan optional
    for name in MODELS:  # CI-sized cross-fits: 3 folds and the refit
        cf = ["crossfit", name, *p, "--out", str(root / "cf" / name)]
        assert main([*cf, "--work-dir", str(root / "ck" / name)]) == 0
        assert (root / "ck" / name).is_dir()  # dvc.yaml's persist output, even for MiniRocket
        ev = ["crossfit_eval", name, *p[:4], "--models", str(root / "cf" / name)]
        ev += ["--traces", str(root / "cf_traces" / f"{name}_oof.npz")]
        assert main([*ev, "--metrics", str(root / f"{name}_cf.json")]) == 0
    zoo = ["zoo", *p, "--zoo-dir", str(root / "zoo")]
    zoo += ["--crossfit-dir", str(root / "cf"), "--crossfit-traces", str(root / "cf_traces")]
    assert main([*zoo, *stats, *out, "--timings", str(root / "timings" / "zoo.json")]) == 0
    return root


ENTRIES = [f"{m}{d}" for m in MODELS for d in ("", "@ensemble", "@refit")]


def _train(root: Path, params: Path, store: Path, *extra: str) -> Path:
    """The train stage into `root` (model/, work/, metrics.json, live/, timings.json)."""
    args = ["train", "--params", str(params), "--store", str(store), "--no-progress"]
    for flag, name in (("--out", "model"), ("--work-dir", "work"), ("--live-dir", "live")):
        args += [flag, str(root / name)]
    args += ["--metrics", str(root / "metrics.json"), "--timings", str(root / "timings.json")]
    assert main([*args, *extra]) == 0
    return root


def _files(root: Path) -> dict[str, bytes]:
    """Each file's bytes but preempt's output marker (which DVC and git ignore)."""
    files = [p for p in sorted(root.rglob("*")) if p.is_file() and p.name != io.MARKER]
    return {str(p.relative_to(root)): p.read_bytes() for p in files}


def test_the_zoo_copies_the_train_fit_it_would_repeat(
    run_dir: Path, store_dir: Path, tmp_path: Path
) -> None:
    """Where zoo_train@paper_fcn's training composes to the train stage's, it copies that fit,
    and the copy is byte for byte what fitting again writes (issue 24: each training once)."""
    params = config.load_params(run_dir / "params.yaml")
    same = model_params(params, "paper_fcn")
    params["model"], params["train"] = same["model"], {**same["train"], "name": "mine"}
    assert train_difference(params, "paper_fcn") is None
    path = tmp_path / "params.yaml"
    path.write_text(config.dump_params(params))
    trained = _train(tmp_path / "train", path, store_dir)
    twin = ["--train-dir", str(trained / "model"), "--train-metrics", str(trained / "metrics.json")]
    twin += ["--train-live", str(trained / "live")]
    copied = tmp_path / "copied"
    (copied / "live" / "plots").mkdir(parents=True)  # what `dvc repro` leaves
    args = ["zoo_train", "paper_fcn", "--params", str(path), "--store", str(store_dir)]
    args += ["--out", str(copied / "model"), "--live-dir", str(copied / "live")]
    args += ["--timings", str(copied / "timings.json")]
    assert main([*args, "--metrics", str(copied / "metrics.json"), *twin]) == 0
    assert json.loads((copied / "timings.json").read_text())["seconds"]["copied"] == 1.0
    assert _files(copied / "model") == _files(run_dir / "zoo" / "paper_fcn") != {}
    assert _files(copied / "live") == _files(run_dir / "paper_fcn_live") != {}
    metrics = [
        json.loads(p.read_text()) for p in (copied / "metrics.json", run_dir / "paper_fcn.json")
    ]
    assert metrics[0]["train"] == same["train"]["name"] != "mine"  # the zoo's training, named
    assert metrics[0]["exported"] == [
        str(copied / "model" / n) for n in ("model.pt", "detector.onnx")
    ]
    assert {**metrics[0], "exported": None} == {**metrics[1], "exported": None}
    foreign = tmp_path / "foreign"
    (foreign / "live").mkdir(parents=True)
    (foreign / "live" / "notes.txt").write_text("not preempt's")
    args = ["zoo_train", "paper_fcn", "--params", str(path), "--store", str(store_dir), *twin]
    args += ["--out", str(foreign / "model"), "--live-dir", str(foreign / "live")]
    assert main([*args, "--metrics", str(foreign / "m.json")]) == 2  # never replaced
    assert (foreign / "live" / "notes.txt").read_text() == "not preempt's"
    assert not (foreign / "model").exists()  # refused before anything was written


def test_a_different_training_is_not_the_train_fit() -> None:
    """Only a label or resumption may differ; the first real difference is named."""
    params = config.compose(["train=ci", "zoo=ci"])
    assert train_difference(params, "paper_fcn") is None
    resumed = {**params, "train": {**params["train"], "resume": False}}
    assert train_difference(resumed, "paper_fcn") is None
    trainer = {**params["train"]["trainer"], "max_epochs": 3}
    why = train_difference(
        {**params, "train": {**params["train"], "trainer": trainer}}, "paper_fcn"
    )
    assert why == "train.trainer.max_epochs: 2 in the zoo's, 3 in the train stage's"
    assert train_difference(params, "gru") == (
        "model.name: the train stage fits 'paper_fcn', not 'gru'"
    )


def test_zoo_outputs(run_dir: Path) -> None:
    metrics = json.loads((run_dir / "zoo.json").read_text())
    assert list(metrics["models"]) == ENTRIES
    assert "wall_s" not in json.dumps(metrics)  # the seconds are the timings record's
    seconds = json.loads((run_dir / "timings" / "zoo.json").read_text())["seconds"]
    assert list(seconds) == [*ENTRIES, "total"] and seconds[ENTRIES[0]]["total"] > 0
    rows = list(csv.DictReader((run_dir / "zoo.csv").open()))
    policies = ("paper", "cv", "stop", "stop_commit", "stop_issue", "stop_issue_commit",
                "stop_cal", "stop_commit_cal", "timed_threshold")  # fmt: skip
    assert [(r["model"], r["rule"]) for r in rows] == [(m, r) for m in ENTRIES for r in policies]
    for name, entry in metrics["models"].items():
        for rule in ("paper_rule", "cv_rule"):
            ver = entry[rule]["verification"]
            assert sum(ver["counts"].values()) == ver["attempts"] == 8
        assert entry["decision_period"] == (50 if name.startswith("minirocket") else 1)
    # the best is chosen among the cross-fitted rows only, on their out-of-fold score
    scored = [
        float(r["training_score_s"]) for r in rows if r["training_score_s"] and "@" in r["model"]
    ]
    choice = metrics["choice"]
    assert choice["candidate"]["score_s"] == pytest.approx(min(scored))
    best = (metrics["best"]["model"], metrics["best"]["rule"])
    candidate = (choice["candidate"]["model"], choice["candidate"]["rule"])
    assert best == (candidate if choice["kept"] else ("paper_fcn@ensemble", "paper"))
    assert "@" in metrics["best"]["model"]
    assert metrics["selection"]["chosen_on"] == "out_of_fold"
    frag = report.fragment({"zoo": metrics}, {})
    ids = [r.id for r in frag.rows]
    assert ids == [
        "best_detector",
        "best_eq1_predicted_preemptive_s",
        "optimised_threshold",
        "eq1_optimised_preemptive_s",
        "stopping_policy_eq1_s",
        "stopping_policy_replay_s",
        "best_replay_makespan_s",
        "best_replay_ci_high_s",
        "best_vs_paper_rule_diff_s",
        "best_vs_paper_rule_diff_ci_high_s",
        "verification_day_eq1_s@2022-09-08",  # the tiny store's one lab-local day
        "train_cv_vs_verification_gap_s",
    ]
    assert metrics["recording_days"]["verification"] == {"2022-09-08": 8}
    gap = metrics["best_training_vs_verification"]
    assert gap["training"]["eq1"]["value_s"] == pytest.approx(metrics["best"]["training_score_s"])
    assert gap["verification"]["eq1"]["value_s"] == pytest.approx(
        metrics["best"]["verification_eq1_s"]
    )
    # one day: the day's verdicts are the pooled ones, replicate for replicate
    per_day = metrics["best_vs_paper_rule_per_day"]
    assert per_day["days"]["2022-09-08"] == {
        k: v for k, v in metrics["best_vs_paper_rule"].items() if k != "reference"
    }
    for entry in metrics["models"].values():
        v = entry["paper_rule"]["verification_intervals"]
        assert v["per_day"]["2022-09-08"]["eq1"] == v["eq1"]
    text = frag.sections[0].markdown
    assert "paper_fcn@ensemble" in text and "The deployed cross-fitted detectors" in text
    best_note = next(r.note for r in frag.rows if r.id == "best_detector")
    assert "out-of-fold traces of 20 training attempts" in best_note
    assert "paired training difference against paper_fcn@ensemble" in best_note or (
        metrics["choice"]["training_vs_reference"] is None
    )
    # an interval's upper end may be infinite on 8 verification attempts (replicates in
    # which no success ends an episode, written as null); every other row is a number
    for r in frag.rows:
        finite = isinstance(r.reproduced, int | float)
        assert finite or r.id.endswith("_ci_high_s") or "day" in r.id or "gap" in r.id, r.id
    curves = json.loads((run_dir / "curves.json").read_text())
    c = curves["models"]["paper_fcn"]["curves"]
    assert len(c["thresholds"]) == len(c["verification_offset0_s"]) == len(c["training_cv_s"])


def test_paper_rule_equals_the_detect_stage(run_dir: Path, store_dir: Path) -> None:
    """The zoo's paper-rule numbers are what the detector's offline path gives."""
    params = config.load_params(run_dir / "params.yaml")
    store = Store.load(store_dir)
    rule = DecisionRule.from_params(params["detect"], window=350)
    frame = decide(store, store.ids("reactive"), load_scorer(run_dir / "zoo" / "paper_fcn"), rule)
    conf = Confusion.from_frame(frame)
    entry = json.loads((run_dir / "zoo.json").read_text())["models"]["paper_fcn"]
    ver = entry["paper_rule"]["verification"]
    assert ver["counts"] == conf.counts
    assert ver["mtn_s"] == conf.mtn_s
    assert np.isclose(ver["mts_s"], conf.mts_s)


def test_figure_draws_from_the_zoo_curves(run_dir: Path, tmp_path: Path) -> None:
    """fig_threshold from a real zoo run's curves and summary; without a measured
    preemptive mean in the statistics it draws the rest and leaves the authors' row out."""
    detect = tmp_path / "detect.json"
    detect.write_text(json.dumps({"bounds": {"reactive_s": 100.0, "oracle_s": 40.0}}))
    stats = tmp_path / "stats.json"
    stats.write_text(json.dumps({"preemptive": {}}))
    inputs = {"curves": run_dir / "curves.json", "zoo": run_dir / "zoo.json", "stats": stats}
    params = {"data": {"sample_period_s": 0.02}}
    written = draw("fig_threshold", inputs | {"detect": detect}, tmp_path / "fig", Style(), params)
    assert written["png"].stat().st_size > 10_000
    with pytest.raises(FigureInputError, match="detect=PATH"):
        draw("fig_threshold", inputs, tmp_path / "b", Style(), params)


def test_the_cross_fitted_entries_are_chosen_on_every_training_attempt(run_dir: Path) -> None:
    """NAME@ensemble and NAME@refit share the out-of-fold traces of every training
    attempt (all 20 of the tiny store, against the single model's validation split) and
    so their choices; only the deployed detector, judged on verification, differs."""
    models = json.loads((run_dir / "zoo.json").read_text())["models"]
    single, ens, refit = (models[f"paper_fcn{d}"] for d in ("", "@ensemble", "@refit"))
    assert len(ens["validation_attempts"]) == 20 > len(single["validation_attempts"])
    assert ens["validation_attempts"] == refit["validation_attempts"]
    assert ens["chosen_on"] == "out_of_fold" and single["chosen_on"] == "validation"
    assert ens["cv_rule"]["threshold"] == refit["cv_rule"]["threshold"]
    assert ens["policies"]["stop"]["policy"] == refit["policies"]["stop"]["policy"]
    versus = json.loads((run_dir / "zoo.json").read_text())["deployed_vs_single"]
    assert set(versus) == {f"{m}{d}" for m in MODELS for d in ("@ensemble", "@refit")}
    assert versus["paper_fcn@refit"]["single"] == "paper_fcn"
    cal = ens["policies"]["stop_cal"]["policy"]["training_calibration"]
    assert cal["method"] == "auto"
    assert set(cal["choice_brier_window"]) == {"identity", "temperature", "platt", "isotonic"}
    assert ens["policies"]["stop_cal"]["policy"]["calibrator"]["method"] == min(
        cal["choice_brier_window"], key=cal["choice_brier_window"].get
    )
