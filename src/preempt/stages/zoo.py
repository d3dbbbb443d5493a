"""Stage `zoo`: every model of the zoo through one protocol; the best detector.

Per model (params `zoo.models`, each from `--zoo-dir`/NAME, stage `zoo_train@NAME`; the
paired reference is `zoo.reference` with the paper's rule): the paper's rule and the rule
chosen by cross-validated Eq. 1 makespan on the training experiment's validation split
(`preempt.analysis.zoo`), each reported once on the reactive verification set. With
`--crossfit-dir`/`--crossfit-traces` (stages crossfit@NAME, crossfit_eval@NAME), each
model's cross-fit joins as NAME@ensemble (the fold ensemble) and NAME@refit (params
`zoo.deployed`): rules, policies and calibration chosen on the out-of-fold traces of
every training attempt.
The best detector is chosen by its training score only (the CV estimate for a selected
rule, the training makespan for the paper's fixed rule), among the cross-fitted entries
where there are any; the verification set never takes part in a choice.

Writes `--out` (per model and rule: confusion, MTN/MTP, Eq. 1 on both sets), `--table`
(CSV, one row per model and rule) and `--curves` (makespan against threshold, for
fig_threshold). The report stage turns the metrics into rows (`preempt.report.zoo`).

Example:
  preempt zoo --store data/store --params params.yaml --zoo-dir models/zoo_train \\
      --experiment-stats metrics/experiment_stats.json \\
      --crossfit-dir models/crossfit --crossfit-traces metrics/crossfit \\
      --out metrics/zoo.json --table metrics/zoo.csv --curves metrics/zoo_curves.json
"""

from __future__ import annotations

import argparse
import logging
import time
from pathlib import Path
from typing import Any

import pandas as pd

from preempt import config, io, outpaths, timings
from preempt.analysis import oof
from preempt.analysis.measured import measured_preemptive, read_stats
from preempt.analysis.zoo import (
    day_record,
    evaluate_crossfit,
    evaluate_model,
    summarize,
    verification_ids,
)
from preempt.analysis.zoo_table import CSV_COLUMNS
from preempt.data.folds import REFIT_DIR
from preempt.data.folds import load as load_plan
from preempt.data.store import Store
from preempt.detect.ensemble import load_ensemble
from preempt.detect.scorer import load_scorer
from preempt.errors import UserError
from preempt.stages import add_paths
from preempt.training.zoo_params import model_params

log = logging.getLogger(__name__)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_paths(
        parser,
        {
            "--zoo-dir": "the zoo_train exports (one NAME/ each)",
            "--experiment-stats": "measured preemptive makespan (stage experiment_stats); "
            "absent: not compared",
            "--out": "metrics JSON to write",
            "--table": "CSV table to write",
            "--curves": "fig_threshold's data (JSON) to write",
        },
    )
    parser.add_argument(
        "--crossfit-dir",
        type=Path,
        default=None,
        help="the crossfit exports (NAME/fold_K, NAME/refit); with --crossfit-traces, each "
        "model's deployed cross-fits (params zoo.deployed) join the zoo",
    )
    parser.add_argument(
        "--crossfit-traces",
        type=Path,
        default=None,
        help="the folder of the crossfit stage's out-of-fold traces (NAME_oof.npz)",
    )
    parser.add_argument(
        "--models", nargs="*", default=None, help="only these zoo models (default zoo.models)"
    )
    parser.add_argument("--timings", type=Path, help=timings.HELP)
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")


def _evaluate(
    name: str, params: dict[str, Any], store: Store, ver_ids: Any, args: argparse.Namespace
) -> dict[str, Any]:
    """One model's entry, from its zoo_train export `--zoo-dir`/NAME."""
    t0 = time.perf_counter()
    eff, path = model_params(params, name), args.zoo_dir / name
    scorer = load_scorer(path)
    entry = evaluate_model(name, scorer, store, eff, ver_ids, progress=not args.no_progress)
    entry["source"] = str(path)
    entry["wall_s"]["total"] = time.perf_counter() - t0
    return entry


def plan_record(root: Path) -> dict[str, Any]:
    """The rest of a crossfit export's plan (what its fitting knows), or one line."""
    try:
        return load_plan(root)[1]
    except ValueError as err:
        raise UserError(f"--crossfit-dir: {err}") from None


def _crossfit_scorer(root: Path, deployed: str, folds: int, zoo_model: Path) -> Any:
    """The deployed detector of a crossfit export: the fold ensemble or the refit (the
    zoo_train model `zoo_model` where the plan says the refit would repeat it)."""
    if deployed == "ensemble":
        return load_ensemble(root, folds)
    if deployed == "refit":
        if plan_record(root).get("refit_is_zoo_train"):
            return load_scorer(zoo_model)
        if not (root / REFIT_DIR).is_dir():
            raise UserError(
                f"{root}: no refit/ (set zoo.crossfit.refit: true or drop refit from zoo.deployed)"
            )
        return load_scorer(root / REFIT_DIR)
    raise UserError(f"zoo.deployed: {deployed!r}, expected ensemble or refit")


def _cross_fitted(
    name: str, params: dict[str, Any], store: Store, ver_ids: Any, args: argparse.Namespace
) -> list[dict[str, Any]]:
    """NAME's entries for every deployed cross-fit (none without --crossfit-dir)."""
    if args.crossfit_dir is None or args.crossfit_traces is None:
        return []
    traces_path = args.crossfit_traces / f"{name}_oof.npz"
    try:
        out_of_fold = oof.load(traces_path)
    except (OSError, ValueError) as err:
        raise UserError(f"{traces_path}: {err}; run `dvc repro crossfit_eval@{name}`") from err
    eff, entries = model_params(params, name), []
    for deployed in config.section(params, "zoo", "deployed"):
        t0 = time.perf_counter()
        root = args.crossfit_dir / name
        folds = int(out_of_fold.header["folds"])
        scorer = _crossfit_scorer(root, str(deployed), folds, args.zoo_dir / name)
        entry = evaluate_crossfit(
            name, str(deployed), out_of_fold, scorer, store, eff, ver_ids, not args.no_progress
        )
        entry["source"] = str(root)
        entry["wall_s"]["total"] = time.perf_counter() - t0
        entries.append(entry)
    return entries


def _seconds(entries: list[dict[str, Any]]) -> dict[str, Any]:
    """Each entry's seconds, taken out of it: they go to the timings record, not --out."""
    return {str(e["model"]): e.pop("wall_s") for e in entries}


def run(args: argparse.Namespace) -> int:
    outpaths.check(
        {"--out": args.out, "--table": args.table, "--curves": args.curves},
        inputs=[args.store, args.params, args.zoo_dir, args.experiment_stats],
    )
    params = config.load_params(args.params)
    names = list(args.models) if args.models else list(config.section(params, "zoo", "models"))
    store = Store.load(args.store)
    ver_ids = verification_ids(store, params)
    measured = measured_preemptive(read_stats(args.experiment_stats), str(args.experiment_stats))
    entries = [
        entry
        for name in names
        for entry in [
            _evaluate(name, params, store, ver_ids, args),
            *_cross_fitted(name, params, store, ver_ids, args),
        ]
    ]
    seconds = _seconds(entries)
    recording = day_record(store, params, ver_ids)
    metrics, curves, rows = summarize(entries, params, int(ver_ids.size), measured, recording)
    io.write_json(args.out, metrics)
    io.write_json(args.curves, curves)
    with io.atomic_path(args.table) as tmp:
        pd.DataFrame(rows, columns=list(CSV_COLUMNS)).to_csv(tmp, index=False)
    if args.timings is not None:
        total = sum(float(s["total"]) for s in seconds.values())
        timings.record(args.timings, "zoo", {**seconds, "total": total})
    best = metrics["best"]
    log.info(
        "zoo: best %s (%s rule): training %s s, verification %s s; wrote %s, %s, %s",
        best and best["model"],
        best and best["rule"],
        best and best["training_score_s"],
        best and best["verification_eq1_s"],
        args.out,
        args.table,
        args.curves,
    )
    return 0
