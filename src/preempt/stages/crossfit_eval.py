"""Stage `crossfit_eval NAME`: the out-of-fold traces of stage crossfit@NAME, and calibration.

Reads the fold models and their plan (--models, stage crossfit@NAME's export) and scores
every training attempt with the fold model that never saw it, from the paper's rule's
start (`preempt.analysis.oof.score`). Writes:
- --traces: the out-of-fold traces (`preempt.analysis.oof`);
- --metrics: folds, sizes, each fold fit's own validation AUCs (from the plan),
  out-of-fold AUCs, and per calibration method (`zoo.crossfit.calibration.methods`,
  `preempt.analysis.calibration`) the calibrator fitted on all out-of-fold windows
  (`calibration.METHOD.calibrator`, what the policy applies) and its Brier score, ECE and
  reliability data with the calibrator itself cross-fitted over the same folds
  (`calibration.METHOD.cross_fitted`).
The verification experiments are neither chosen nor calibrated on here. An evaluation
stage (decision 0040): an edit to the rule or the calibration re-runs this, not the
training.

Example:
  preempt crossfit_eval paper_fcn --store data/store --params params.yaml \\
      --models models/crossfit/paper_fcn --traces metrics/crossfit/paper_fcn_oof.npz \\
      --metrics metrics/crossfit/paper_fcn.json
"""

from __future__ import annotations

import argparse
import logging
from pathlib import Path
from typing import Any

import numpy as np

from preempt import config, io, outpaths
from preempt.analysis import calibration, oof
from preempt.data import folds
from preempt.data.store import Store
from preempt.detect.rule import DecisionRule
from preempt.errors import UserError
from preempt.stages import add_paths
from preempt.training.module import evaluation_metrics

log = logging.getLogger(__name__)

OUTPUTS = {
    "--models": "stage crossfit@NAME's export folder (fold_K/, plan.json)",
    "--traces": "out-of-fold traces (.npz) to write",
    "--metrics": "metrics JSON to write",
}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("name", help="zoo model (params zoo.models), e.g. paper_fcn")
    add_paths(parser, OUTPUTS)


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


def load_plan(models: Path, stage: str) -> tuple[folds.FoldPlan, dict[str, Any]]:
    """The plan of a cross-fit's export folder, or one line naming the stage to run."""
    try:
        return folds.load(models)
    except ValueError as err:
        raise UserError(f"--models: {err}; run `dvc repro {stage}`") from None


def score(
    params: dict[str, Any], store: Store, models: Path, plan: folds.FoldPlan, model: str
) -> oof.OutOfFold:
    """The out-of-fold traces of the fold models in `models`, from the rule's start."""
    rule = DecisionRule.from_params(params["detect"], window=int(params["data"]["window"]))
    time_source = str(params["stats"]["time_source"])
    dt = float(params["data"]["sample_period_s"])
    return oof.score(store, models, plan, rule, time_source, dt, model)


def run(args: argparse.Namespace) -> int:
    outpaths.check(
        {"--traces": args.traces, "--metrics": args.metrics},
        inputs=[args.store, args.params, args.models],
    )
    params = config.load_params(args.params)
    settings = config.section(params, "zoo", "crossfit")
    plan, fits = load_plan(args.models, f"crossfit@{args.name}")
    store = Store.load(args.store)
    result = score(params, store, args.models, plan, str(fits["model"]))
    oof.save(args.traces, result)
    traces = result.traces
    metrics = {
        "model": args.name,
        "folds": plan.k,
        "seed": plan.seed,
        "attempts": int(traces.n),
        "failures": int((~traces.success).sum()),
        "windows": int(traces.probs.shape[0]),
        "fold": fits["fold_fits"],
        "refit": fits["refit"],
        "oof": oof_metrics(traces),
        "calibration": calibration_report(result, settings["calibration"]),
    }
    io.write_json(args.metrics, io.json_safe(metrics))
    log.info(
        "%s: out-of-fold traces of %d attempts, window AUC %s -> %s",
        args.name,
        traces.n,
        metrics["oof"]["window_auc"],
        args.traces,
    )
    return 0
