"""Stage sim_calibration: success of the scripted twist insert against lateral pose noise.

Runs `sim.calibration.attempts` scripted attempts of the MuJoCo cell at each noise level
of `sim.calibration.noise_levels_mm` (params.yaml) and writes OUT/calibration.csv (one
row per attempt: offset, success, iterations, duration) and OUT/calibration.json (rates
with Wilson 95 % intervals, the fitted 50 % capture offset r50 and the geometry). With
--results, a results fragment compares the failure rate at the paper's 0.875 mm with
the paper's training failure rate (43.6 %); with --render DIR, PNGs of the cell's
states are drawn too (needs EGL).
"""

from __future__ import annotations

import argparse
import logging
from pathlib import Path

from preempt import io

log = logging.getLogger(__name__)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--out", type=Path, required=True, help="folder for calibration.csv/json")
    parser.add_argument(
        "--params", type=Path, default=None, help="params.yaml (default: project's)"
    )
    parser.add_argument("--results", type=Path, default=None, help="results fragment to write")
    parser.add_argument("--attempts", type=int, default=None, help="override attempts per level")
    parser.add_argument("--workers", type=int, default=None, help="override worker processes")
    parser.add_argument("--render", type=Path, default=None, help="also render PNGs into DIR")


def run(args: argparse.Namespace) -> int:
    from dataclasses import replace

    from preempt import config
    from preempt.paper import PRINTED
    from preempt.results import Fragment, Row
    from preempt.sim.calibrate import calibrate, write_calibration
    from preempt.sim.config import SimConfig

    params = config.load_params(args.params) if args.params else config.load_params()
    if "sim" not in params:
        raise SystemExit("params.yaml has no `sim` section: run `preempt compose-params`")
    cfg = SimConfig.from_mapping(params["sim"])
    # files into --out (the folder itself is never replaced): refused before the sweep
    io.check_output_files(args.out / "calibration.csv", args.out / "calibration.json", args.results)
    if args.render is not None:
        io.check_files_dir(args.render)
    if args.attempts is not None:
        cfg = replace(cfg, calibration=replace(cfg.calibration, attempts=args.attempts))
    rows, summary = calibrate(cfg, seed=int(params.get("seed", 0)), workers=args.workers)
    write_calibration(rows, summary, args.out)
    for level in summary["levels"]:
        log.info(
            "noise %.3f mm: %d/%d succeed (%.1f %%)",
            level["noise_sd_mm"],
            level["successes"],
            level["attempts"],
            100 * level["success_rate"],
        )
    log.info("r50 = %s mm; wrote %s", summary["r50_mm"], args.out)
    if args.results is not None:
        paper_sd_mm = cfg.lateral_sd * 1e3
        match = [lv for lv in summary["levels"] if abs(lv["noise_sd_mm"] - paper_sd_mm) < 1e-9]
        fragment_rows = []
        if match:
            lv = match[0]
            fragment_rows.append(
                Row(
                    id="sim_failure_rate",
                    quantity=f"Simulated failure rate, lateral noise N(0, {paper_sd_mm:g} mm)",
                    paper=PRINTED["training_failure_rate"][0],
                    reproduced=1.0 - lv["success_rate"],
                    unit="fraction",
                    note=(
                        f"{lv['attempts'] - lv['successes']}/{lv['attempts']} scripted attempts; "
                        "the chamfer is calibrated for about half failing, so this checks the "
                        "calibration, not the paper"
                    ),
                )
            )
        Fragment(rows=fragment_rows).write(args.results)
    if args.render is not None:
        from preempt.sim.render import render_states

        render_states(args.render, cfg)
        log.info("rendered into %s", args.render)
    return 0
