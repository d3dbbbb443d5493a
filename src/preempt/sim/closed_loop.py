"""Closed loop in simulation: the paper's validation, with a detector trained on sim data.

Why: the paper trains its detector on 250 reactive attempts, then measures reactive and
preemptive episodes and compares them with Eq. 9 / Eq. 1. Here every step is simulated:

1. a detector (params `model`, default the paper FCN; `train` with `max_epochs` capped
   by `sim.closed_loop.max_epochs`) is fitted on the simulated training attempts of
   stage `collect` (preprocessed in memory by the real `preempt.data.preprocess`);
2. `sim.closed_loop.reactive_episodes` episodes run under the reactive policy with that
   detector as the tree's classifier (`preempt.detect.online.OnlineDetector`): its first
   decision per attempt is recorded, never acted on, which gives the confusion matrix
   (TP, FN, TN, FP, NCS, NCF) and the timings MTS, MTF, MTN on independent attempts;
3. `sim.closed_loop.preemptive_episodes` episodes run under the preemptive policy: a Neg
   preempts the attempt and the episode restarts with new pose noise;
4. measured makespans (sum of attempt times, samples x `sim.sensor.sample_period_s`, to
   the first success) are set against Eq. 9 (reactive) and Eq. 1 (preemptive), printed
   and derived (`preempt.makespan.formulas`, `preempt.makespan.measured.eq1_prediction`),
   evaluated at the reactive episodes' own rates and times.
Episode seeds come from `sim.closed_loop.seed`, not the training data's.
"""

from __future__ import annotations

import copy
import logging
import tempfile
import time
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from scipy import stats

from preempt import io
from preempt.data.preprocess import Settings, build_store
from preempt.detect.confusion import Confusion
from preempt.makespan.formulas import PAPER_STEP_S, eq9_printed, reactive_array
from preempt.makespan.measured import eq1_prediction
from preempt.schema import ConfigError
from preempt.sim.collect import (
    SimAttempt,
    dataset_folders,
    plan_units,
    run_units,
    write_collection,
)
from preempt.sim.config import ClosedLoopConfig, SimConfig
from preempt.sim.detector import DetectorFactory
from preempt.training.fit import export, fit

__all__ = ["closed_loop", "detector_params", "episode_table", "predictions", "train_detector"]

log = logging.getLogger(__name__)


def detector_params(params: dict[str, Any], cl: ClosedLoopConfig) -> dict[str, Any]:
    """params with the closed loop's own `model` and `train` (epochs capped, no resume)."""
    if not cl.model or not cl.train:
        raise ConfigError(
            "params.yaml: sim.closed_loop.model and .train are missing; compose params.yaml "
            "from conf/ (`preempt compose_params`)"
        )
    train = copy.deepcopy(cl.train)
    budget = train["trainer"]["max_epochs"] or cl.max_epochs
    train["trainer"]["max_epochs"] = min(int(budget), int(cl.max_epochs))
    train["resume"] = False
    return {**params, "model": copy.deepcopy(cl.model), "train": train}


def train_detector(
    fit_params: dict[str, Any], raw: Path, out_dir: Path, progress: bool = False
) -> dict[str, Any]:
    """Fit the detector (`detector_params`) on raw/<training folder>; export model.pt."""
    settings = Settings.from_params(fit_params["data"])
    training = settings.experiments["training"]
    settings = replace(settings, experiments={"training": training}, workers=1)
    store = build_store(raw, settings)
    with tempfile.TemporaryDirectory(prefix="sim-closed-loop-") as work:
        metrics, lit = fit(fit_params, store, Path(work), live_dir=None, progress=progress)
    with io.atomic_dir(out_dir) as tmp:
        export(lit, fit_params, tmp)
    metrics["training_attempts"] = len(store.attempts)
    metrics["training_failure_rate"] = float(1.0 - store.attempts["success"].mean())
    return metrics


def episode_table(results: list[list[SimAttempt]], policy: str) -> pd.DataFrame:
    """One row per episode: attempts, preemptions, makespan (samples x 20 ms)."""
    return pd.DataFrame(
        {
            "policy": policy,
            "episode": [r[0].unit for r in results],
            "attempts": [len(r) for r in results],
            "preempted": [sum(a.outcome == "preempted" for a in r) for r in results],
            "succeeded": [r[-1].outcome == "success" for r in results],
            "makespan_s": [round(sum(a.duration_s for a in r), 6) for r in results],
        }
    )


def attempt_table(results: list[list[SimAttempt]], policy: str) -> pd.DataFrame:
    """One row per attempt: outcome, the first decision and its time, peak P(failure)."""
    rows = []
    for r in results:
        for a in r:
            p = a.frame["p_failure"].to_numpy(dtype=float)
            rows.append(
                {
                    "policy": policy,
                    "episode": a.unit,
                    "attempt": a.attempt,
                    "label": a.label,
                    "outcome": a.outcome,
                    "decision": a.decision or "",
                    "decision_time_s": a.decision_time_s,
                    "duration_s": round(a.duration_s, 6),
                    "peak_p_failure": float(np.nanmax(p)) if np.isfinite(p).any() else np.nan,
                }
            )
    return pd.DataFrame(rows)


def confusion(results: list[list[SimAttempt]]) -> Confusion:
    """The detector's confusion matrix and timings over the attempts of `results`."""
    flat = [a for r in results for a in r]
    code = np.array([{"Pos": 1, "Neg": -1}.get(a.decision or "", 0) for a in flat])
    # a decision on sample i is at (i + 1) x the sample period (the "samples" convention)
    t = np.array(
        [np.nan if a.decision_time_s is None else a.decision_time_s + a.period_s for a in flat]
    )
    return Confusion.from_decisions(
        np.array([a.label == 1 for a in flat]),
        code,
        t,
        np.array([a.duration_s for a in flat]),
    )


def predictions(reactive: Confusion) -> dict[str, Any]:
    """Eq. 9 and Eq. 1 (printed and derived) at the reactive episodes' measured values."""
    c = reactive.counts
    n = reactive.attempts
    p_s = (c["tp"] + c["fn"] + c["ncs"]) / n
    out: dict[str, Any] = {"p_success": p_s, "mts_s": reactive.mts_s, "mtf_s": reactive.mtf_s}
    if reactive.mts_s is not None and reactive.mtf_s is not None and p_s > 0:
        out["eq9_printed_s"] = float(eq9_printed(p_s, 1 - p_s, reactive.mts_s, reactive.mtf_s))
        out["eq9_derived_step1_s"] = float(
            reactive_array(p_s, reactive.mts_s, reactive.mtf_s, PAPER_STEP_S)
        )
        out["eq9_derived_step0_s"] = float(reactive_array(p_s, reactive.mts_s, reactive.mtf_s, 0.0))
    # no Neg decision at all: P_FN = P_TN = 0, so MTN's term vanishes (0 s stands in for it)
    out["eq1"] = eq1_prediction(reactive.eq1_args(mtn_if_no_neg_s=0.0))
    return out


def separability(results: list[list[SimAttempt]], levels: tuple[float, ...]) -> dict[str, Any]:
    """How high the detector's P(failure) got on each attempt, by true outcome.

    Why: a rule that never says Neg can mean a timid threshold or signals that do not
    tell the outcomes apart; the fraction of failures (successes) whose P(failure) ever
    exceeded each level shows which.
    """
    out: dict[str, Any] = {}
    for name, want in (("failures", 0), ("successes", 1)):
        peaks = []
        for a in (a for r in results for a in r if a.label == want):
            p = a.frame["p_failure"].to_numpy(dtype=float)
            peaks.append(float(np.nanmax(p)) if np.isfinite(p).any() else np.nan)
        x = np.array(peaks, dtype=float)
        seen = x[np.isfinite(x)]
        out[name] = {
            "attempts": int(x.size),
            "with_output": int(seen.size),
            "max_p_failure_median": float(np.median(seen)) if seen.size else None,
            "max_p_failure_max": float(seen.max()) if seen.size else None,
            "fraction_above": {
                f"{v:g}": float(np.mean(seen > v)) if seen.size else None for v in levels
            },
        }
    return out


def _stats(x: np.ndarray) -> dict[str, float]:
    return {
        "mean_s": float(np.mean(x)),
        "sd_s": float(np.std(x)),
        "median_s": float(np.median(x)),
        "sem_s": float(np.std(x, ddof=1) / np.sqrt(len(x))) if len(x) > 1 else 0.0,
    }


def _policy_metrics(
    reactive: list[list[SimAttempt]], preemptive: list[list[SimAttempt]], table: pd.DataFrame
) -> dict[str, Any]:
    """Both policies' makespans and confusion matrices, Eq. 9 / Eq. 1, saving, rank test."""
    conf_r = confusion(reactive)
    conf_p = confusion(preemptive)
    pred = predictions(conf_r)
    span_r = table.loc[table.policy == "reactive", "makespan_s"].to_numpy()
    span_p = table.loc[table.policy == "preemptive", "makespan_s"].to_numpy()
    kw = stats.kruskal(span_r, span_p) if len(set(span_r) | set(span_p)) > 1 else None
    return {
        "reactive": {
            "episodes": len(reactive),
            "makespan": _stats(span_r),
            "confusion": conf_r.as_dict(),
            "peak_p_failure": separability(reactive, (0.5, 0.7, 0.8, 0.9)),
        },
        "preemptive": {
            "episodes": len(preemptive),
            "makespan": _stats(span_p),
            "attempts": int(table.loc[table.policy == "preemptive", "attempts"].sum()),
            "preempted": int(table.loc[table.policy == "preemptive", "preempted"].sum()),
            "live_confusion": conf_p.as_dict(),
        },
        "predictions": pred,
        "saving_pct": float(100 * (1 - span_p.mean() / span_r.mean())),
        "kruskal_p": None if kw is None else float(kw.pvalue),
    }


def closed_loop(
    params: dict[str, Any],
    raw: Path,
    model_dir: Path,
    workers: int | None = None,
    progress: bool = True,
    preemptive_raw: Path | None = None,
) -> tuple[dict[str, Any], pd.DataFrame, pd.DataFrame, dict[str, float]]:
    """Train, run both policies, compare: (metrics, per-episode, per-attempt tables, the
    seconds for the timings record: never in the metrics, which are hashed).

    With `preemptive_raw`, the preemptive episodes are also written there in the
    dataset's layout (the simulated preemptive verification experiment of `-S
    dataset=sim`), exactly as `preempt collect --policy preemptive` with this detector,
    seed and count would write them.
    """
    cfg = SimConfig.from_mapping(params["sim"])
    cl = cfg.closed_loop
    n_workers = cl.workers if workers is None else workers
    t0 = time.perf_counter()
    fit_params = detector_params(params, cl)
    train_metrics = train_detector(fit_params, raw, model_dir, progress=False)
    t_train = time.perf_counter() - t0
    factory = DetectorFactory.from_params(model_dir / "model.pt", fit_params)
    units = plan_units(
        {
            "reactive": (cl.reactive_episodes, "reactive", True),
            "preemptive": (cl.preemptive_episodes, "preemptive", True),
        }
    )
    t1 = time.perf_counter()
    results = run_units(cfg, units, cl.seed, n_workers, factory, "closed loop", progress)
    t_run = time.perf_counter() - t1
    reactive = [r for r in results if r[0].experiment == "reactive"]
    preemptive = [r for r in results if r[0].experiment == "preemptive"]
    if preemptive_raw is not None:
        write_collection(
            preemptive_raw,
            preemptive,
            dataset_folders(params),
            seed=cl.seed,
            cfg=cfg,
            plan={"preemptive": (cl.preemptive_episodes, "preemptive", True)},
        )
    table = pd.concat(
        [episode_table(reactive, "reactive"), episode_table(preemptive, "preemptive")],
        ignore_index=True,
    )
    sim_seconds = float(sum(a.duration_s for r in results for a in r))
    metrics = {
        "detector": {
            "model": cl.model["name"],
            "train": {
                k: v
                for k, v in train_metrics.items()
                if not isinstance(v, list) and "wall" not in k
            },
        },
        **_policy_metrics(reactive, preemptive, table),
        "timing": {"simulated_s": sim_seconds, "workers": n_workers},
        "seeds": {"episodes": cl.seed, "training": params["seed"]},
    }
    attempts = pd.concat(
        [attempt_table(reactive, "reactive"), attempt_table(preemptive, "preemptive")],
        ignore_index=True,
    )
    seconds = {
        "total": time.perf_counter() - t0,
        "detector_fit": t_train,
        "episodes": t_run,
        "realtime_factor_per_worker": sim_seconds / max(t_run * n_workers, 1e-9),
    }
    return metrics, table, attempts, seconds
