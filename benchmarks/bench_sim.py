"""Simulator benchmarks: real-time factor of one attempt, and the speed-up of 2 workers.

`sim_realtime_factor`: simulated seconds per wall second of one scripted twist-insert
attempt on one core (a 3 mm offset, so the attempt runs all 6 iterations: the longest
kind; the skill polls at the sensor's sample period, as the tree ticks), best of 3; the
goal is >= 10. `sim_2_workers`: wall time of 16 seeded attempts
(noise N(0, 0.875 mm)) on 2 worker processes, against the same 16 on one process
(baseline), measured side by side; ratio = speed-up (pool start-up included).
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from benchmarks.common import entry, sized
from preempt.sim.attempt import run_scripted_attempt
from preempt.sim.calibrate import run_attempts
from preempt.sim.config import SimConfig
from preempt.sim.robot import SimRobot


def _realtime_factor(cfg: SimConfig, repeat: int = 3) -> float:
    robot = SimRobot(cfg)
    best = 0.0
    for _ in range(repeat):
        robot.reset(0, hole_offset=(0.003, 0.0))
        t0 = time.perf_counter()
        result = run_scripted_attempt(robot, cfg.skill, cfg.sensor.sample_period_s)
        best = max(best, result.duration_s / (time.perf_counter() - t0))
    return best


def _timed(cfg: SimConfig, tasks: list, workers: int) -> float:
    t0 = time.perf_counter()
    run_attempts(cfg, tasks, workers=workers)
    return time.perf_counter() - t0


def run(tiny: bool = False) -> list[dict[str, Any]]:
    cfg = SimConfig()
    offsets = np.random.default_rng(0).normal(0.0, cfg.lateral_sd, (sized(tiny, 16, 2), 2))
    tasks = [(0.875, i, float(x), float(y), i) for i, (x, y) in enumerate(offsets)]
    rtf = _realtime_factor(cfg, repeat=sized(tiny, 3, 1))
    serial = _timed(cfg, tasks, 1)
    parallel = _timed(cfg, tasks, 2)
    return [
        entry("sim_realtime_factor", rtf, "sim s / wall s"),
        entry("sim_2_workers", parallel, "s", baseline=serial, ratio=serial / parallel),
    ]
