"""Stage `detect`: the paper's early-failure rule on held-out attempts, Eq. 1 from it.

Runs the trained detector (`--model`, the train stage's export) with the rule of
params `detect` on the reactive experiment (never used for training or model
selection), in-sample on the training experiment, and reconstructs the authors'
recorded detector on the preemptive one (`preempt.analysis.detect`); Eq. 1 from our
confusion matrix against the measured preemptive makespan (`--experiment-stats`), the
counterfactual replay, the bounds and the bootstrap intervals. Writes the metrics
(`--out`), the per-attempt decisions (`--decisions`, CSV) and, with
`--operating-point`, the predictor's operating point that `preempt makespan` reads, and
the headline (`--headline`: Eq. 1 and its error, the numbers `dvc exp show` lists).
Without --model only the authors' detector is reconstructed. The report stage turns
the metrics into rows (`preempt.report.detect`).

Example:
  preempt detect --store data/store --model models/train/model.pt --params params.yaml \\
      --experiment-stats metrics/experiment_stats.json --out metrics/detect.json \\
      --decisions metrics/detect_decisions.csv --headline metrics/detect_headline.json
"""

from __future__ import annotations

import argparse
import logging
from pathlib import Path
from typing import Any

from preempt import config, io, outpaths
from preempt.analysis.detect import evaluate
from preempt.analysis.measured import measured_makespans, measured_preemptive
from preempt.detect.bounded import ScoringError
from preempt.errors import UserError
from preempt.io import json_safe
from preempt.stages import add_paths
from preempt.stages._inputs import load_model, load_stats, load_store

log = logging.getLogger(__name__)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_paths(
        parser,
        {
            "--experiment-stats": "measured makespans (stage experiment_stats); absent: "
            "Eq. 1's error is not computed",
            "--out": "metrics JSON to write",
            "--decisions": "per-attempt decisions table (CSV) to write",
            "--headline": "DVC metrics JSON to write: Eq. 1 (derived, unit step) from our "
            "confusion matrix and its error against the measured preemptive makespan",
        },
    )
    parser.add_argument(
        "--model", type=Path, default=None, help="model.pt from `preempt train` (or its folder)"
    )
    parser.add_argument(
        "--operating-point",
        type=Path,
        default=None,
        help="also write the predictor's operating point (makespan --operating-point JSON)",
    )
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")


def headline(metrics: dict[str, Any]) -> dict[str, float | None]:
    """The stage's DVC metrics: Eq. 1 (derived, unit step) from our confusion matrix and its
    error against the measured preemptive makespan (null without --model), under keys no
    other metrics file has, so `dvc exp show` names them without their file's path."""
    eq1 = metrics.get("eq1", {})
    return {"detect_eq1_s": eq1.get("derived_step1_s"), "detect_err_pct": eq1.get("error_pct")}


def run(args: argparse.Namespace) -> int:
    outpaths.check(
        {
            "--out": args.out,
            "--decisions": args.decisions,
            "--operating-point": args.operating_point,
            "--headline": args.headline,
        },
        inputs=[args.store, args.params, args.model, args.experiment_stats],
    )
    params = config.load_params(args.params)
    store = load_store(args.store)
    scorer = load_model(args.model, params) if args.model is not None else None
    if scorer is None:
        log.warning("no --model: only the authors' recorded detector is reconstructed")
    stats = load_stats(args.experiment_stats)
    try:
        measured = measured_preemptive(stats, str(args.experiment_stats))
    except ValueError as err:  # the file lacks the key: not experiment_stats' metrics
        raise UserError(f"--experiment-stats {err}") from None
    try:
        metrics, decisions = evaluate(
            params,
            store,
            scorer,
            measured,
            measured_makespans(stats),
            progress=not args.no_progress,
        )
    except ScoringError as err:
        raise UserError(f"--model {args.model}: {err}") from None
    io.write_json(args.out, json_safe(metrics))
    io.write_json(args.headline, json_safe(headline(metrics)))
    with io.atomic_path(args.decisions) as tmp:
        decisions.to_csv(tmp, index=False)
    if args.operating_point is not None:
        op = metrics.get("operating_point")
        if op is None:
            raise SystemExit(
                f"{args.operating_point}: no operating point (needs --model, and successes "
                "and failures in the held-out experiment)"
            )
        io.write_json(args.operating_point, op)
    log.info("wrote %s, %s, %s", args.out, args.decisions, args.headline)
    return 0
