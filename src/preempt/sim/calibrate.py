"""Calibration: the scripted attempt's success rate against the lateral pose noise.

Why: the paper perturbs the insertion pose by N(0, 0.875 mm) in X and Y, and about half
of its attempts fail. In simulation, success is set mostly by the hole's capture radius
(clearance + chamfer, widened by the twist's friction walking the bearing), so the
geometry is calibrated by measuring success at a few noise levels. The per-attempt
table keeps each attempt's offset, so the effective capture radius (the offset at which
success is 50 %, from a logistic fit) can be checked against the Rayleigh prediction
P(success) = 1 - exp(-r50^2 / (2 sigma^2)) of a sharp threshold.

Attempts are independent and seeded by (seed, noise level, index), so the numbers do
not depend on how many worker processes share them.
"""

from __future__ import annotations

import csv
import logging
import math
import multiprocessing as mp
from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np
from scipy import optimize, stats

from preempt import io
from preempt.progress import progress
from preempt.sim.attempt import run_scripted_attempt
from preempt.sim.config import SimConfig
from preempt.sim.robot import SimRobot

__all__ = ["CALIBRATION_COLUMNS", "calibrate", "run_attempts", "summarise", "write_calibration"]

log = logging.getLogger(__name__)

CALIBRATION_COLUMNS = (
    "noise_sd_mm",
    "attempt",
    "offset_x_mm",
    "offset_y_mm",
    "offset_mm",
    "success",
    "iterations",
    "duration_s",
)

_worker_robot: Any = None


def _init_worker(cfg: SimConfig) -> None:
    global _worker_robot
    _worker_robot = SimRobot(cfg)


def _one(task: tuple[float, int, float, float, int]) -> dict[str, Any]:
    noise_mm, index, ox, oy, seed = task
    robot = _worker_robot
    robot.reset(seed, hole_offset=(ox, oy))
    result = run_scripted_attempt(robot, robot.cfg.skill, robot.cfg.sensor.sample_period_s)
    return {
        "noise_sd_mm": noise_mm,
        "attempt": index,
        "offset_x_mm": ox * 1e3,
        "offset_y_mm": oy * 1e3,
        "offset_mm": math.hypot(ox, oy) * 1e3,
        "success": int(result.success),
        "iterations": result.iterations,
        "duration_s": round(result.duration_s, 6),
    }


def _tasks(cfg: SimConfig, seed: int) -> list[tuple[float, int, float, float, int]]:
    cal = cfg.calibration
    tasks = []
    for k, noise_mm in enumerate(cal.noise_levels_mm):
        offsets = np.random.default_rng([seed, k]).normal(0.0, noise_mm * 1e-3, (cal.attempts, 2))
        for i, (ox, oy) in enumerate(offsets):
            tasks.append((float(noise_mm), i, float(ox), float(oy), seed * 100_003 + k * 1009 + i))
    return tasks


def run_attempts(
    cfg: SimConfig, tasks: list[tuple[float, int, float, float, int]], workers: int = 1
) -> list[dict[str, Any]]:
    """Run scripted attempts (noise_mm, index, offset_x, offset_y, seed), in order."""
    if workers <= 1:
        _init_worker(cfg)
        return list(progress(map(_one, tasks), len(tasks), "calibration", "attempts", log=log))
    ctx = mp.get_context("fork")  # workers inherit the imports; no re-import of __main__
    with ctx.Pool(workers, initializer=_init_worker, initargs=(cfg,)) as pool:
        it = pool.imap(_one, tasks, chunksize=max(1, len(tasks) // (8 * workers)))
        return list(progress(it, len(tasks), "calibration", "attempts", log=log))


def _r50(offset_mm: np.ndarray, success: np.ndarray) -> float | None:
    """Offset (mm) of 50 % success from a logistic fit in the offset; None if degenerate."""
    if success.all() or not success.any():
        return None

    def nll(theta: np.ndarray) -> float:
        z = theta[1] * (theta[0] - offset_mm)
        return float(np.sum(np.logaddexp(0.0, -z) * success + np.logaddexp(0.0, z) * (1 - success)))

    start = np.array([float(np.median(offset_mm)), 5.0])
    res = optimize.minimize(nll, start, method="Nelder-Mead", options={"xatol": 1e-6})
    return float(res.x[0]) if res.success and res.x[1] > 0 else None


def summarise(rows: list[dict[str, Any]], cfg: SimConfig) -> dict[str, Any]:
    """Success rate per noise level (Wilson 95 % interval) and the capture-radius fit."""
    levels = sorted({r["noise_sd_mm"] for r in rows})
    offset = np.array([r["offset_mm"] for r in rows])
    success = np.array([r["success"] for r in rows], dtype=np.float64)
    duration = np.array([r["duration_s"] for r in rows])
    r50 = _r50(offset, success)
    z = stats.norm.ppf(0.975)
    per_level = []
    for level in levels:
        mask = np.array([r["noise_sd_mm"] == level for r in rows])
        n, k = int(mask.sum()), int(success[mask].sum())
        p = k / n
        centre = (p + z * z / (2 * n)) / (1 + z * z / n)
        half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
        rayleigh = (
            None
            if r50 is None
            else (1.0 if level == 0 else 1.0 - math.exp(-(r50**2) / (2 * level**2)))
        )
        per_level.append(
            {
                "noise_sd_mm": level,
                "attempts": n,
                "successes": k,
                "success_rate": p,
                "ci95_low": max(0.0, centre - half),
                "ci95_high": min(1.0, centre + half),
                "rayleigh_prediction": rayleigh,
                "mean_duration_s": float(np.mean(duration[mask])),
            }
        )
    g = cfg.geometry
    return {
        "levels": per_level,
        "r50_mm": r50,
        "geometry": {
            "clearance_mm": g.clearance * 1e3,
            "chamfer_mm": g.chamfer * 1e3,
            "capture_radius_mm": g.capture_radius * 1e3,
            "hole_diameter_mm": 2 * g.hole_radius * 1e3,
            "bearing_diameter_mm": g.bearing_diameter * 1e3,
        },
        "drive": asdict(cfg.drive),
        "skill": asdict(cfg.skill),
    }


def calibrate(
    cfg: SimConfig, seed: int = 0, workers: int | None = None
) -> tuple[list[dict[str, Any]], dict[str, Any]]:
    """Run the calibration sweep of `cfg.calibration`; return (per-attempt rows, summary)."""
    n_workers = cfg.calibration.workers if workers is None else workers
    tasks = _tasks(cfg, seed)
    log.info("calibration: %d attempts on %d worker(s)", len(tasks), n_workers)
    rows = run_attempts(cfg, tasks, n_workers)
    return rows, summarise(rows, cfg)


def write_calibration(rows: list[dict[str, Any]], summary: dict[str, Any], out_dir: Path) -> None:
    """Write `calibration.csv` (one row per attempt) and `calibration.json` atomically."""
    out_dir = Path(out_dir)
    with io.atomic_path(out_dir / "calibration.csv") as tmp, tmp.open("w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(CALIBRATION_COLUMNS))
        writer.writeheader()
        writer.writerows(rows)
    io.write_json(out_dir / "calibration.json", summary)
