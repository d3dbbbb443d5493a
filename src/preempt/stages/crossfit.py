"""Stage `crossfit NAME`: K-fold cross-fit one zoo model; out-of-fold traces and calibration.

Composes NAME's parameters as zoo_train does (`preempt.training.zoo_params`: its
conf/model config and params `zoo.budgets.NAME`) with params `zoo.crossfit.budget`
merged over them (now the CI-sized training; `{}` = the zoo's own), deals the training
attempts into params `zoo.crossfit.folds` seeded, outcome-stratified folds and trains
one model per fold without that fold (`preempt.training.crossfit`), plus one refit on all of them
(`zoo.crossfit.refit`). Writes:
- OUT/fold_K/ and OUT/refit/: the models, exported as the train stage does (model.pt +
  detector.onnx, or MiniRocket's model.npz); `crossfit.load_ensemble(OUT, K)` is the
  fold ensemble;
- --traces: the out-of-fold traces (`preempt.analysis.oof`: every training attempt
  scored by the fold model that never saw it, from the rule's start);
- --metrics: folds, sizes, wall times, out-of-fold AUCs, and per calibration method
  (`zoo.crossfit.calibration.methods`, `preempt.analysis.calibration`) the calibrator
  fitted on all out-of-fold windows (`calibration.METHOD.calibrator`, what the policy
  applies) and its Brier score, ECE and reliability data with the calibrator itself
  cross-fitted over the same folds (`calibration.METHOD.cross_fitted`).
The verification experiments are neither trained, chosen nor calibrated on here.
Lightning's checkpoints live in --work-dir/fold_K (a rerun resumes each fold).

Example:
  preempt crossfit paper_fcn --store data/store --params params.yaml \\
      --out models_crossfit/paper_fcn --traces metrics/crossfit/paper_fcn_oof.npz \\
      --metrics metrics/crossfit/paper_fcn.json --work-dir checkpoints/crossfit/paper_fcn
"""

from __future__ import annotations

import argparse
import logging
import time
from pathlib import Path
from typing import Any

import numpy as np

from preempt import config, io
from preempt.analysis import calibration, oof
from preempt.analysis.measured import json_safe
from preempt.data.store import Store
from preempt.stages import add_paths
from preempt.training import crossfit
from preempt.training.module import evaluation_metrics
from preempt.training.zoo_params import merge, model_params

log = logging.getLogger(__name__)

OUTPUTS = {
    "--out": "export folder: fold_K/ and refit/ models",
    "--traces": "out-of-fold traces (.npz) to write",
    "--metrics": "metrics JSON to write",
    "--work-dir": "Lightning checkpoints per fold, kept for resuming",
}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("name", help="zoo model (params zoo.models), e.g. paper_fcn")
    add_paths(parser, OUTPUTS)
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.add_argument("--force", action="store_true", help=io.FORCE_HELP)


def oof_metrics(traces: Any) -> dict[str, Any]:
    """Window and attempt AUC / accuracy of the out-of-fold traces (training's metrics)."""
    owner = np.repeat(np.arange(traces.n), traces.lengths)
    y = (~np.asarray(traces.success, dtype=bool)).astype(np.int64)[owner]
    return evaluation_metrics(y, np.asarray(traces.probs)[:, 1], owner)


def calibration_report(out_of_fold: oof.OutOfFold, settings: dict[str, Any]) -> dict[str, Any]:
    """Per method: the calibrator on all out-of-fold windows and its cross-fitted scores."""
    traces, fold = out_of_fold.traces, out_of_fold.fold
    weighting, bins = str(settings["weighting"]), int(settings["bins"])
    y, w = calibration.window_labels(traces, weighting)
    raw = np.asarray(traces.probs, dtype=np.float64)[:, 1]
    report: dict[str, Any] = {"weighting": weighting, "bins": bins}
    for method in settings["methods"]:
        cal = calibration.fit(raw, y, method, w)
        p = calibration.cross_calibrate(traces, fold, method, weighting)
        report[method] = {
            "calibrator": cal.as_dict(),
            "cross_fitted": calibration.scores(traces, p, weighting, bins),
        }
    return report


def effective_params(params: dict[str, Any], name: str) -> dict[str, Any]:
    """NAME's zoo parameters with params `zoo.crossfit.budget` merged over them."""
    budget = config.section(params, "zoo", "crossfit", "budget") or {}
    unknown = set(budget) - {"model", "train"}
    if unknown:
        raise config.ConfigError(f"zoo.crossfit.budget: only model/train keys, got {unknown}")
    return merge(model_params(params, name), budget)


def _fold_summary(metrics: dict[str, Any], held: int) -> dict[str, Any]:
    keys = ("train_attempts", "val_attempts", "val_window_auc", "val_attempt_auc", "fit_wall_s")
    return {"held_out_attempts": held, **{k: metrics.get(k) for k in keys}}


def _export(result: crossfit.CrossFit, params: dict[str, Any], folder: Path) -> None:
    """Each fold model in folder/fold_K, the refit (if any) in folder/refit."""
    named = [(crossfit.FOLD_DIR.format(f), m) for f, m in enumerate(result.fold_models)]
    if result.refit_model is not None:
        named.append((crossfit.REFIT_DIR, result.refit_model))
    for name, trained in named:
        (folder / name).mkdir()
        crossfit.export_model(trained, params, folder / name)


def run(args: argparse.Namespace) -> int:
    params = config.load_params(args.params)
    settings = config.section(params, "zoo", "crossfit")
    eff = effective_params(params, args.name)
    t0 = time.perf_counter()
    store = Store.load(args.store)
    fold_plan = crossfit.plan(
        eff, store, int(settings["folds"]), int(settings["seed"]), settings["max_attempts"]
    )
    io.check_output_files(args.traces, args.metrics)
    # dvc.yaml's persist output: MiniRocket writes no checkpoint, yet the folder must exist
    args.work_dir.mkdir(parents=True, exist_ok=True)
    with io.output_dirs(args.out, force=args.force):  # refused before, not after, training
        result = crossfit.cross_fit(
            eff,
            store,
            fold_plan,
            args.work_dir,
            refit=bool(settings["refit"]),
            progress=not args.no_progress,
        )
        with io.atomic_dir(args.out) as tmp:
            _export(result, eff, tmp)
    oof.save(args.traces, result.oof)
    traces = result.oof.traces
    metrics = {
        "model": args.name,
        "folds": fold_plan.k,
        "seed": fold_plan.seed,
        "attempts": int(traces.n),
        "failures": int((~traces.success).sum()),
        "windows": int(traces.probs.shape[0]),
        "fold": [
            _fold_summary(m, int(fold_plan.held_ids(f).size))
            for f, m in enumerate(result.fold_metrics)
        ],
        "refit": None if result.refit_metrics is None else _fold_summary(result.refit_metrics, 0),
        "oof": oof_metrics(traces),
        "calibration": calibration_report(result.oof, settings["calibration"]),
        "wall_s": {**result.wall_s, "total": time.perf_counter() - t0},
    }
    io.write_json(args.metrics, json_safe(metrics))
    log.info(
        "%s: %d-fold cross-fit of %d attempts in %.0f s; out-of-fold window AUC %s -> %s",
        args.name,
        fold_plan.k,
        traces.n,
        metrics["wall_s"]["total"],
        metrics["oof"]["window_auc"],
        args.traces,
    )
    return 0
