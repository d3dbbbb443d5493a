"""Closed-loop attempts of the behaviour tree on the simulator, written as dataset CSVs.

Why the dataset's own format: the same `validate`/`preprocess` code then reads simulated
attempts, so every later stage (training, detection, makespan) can run on simulated
data unchanged. One CSV per attempt, no header: Timestamp (ISO 8601 with a UTC offset),
F_x..T_z, label (1 success, 0 failure), and the detector column: "-50" under the
reactive policy, "(-50.0, -50.0)" / "[P(success), P(failure)]" under the preemptive one.

`collect_training` runs independent attempts (the paper's 250 training attempts);
`collect_episodes` repeats attempts until the first success (the verification
experiments' episodes). Each attempt draws its own lateral pose noise from the seed.
Timestamps start at a fixed epoch and advance by each attempt's robot time plus a reset
gap, so a seed gives byte-identical files.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from datetime import UTC, datetime, timedelta
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pandas as pd

from preempt import io
from preempt.bt.robot import WRENCH_COLUMNS, Classifier, Decision
from preempt.sim.config import SimConfig

if TYPE_CHECKING:
    from preempt.bt.tree import Policy
    from preempt.sim.robot import SimRobot

__all__ = ["EPOCH", "NeverDecides", "SimAttempt", "collect_episodes", "collect_training"]

log = logging.getLogger(__name__)

#: Timestamp of the first simulated attempt (any fixed instant: files must be reproducible).
EPOCH = datetime(2026, 1, 1, tzinfo=UTC)
RESET_GAP_S = 5.0  # robot time between attempts (return to start), as in the real logs


class NeverDecides:
    """The reactive policy's classifier slot: records nothing, never preempts."""

    def reset(self) -> None:
        return None

    def push(self, sample: np.ndarray) -> Decision | None:
        return None

    @property
    def last_output(self) -> tuple[float, float] | None:
        return None


@dataclass(frozen=True)
class SimAttempt:
    """One simulated attempt: its outcome, the hole's true offset and its samples."""

    index: int
    seed: int
    outcome: str
    label: int
    offset: tuple[float, float]
    frame: pd.DataFrame  # runner's AttemptRecord.frame(): Timestamp (s), F_x..T_z, ...

    @property
    def duration_s(self) -> float:
        t = self.frame["Timestamp"].to_numpy()
        return float(t[-1] - t[0]) if len(t) else 0.0


def _run(
    robot: SimRobot, classifier: Classifier, seed: int, index: int, policy: Policy
) -> SimAttempt:
    from preempt.bt.runner import run_attempt

    robot.reset(seed)
    classifier.reset()
    record = run_attempt(robot, classifier, policy=policy)
    frame = record.frame()
    offset = (float(robot.hole_offset[0]), float(robot.hole_offset[1]))
    return SimAttempt(index, seed, record.outcome, record.label, offset, frame)


def attempt_csv(attempt: SimAttempt, start: datetime, policy: Policy) -> str:
    """The attempt as dataset CSV text (rows stamped from `start` at robot time)."""
    f = attempt.frame
    t = f["Timestamp"].to_numpy() - f["Timestamp"].to_numpy()[0]
    stamps = pd.Series(pd.Timestamp(start) + pd.to_timedelta(t, unit="s"))
    out = pd.DataFrame({"Timestamp": stamps.dt.strftime("%Y-%m-%d %H:%M:%S.%f") + "+00:00"})
    for name in WRENCH_COLUMNS:
        out[name] = f[name].to_numpy()
    out["label"] = attempt.label
    if policy == "reactive":
        out["detector"] = "-50"
    else:
        p, q = f["p_success"].to_numpy(), f["p_failure"].to_numpy()
        pairs = pd.Series([f"[{a!r}, {b!r}]" for a, b in zip(p, q, strict=True)])
        out["detector"] = pairs.where(~np.isnan(p), "(-50.0, -50.0)")
    return out.to_csv(header=False, index=False, float_format="%.6g", lineterminator="\n")


def _write(attempts: list[SimAttempt], folder: Path, policy: Policy) -> list[Path]:
    paths = []
    clock = EPOCH
    for attempt in attempts:
        name = f"Sim-Bearing_Twist-Insert_{clock:%Y-%m-%d_%H-%M-%S}_{attempt.index:04d}.csv"
        path = folder / name
        io.write_text(path, attempt_csv(attempt, clock, policy))
        paths.append(path)
        clock += timedelta(seconds=attempt.duration_s + RESET_GAP_S)
    return paths


def collect_training(
    cfg: SimConfig, out_dir: Path, attempts: int, seed: int = 0, folder: str = "Twist-Training"
) -> list[SimAttempt]:
    """`attempts` independent reactive attempts into out_dir/folder (one CSV each)."""
    from tqdm import tqdm

    from preempt.sim.robot import SimRobot

    robot = SimRobot(cfg)
    done = [
        _run(robot, NeverDecides(), seed * 1_000_003 + i, i, "reactive")
        for i in tqdm(range(attempts), desc="collect", unit="attempt", leave=False)
    ]
    _write(done, Path(out_dir) / folder, "reactive")
    successes = sum(a.label for a in done)
    log.info("collected %d attempts (%d succeed) into %s", attempts, successes, out_dir)
    return done


def collect_episodes(
    cfg: SimConfig,
    out_dir: Path,
    episodes: int,
    classifier: Classifier,
    policy: Policy,
    folder: str,
    seed: int = 0,
    max_attempts: int = 50,
) -> list[list[SimAttempt]]:
    """`episodes` episodes (attempts until the first success) under `policy`."""
    from tqdm import tqdm

    from preempt.sim.robot import SimRobot

    robot = SimRobot(cfg)
    result: list[list[SimAttempt]] = []
    index = 0
    for e in tqdm(range(episodes), desc="collect", unit="episode", leave=False):
        episode: list[SimAttempt] = []
        for _ in range(max_attempts):
            attempt = _run(robot, classifier, seed * 1_000_003 + index, index, policy)
            episode.append(attempt)
            index += 1
            if attempt.outcome == "success":
                break
        else:
            log.warning("episode %d: no success in %d attempts", e, max_attempts)
        result.append(episode)
    _write([a for ep in result for a in ep], Path(out_dir) / folder, policy)
    return result
