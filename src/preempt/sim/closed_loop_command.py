"""Stage `sim_closed_loop`: train a detector on simulated data, run both policies live.

Reads the simulated training attempts of stage `collect` (RAW/Twist-Training), fits the
detector (params `model`/`train`, epochs capped by `sim.closed_loop.max_epochs`) into
MODEL_DIR, runs `sim.closed_loop.reactive_episodes` reactive and `preemptive_episodes`
preemptive episodes with it, and writes the metrics JSON (makespans, the detector's
confusion matrix and timings, Eq. 9 / Eq. 1 predictions), the per-episode and
per-attempt tables (CSV) and a results fragment; with --preemptive-raw also the
preemptive episodes as a dataset folder (the simulated preemptive verification
experiment). See `preempt.sim.closed_loop`.
"""

from __future__ import annotations

import argparse
import logging
from pathlib import Path

from preempt import io

log = logging.getLogger(__name__)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--raw", type=Path, required=True, help="collect's output (data/sim/raw)")
    parser.add_argument("--model-dir", type=Path, required=True, help="where model.pt goes")
    parser.add_argument("--out", type=Path, required=True, help="metrics JSON")
    parser.add_argument("--episodes", type=Path, required=True, help="per-episode CSV")
    parser.add_argument("--attempts", type=Path, default=None, help="per-attempt CSV")
    parser.add_argument("--results", type=Path, default=None, help="results fragment")
    parser.add_argument(
        "--preemptive-raw",
        type=Path,
        default=None,
        help="also write the preemptive episodes here in the dataset's layout",
    )
    parser.add_argument("--params", type=Path, default=None, help="params.yaml")
    parser.add_argument("--workers", type=int, default=None, help="override workers")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.add_argument("--force", action="store_true", help=io.FORCE_HELP)


def run(args: argparse.Namespace) -> int:
    from preempt import config
    from preempt.sim.closed_loop import closed_loop, results_fragment

    params = config.load_params(args.params) if args.params else config.load_params()
    folders = (args.model_dir, args.preemptive_raw)
    io.check_distinct(folders, [args.raw])
    io.check_output_files(args.out, args.episodes, args.attempts, args.results)
    with io.output_dirs(*folders, force=args.force):  # refused before the hours of work
        metrics, table, attempts = closed_loop(
            params,
            args.raw,
            args.model_dir,
            workers=args.workers,
            progress=not args.no_progress,
            preemptive_raw=args.preemptive_raw,
        )
    io.write_json(args.out, metrics)
    with io.atomic_path(args.episodes) as tmp:
        table.to_csv(tmp, index=False, float_format="%.6g", lineterminator="\n")
    if args.attempts is not None:
        with io.atomic_path(args.attempts) as tmp:
            attempts.to_csv(tmp, index=False, float_format="%.6g", lineterminator="\n")
    if args.results is not None:
        results_fragment(metrics).write(args.results)
    pred = metrics["predictions"]
    log.info(
        "reactive %.1f s (Eq. 9 %s), preemptive %.1f s (Eq. 1 %s)",
        metrics["reactive"]["makespan"]["mean_s"],
        pred.get("eq9_derived_step1_s"),
        metrics["preemptive"]["makespan"]["mean_s"],
        pred["eq1"].get("derived_step1_s"),
    )
    return 0
