"""Stage `sim_closed_loop`: train a detector on simulated data, run both policies live.

Reads the simulated training attempts of stage `collect` (RAW/Twist-Training), fits the
detector (params `model`/`train`, epochs capped by `sim.closed_loop.max_epochs`) into
MODEL_DIR, runs `sim.closed_loop.reactive_episodes` reactive and `preemptive_episodes`
preemptive episodes with it, and writes the metrics JSON (makespans, the detector's
confusion matrix and timings, Eq. 9 / Eq. 1 predictions) and the per-episode table
(CSV); with --attempts also the per-attempt table, with --preemptive-raw also the
preemptive episodes as a dataset folder (the simulated preemptive verification
experiment). See `preempt.sim.closed_loop`; the report stage turns the metrics into
rows (`preempt.report.sim_closed_loop`).

Example:
  preempt sim_closed_loop --params params.yaml --raw data/sim/raw \\
      --model-dir data/sim/detector --out metrics/sim/closed_loop.json \\
      --episodes metrics/sim/closed_loop_episodes.csv
"""

from __future__ import annotations

import argparse
import logging
from pathlib import Path

import pandas as pd

from preempt import config, io, timings
from preempt.sim import closed_loop

log = logging.getLogger(__name__)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--params", type=Path, required=True, help="params.yaml")
    parser.add_argument("--raw", type=Path, required=True, help="collect's output (data/sim/raw)")
    parser.add_argument("--model-dir", type=Path, required=True, help="where model.pt goes")
    parser.add_argument("--out", type=Path, required=True, help="metrics JSON")
    parser.add_argument("--episodes", type=Path, required=True, help="per-episode CSV")
    parser.add_argument("--attempts", type=Path, default=None, help="also a per-attempt CSV")
    parser.add_argument(
        "--preemptive-raw",
        type=Path,
        default=None,
        help="also write the preemptive episodes here in the dataset's layout",
    )
    parser.add_argument("--timings", type=Path, help=timings.HELP)
    parser.add_argument("--workers", type=int, default=None, help="override workers")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.add_argument("--force", action="store_true", help=io.FORCE_HELP)


def _write_csv(table: pd.DataFrame, path: Path) -> None:
    with io.atomic_path(path) as tmp:
        table.to_csv(tmp, index=False, float_format="%.6g", lineterminator="\n")


def run(args: argparse.Namespace) -> int:
    params = config.load_params(args.params)
    folders = (args.model_dir, args.preemptive_raw)
    io.check_distinct(folders, [args.raw])
    io.check_output_files(args.out, args.episodes, args.attempts)
    with io.output_dirs(*folders, force=args.force):  # refused before the hours of work
        metrics, table, attempts, seconds = closed_loop.closed_loop(
            params,
            args.raw,
            args.model_dir,
            workers=args.workers,
            progress=not args.no_progress,
            preemptive_raw=args.preemptive_raw,
        )
    io.write_json(args.out, metrics)
    if args.timings is not None:
        timings.record(args.timings, "sim_closed_loop", seconds)
    _write_csv(table, args.episodes)
    if args.attempts is not None:
        _write_csv(attempts, args.attempts)
    pred = metrics["predictions"]
    log.info(
        "reactive %.1f s (Eq. 9 %s), preemptive %.1f s (Eq. 1 %s)",
        metrics["reactive"]["makespan"]["mean_s"],
        pred.get("eq9_derived_step1_s"),
        metrics["preemptive"]["makespan"]["mean_s"],
        pred["eq1"]["derived_step1_s"],
    )
    return 0
