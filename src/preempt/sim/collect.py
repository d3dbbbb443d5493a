"""Closed-loop attempts of the behaviour tree on the simulator, written as dataset CSVs.

Why the dataset's own format: the same `validate`/`preprocess` code then reads simulated
attempts, so every later stage (training, detection, makespan) can run on simulated
data unchanged. One CSV per attempt, no header: Timestamp (ISO 8601 with a UTC offset),
F_x..T_z, label (1 success, 0 failure), and the detector column: "-50" under the
reactive policy, "(-50.0, -50.0)" / "[P(success), P(failure)]" under the preemptive one.

Work is cut into *units*: one training attempt, or one episode (attempts until the first
success, as in the verification experiments). A unit's seeds depend only on (base seed,
experiment, unit index), never on which process or shard ran it, so local worker pools
and Hydra shards give the same attempts as one process. Units are run by `run_units`
(a fork pool for `workers > 1`), shards are saved as Parquet (`save_shard`) and merged
(`load_shards`) in unit order; `write_dataset` then stamps and writes the CSVs in that
order (timestamps from a fixed epoch: a seed gives byte-identical files) plus the
manifest `collect.json`.
"""

from __future__ import annotations

import logging
import multiprocessing as mp
from collections.abc import Callable, Iterable, Sequence
from dataclasses import asdict, dataclass
from datetime import UTC, datetime, timedelta
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd
import torch

from preempt import config, io
from preempt.bt.robot import Classifier, Decision
from preempt.bt.runner import run_attempt
from preempt.columns import FT_COLUMNS
from preempt.progress import progress as show_progress
from preempt.sim.config import SimConfig
from preempt.sim.robot import SimRobot

if TYPE_CHECKING:
    from preempt.bt.tree import Policy

__all__ = [
    "EPOCH",
    "EXPERIMENT_STREAMS",
    "NeverDecides",
    "SimAttempt",
    "Unit",
    "attempt_csv",
    "collect_episodes",
    "collect_shard",
    "collect_training",
    "collection_plan",
    "dataset_folders",
    "load_shards",
    "plan_units",
    "run_units",
    "save_shard",
    "summarise",
    "unit_seed",
    "write_collection",
    "write_dataset",
]

log = logging.getLogger(__name__)

#: Timestamp of the first simulated attempt (any fixed instant: files must be reproducible).
EPOCH = datetime(2026, 1, 1, tzinfo=UTC)
RESET_GAP_S = 5.0  # robot time between attempts (return to start), as in the real logs
MAX_EPISODE_ATTEMPTS = 50
#: seed stream of each experiment key: independent noise per experiment
EXPERIMENT_STREAMS = {"training": 0, "reactive": 1, "preemptive": 2}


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
class Unit:
    """One piece of work: a training attempt (`episode=False`) or an episode."""

    experiment: str  # key of data.experiments: training, reactive, preemptive
    index: int  # unit index within the experiment
    policy: str  # "reactive" | "preemptive"
    episode: bool


@dataclass(frozen=True)
class SimAttempt:
    """One simulated attempt: its outcome, the hole's true offset and its samples.

    `decision`/`decision_time_s` are the classifier's first verdict (time from the
    attempt's first sample), None with the never-deciding classifier.
    """

    experiment: str
    unit: int
    attempt: int  # attempt number within the unit (0 for training attempts)
    seed: int
    outcome: str
    label: int
    offset: tuple[float, float]
    iterations: int
    decision: str | None
    decision_time_s: float | None
    frame: pd.DataFrame  # runner's AttemptRecord.frame(): Timestamp (s), F_x..T_z, ...
    period_s: float  # the tree's tick = the sensor's sample period (sim.sensor)

    @property
    def duration_s(self) -> float:
        """Samples x period (the convention of `stats.time_source: samples`)."""
        return len(self.frame) * self.period_s

    def manifest_row(self) -> dict[str, Any]:
        return {
            "experiment": self.experiment,
            "unit": self.unit,
            "attempt": self.attempt,
            "seed": self.seed,
            "outcome": self.outcome,
            "label": self.label,
            "offset_x_mm": round(self.offset[0] * 1e3, 6),
            "offset_y_mm": round(self.offset[1] * 1e3, 6),
            "iterations": self.iterations,
            "n_samples": len(self.frame),
            "decision": self.decision,
            "decision_time_s": self.decision_time_s,
        }


def unit_seed(base: int, experiment: str, unit: int, attempt: int = 0) -> int:
    """A 32-bit seed from (base seed, experiment stream, unit, attempt): order-free."""
    stream = EXPERIMENT_STREAMS.get(experiment, 99)
    state = np.random.SeedSequence([int(base), stream, int(unit), int(attempt)])
    return int(state.generate_state(1)[0])


def collection_plan(
    cfg: SimConfig,
    attempts: int | None = None,
    episodes: int | None = None,
    policy: str = "reactive",
) -> dict[str, tuple[int, str, bool]]:
    """What stage `collect` runs: {experiment: (count, policy, episode?)}; None: `cfg`'s count.

    Training attempts are always reactive (a preempted attempt has no outcome to learn);
    the episodes run under `policy` and are keyed by it. A count of 0 leaves its entry out.
    """
    n_train = cfg.collect.training_attempts if attempts is None else attempts
    if episodes is not None:
        n_episodes = episodes
    elif policy == "reactive":
        n_episodes = cfg.collect.reactive_episodes
    else:
        n_episodes = cfg.closed_loop.preemptive_episodes
    plan: dict[str, tuple[int, str, bool]] = {}
    if n_train > 0:
        plan["training"] = (n_train, "reactive", False)
    if n_episodes > 0:
        plan[policy] = (n_episodes, policy, True)
    return plan


def plan_units(counts: dict[str, tuple[int, str, bool]]) -> list[Unit]:
    """Units of every experiment: {key: (count, policy, episode?)}, in key then index order."""
    return [
        Unit(key, i, policy, episode)
        for key, (n, policy, episode) in counts.items()
        for i in range(n)
    ]


def _run_attempt(
    robot: SimRobot, classifier: Classifier, unit: Unit, attempt: int, base_seed: int
) -> SimAttempt:
    seed = unit_seed(base_seed, unit.experiment, unit.index, attempt)
    robot.reset(seed)
    classifier.reset()
    period = robot.cfg.sensor.sample_period_s
    record = run_attempt(
        robot,
        classifier,
        robot.cfg.skill.tree_params(),
        policy=unit.policy,  # type: ignore[arg-type]
        period_s=period,
    )
    frame = record.frame()
    offset = (float(robot.hole_offset[0]), float(robot.hole_offset[1]))
    t_decision = None
    if record.decision_time is not None:
        t_decision = round(float(record.decision_time - record.start_time), 6)
    return SimAttempt(
        unit.experiment,
        unit.index,
        attempt,
        seed,
        record.outcome,
        record.label,
        offset,
        record.iterations,
        record.decision,
        t_decision,
        frame,
        period,
    )


def run_unit(
    robot: SimRobot, classifier: Classifier, unit: Unit, base_seed: int
) -> list[SimAttempt]:
    """All attempts of one unit (an episode runs until its first success)."""
    if not unit.episode:
        return [_run_attempt(robot, classifier, unit, 0, base_seed)]
    done: list[SimAttempt] = []
    for k in range(MAX_EPISODE_ATTEMPTS):
        done.append(_run_attempt(robot, classifier, unit, k, base_seed))
        if done[-1].outcome == "success":
            return done
    log.warning("%s episode %d: no success in %d attempts", unit.experiment, unit.index, k + 1)
    return done


ClassifierFactory = Callable[[], Classifier]
_worker: dict[str, Any] = {}


def _init_worker(cfg: SimConfig, factory: ClassifierFactory | None, base_seed: int) -> None:
    torch.set_num_threads(1)  # one core per worker: a detector's torch must not spread out
    _worker.update(
        robot=SimRobot(cfg),
        classifier=factory() if factory is not None else NeverDecides(),
        seed=base_seed,
    )


def _work(unit: Unit) -> list[SimAttempt]:
    return run_unit(_worker["robot"], _worker["classifier"], unit, _worker["seed"])


def run_units(
    cfg: SimConfig,
    units: Sequence[Unit],
    base_seed: int,
    workers: int = 1,
    classifier: ClassifierFactory | None = None,
    desc: str = "collect",
    progress: bool = True,
) -> list[list[SimAttempt]]:
    """Run `units` (in order of the result; `workers > 1`: a fork pool, same results).

    `classifier` builds each process's classifier (None: `NeverDecides`); it is used for
    every unit, so a reactive unit with a detector records its decisions. `progress`:
    a bar on a terminal, else a log line at most every 30 s (`preempt.progress`).
    """

    def shown(results: Iterable[list[SimAttempt]]) -> list[list[SimAttempt]]:
        return list(show_progress(results, len(units), desc, _unit_name(units), progress, log))

    if workers <= 1 or len(units) <= 1:
        _init_worker(cfg, classifier, base_seed)
        return shown(map(_work, units))
    ctx = mp.get_context("fork")  # workers inherit the imports; no re-import of __main__
    with ctx.Pool(workers, initializer=_init_worker, initargs=(cfg, classifier, base_seed)) as pool:
        return shown(pool.imap(_work, units, chunksize=1))


def _unit_name(units: Sequence[Unit]) -> str:
    """What the progress counts: attempts, episodes, or units when both are mixed."""
    kinds = {u.episode for u in units}
    return "units" if len(kinds) > 1 else ("episodes" if kinds == {True} else "attempts")


# --- shards (Hydra multirun / cluster jobs) --------------------------------------------
def collect_shard(
    cfg: SimConfig,
    plan: dict[str, tuple[int, str, bool]],
    seed: int,
    shard: tuple[int, int],
    path: Path,
    workers: int,
    classifier: ClassifierFactory | None = None,
    progress: bool = True,
) -> int:
    """Run shard K of N (`shard`: every N-th unit of `plan` from K) into `path`; units run."""
    k, n = shard
    if not 0 <= k < n:
        raise ValueError(f"shard must be in [0, {n}), got {k}")
    units = plan_units(plan)[k::n]
    save_shard(run_units(cfg, units, seed, workers, classifier, progress=progress), path)
    log.info("shard %d/%d: %d units -> %s", k, n, len(units), path)
    return len(units)


def save_shard(results: Sequence[list[SimAttempt]], path: Path) -> None:
    """One Parquet file of a shard's attempts (frames stacked, with their keys)."""
    frames = []
    for attempts in results:
        for a in attempts:
            f = a.frame.copy()
            for key, value in a.manifest_row().items():
                f[key] = value
            f["offset_x"], f["offset_y"] = a.offset
            f["period_s"] = a.period_s
            frames.append(f)
    table = pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()
    with io.atomic_path(path) as tmp:
        table.to_parquet(tmp, index=False)


def load_shards(paths: Sequence[Path]) -> list[list[SimAttempt]]:
    """Merge shard files into units, in (experiment stream, unit, attempt) order.

    Each unit must appear exactly once over all shards.
    """
    keys = ["experiment", "unit", "attempt"]
    frame_columns = ["Timestamp", *FT_COLUMNS, "label", "p_success", "p_failure", "decision"]
    units: dict[tuple[str, int], list[SimAttempt]] = {}
    for path in paths:
        table = pd.read_parquet(path)
        if table.empty:
            continue
        for (exp, unit, attempt), g in table.groupby(keys, sort=True):
            row = g.iloc[0]
            a = SimAttempt(
                str(exp),
                int(unit),
                int(attempt),
                int(row["seed"]),
                str(row["outcome"]),
                int(row["label"]),
                (float(row["offset_x"]), float(row["offset_y"])),
                int(row["iterations"]),
                None if pd.isna(row["decision"]) else str(row["decision"]),
                None if pd.isna(row["decision_time_s"]) else float(row["decision_time_s"]),
                g[frame_columns[:-1]]
                .assign(decision=g["decision"].to_numpy())
                .reset_index(drop=True),
                float(row["period_s"]),
            )
            units.setdefault((a.experiment, a.unit), []).append(a)
    ordered = sorted(units, key=lambda k: (EXPERIMENT_STREAMS.get(k[0], 99), k[0], k[1]))
    out = []
    for key in ordered:
        attempts = sorted(units[key], key=lambda a: a.attempt)
        if [a.attempt for a in attempts] != list(range(len(attempts))):
            raise ValueError(f"shards: unit {key} appears more than once or has gaps")
        out.append(attempts)
    return out


# --- writing -------------------------------------------------------------------------
def attempt_csv(attempt: SimAttempt, start: datetime, policy: str) -> str:
    """The attempt as dataset CSV text (rows stamped from `start` at robot time)."""
    f = attempt.frame
    t = f["Timestamp"].to_numpy() - f["Timestamp"].to_numpy()[0]
    stamps = pd.Series(pd.Timestamp(start) + pd.to_timedelta(np.round(t, 6), unit="s"))
    out = pd.DataFrame({"Timestamp": stamps.dt.strftime("%Y-%m-%d %H:%M:%S.%f") + "+00:00"})
    for name in FT_COLUMNS:
        out[name] = f[name].to_numpy()
    out["label"] = attempt.label
    if policy == "reactive":
        out["detector"] = "-50"
    else:
        p, q = f["p_success"].to_numpy(), f["p_failure"].to_numpy()
        pairs = pd.Series([f"[{float(a)!r}, {float(b)!r}]" for a, b in zip(p, q, strict=True)])
        out["detector"] = pairs.where(~np.isnan(p), "(-50.0, -50.0)")
    return out.to_csv(header=False, index=False, float_format="%.6g", lineterminator="\n")


def write_dataset(
    results: Sequence[list[SimAttempt]],
    out_dir: Path,
    folders: dict[str, str],
    policies: dict[str, str],
) -> list[dict[str, Any]]:
    """Write every attempt's CSV into out_dir/folders[experiment]; return manifest rows.

    Attempts of one experiment are stamped consecutively from `EPOCH` (attempt time plus
    a reset gap), in unit order, so episodes read back in the order they ran.
    """
    rows: list[dict[str, Any]] = []
    clocks: dict[str, datetime] = {}
    for attempts in results:
        for a in attempts:
            clock = clocks.get(a.experiment, EPOCH)
            name = (
                f"Sim-Bearing_Twist-Insert_{clock:%Y-%m-%d_%H-%M-%S}_"
                f"{a.unit:04d}-{a.attempt:02d}.csv"
            )
            path = Path(out_dir) / folders[a.experiment] / name
            io.write_text(path, attempt_csv(a, clock, policies[a.experiment]))
            rows.append({"file": f"{folders[a.experiment]}/{name}", **a.manifest_row()})
            clocks[a.experiment] = clock + timedelta(seconds=round(a.duration_s + RESET_GAP_S, 6))
    return rows


def dataset_folders(params: dict[str, Any]) -> dict[str, str]:
    """Folder of each experiment key (params `data.experiments`, which must name all three)."""
    return {k: str(config.section(params, "data", "experiments", k)) for k in EXPERIMENT_STREAMS}


def write_collection(
    out: Path,
    results: Sequence[list[SimAttempt]],
    folders: dict[str, str],
    *,
    seed: int,
    cfg: SimConfig,
    plan: dict[str, tuple[int, str, bool]],
    merged_shards: Sequence[Path] | None = None,
) -> dict[str, Any]:
    """Write `results` as a dataset folder with its manifest (atomically); return the summary.

    The one writer of simulated datasets: `preempt collect` and stage `sim_closed_loop`
    (its preemptive episodes) both use it, so equal runs give byte-identical folders.
    """
    policies = {k: ("preemptive" if k == "preemptive" else "reactive") for k in folders}
    with io.atomic_dir(out) as tmp:
        rows = write_dataset(results, tmp, folders, policies)
        summary = summarise(results)
        manifest = {
            "seed": seed,
            "lateral_sd_m": cfg.lateral_sd,
            "plan": {k: {"units": n, "policy": p, "episodes": e} for k, (n, p, e) in plan.items()},
            "merged_shards": [str(p) for p in merged_shards] if merged_shards else None,
            "summary": summary,
            "sim": config_record(cfg),
            "attempts": rows,
        }
        io.write_json(tmp / "collect.json", manifest)
    return summary


def summarise(results: Sequence[list[SimAttempt]]) -> dict[str, Any]:
    """Per experiment: attempts, successes, failure rate, MTS, MTF, episodes, makespans."""
    out: dict[str, Any] = {}
    for exp in dict.fromkeys(a.experiment for r in results for a in r):
        units = [r for r in results if r and r[0].experiment == exp]
        flat = [a for r in units for a in r]
        labels = np.array([a.label for a in flat])
        times = np.array([a.duration_s for a in flat])
        entry: dict[str, Any] = {
            "attempts": len(flat),
            "successes": int(labels.sum()),
            "failure_rate": float(1 - labels.mean()) if flat else None,
            "mts_s": float(times[labels == 1].mean()) if labels.any() else None,
            "mtf_s": float(times[labels == 0].mean()) if (labels == 0).any() else None,
        }
        if exp != "training":  # the verification experiments are episodes
            spans = np.array([sum(a.duration_s for a in r) for r in units])
            entry.update(
                episodes=len(units),
                makespan_mean_s=float(spans.mean()),
                makespan_sd_s=float(spans.std()),
            )
        out[exp] = entry
    return out


# --- convenience (tests, the command) ------------------------------------------------
def collect_training(
    cfg: SimConfig,
    out_dir: Path,
    attempts: int,
    seed: int = 0,
    folder: str = "Twist-Training",
    workers: int = 1,
) -> list[SimAttempt]:
    """`attempts` independent reactive attempts into out_dir/folder (one CSV each)."""
    units = plan_units({"training": (attempts, "reactive", False)})
    results = run_units(cfg, units, seed, workers)
    write_dataset(results, out_dir, {"training": folder}, {"training": "reactive"})
    done = [a for r in results for a in r]
    log.info(
        "collected %d attempts (%d succeed) into %s", attempts, sum(a.label for a in done), out_dir
    )
    return done


def collect_episodes(
    cfg: SimConfig,
    out_dir: Path,
    episodes: int,
    policy: Policy,
    folder: str,
    seed: int = 0,
    experiment: str = "reactive",
    workers: int = 1,
    classifier: ClassifierFactory | None = None,
) -> list[list[SimAttempt]]:
    """`episodes` episodes (attempts until the first success) under `policy`."""
    units = plan_units({experiment: (episodes, policy, True)})
    results = run_units(cfg, units, seed, workers, classifier)
    write_dataset(results, out_dir, {experiment: folder}, {experiment: policy})
    return results


def config_record(cfg: SimConfig) -> dict[str, Any]:
    """The simulator configuration as plain data (for the manifest)."""
    return asdict(cfg)
