"""Stage `sim_calibration`: success of the scripted twist insert against lateral pose noise.

Runs `sim.calibration.attempts` scripted attempts of the MuJoCo cell at each noise level
of `sim.calibration.noise_levels_mm` and writes OUT/calibration.csv (one row per
attempt: offset, success, iterations, duration) and OUT/calibration.json (rates with
Wilson 95 % intervals, the fitted 50 % capture offset r50 and the geometry); see
`preempt.sim.calibrate`. The report stage compares the failure rate at `sim.lateral_sd`
with the paper's training failure rate (`preempt.report.sim_calibration`). With
--render DIR, PNGs of the cell's states are drawn too (needs EGL).

Example:
  preempt sim_calibration --params params.yaml --out metrics/sim
"""

from __future__ import annotations

import argparse
import logging
from dataclasses import replace
from pathlib import Path

from preempt import config, io
from preempt.sim import calibrate, render
from preempt.sim.config import SimConfig

log = logging.getLogger(__name__)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--params", type=Path, required=True, help="params.yaml")
    parser.add_argument("--out", type=Path, required=True, help="folder for calibration.csv/json")
    parser.add_argument("--attempts", type=int, default=None, help="override attempts per level")
    parser.add_argument("--workers", type=int, default=None, help="override worker processes")
    parser.add_argument("--render", type=Path, default=None, help="also render PNGs into DIR")


def run(args: argparse.Namespace) -> int:
    params = config.load_params(args.params)
    cfg = SimConfig.from_mapping(params["sim"])
    # files into --out (the folder itself is never replaced): refused before the sweep
    io.check_output_files(args.out / "calibration.csv", args.out / "calibration.json")
    if args.render is not None:
        io.check_files_dir(args.render)
    if args.attempts is not None:
        cfg = replace(cfg, calibration=replace(cfg.calibration, attempts=args.attempts))
    rows, summary = calibrate.calibrate(cfg, seed=int(params["seed"]), workers=args.workers)
    calibrate.write_calibration(rows, summary, args.out)
    for level in summary["levels"]:
        log.info(
            "noise %.3f mm: %d/%d succeed (%.1f %%)",
            level["noise_sd_mm"],
            level["successes"],
            level["attempts"],
            100 * level["success_rate"],
        )
    log.info("r50 = %s mm; wrote %s", summary["r50_mm"], args.out)
    if args.render is not None:
        render.render_states(args.render, cfg)
        log.info("rendered into %s", args.render)
    return 0
