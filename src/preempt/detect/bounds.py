"""Bounds on the preemptive makespan, Eq. 1 with the authors' detector, and intervals.

- Reactive bound (no predictor): Eq. 9, as printed, derived with the paper's unit step
  and in continuous time, beside the measured reactive makespan. With p_S, MTS and MTF
  from the same attempts the continuous form equals the measured mean exactly (total
  attempt time / episodes), so it is the same number under the same time convention.
- Oracle (always right, deciding at the first full window): every failure with a first
  window is stopped at that window's end (the earliest the paper's rule can say
  anything), every success runs to completion, nothing is cut wrongly. On the reactive
  attempts it needs no extra draws, so its replay is exact: the mean over episodes of
  their oracle costs.
- Eq. 1 with the authors' detector, from what it did in the preemptive experiment
  (`preempt.detect.recorded.reconstruct`): P_TP, P_FP, P_NCS, P_NCF and P_TN + P_FN
  (labels of preempted attempts are 0, so only the sum is known, and Eq. 1 needs only
  the sum: TN and FN both cost MTN and restart), MTN, MTS over the successes and MTF
  over the failures that were not preempted (FP + NCF): the durations of exactly the
  attempts those terms stand for under that detector. Its continuous form is then
  nearly an identity: (sum of non-preempted durations + sum of Neg times) / successes
  = the measured mean minus the few samples each preempted file runs on after its Neg.
- `intervals`: bootstrap percentile intervals of every prediction from the same
  resampled episodes (weights per attempt), vectorised over replicates.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pandas as pd

from preempt.detect.confusion import CELLS, cells
from preempt.detect.rule import NEG, NONE, POS
from preempt.makespan.formulas import (
    PAPER_STEP_S,
    eq1_printed,
    eq9_printed,
    preemptive_array,
    reactive_array,
)


def first_window_end_index(
    start_index: np.ndarray, n_samples: np.ndarray, window: int
) -> np.ndarray:
    """Last sample of each attempt's first full window; -1 without one (no contact, or
    fewer than `window` samples after the start)."""
    start = np.asarray(start_index, dtype=np.int64)
    end = start + window - 1
    ok = (start >= 0) & (end <= np.asarray(n_samples, dtype=np.int64) - 1)
    return np.where(ok, end, -1)


def oracle_costs(
    success: np.ndarray, first_window_end_s: np.ndarray, duration_s: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """(cost, ends) under the oracle: failures stop at their first window's end (NaN: no
    window, so they run to completion), successes run to completion and end the episode."""
    success = np.asarray(success, dtype=bool)
    t = np.asarray(first_window_end_s, dtype=np.float64)
    dur = np.asarray(duration_s, dtype=np.float64)
    stop = ~success & np.isfinite(t)
    return np.where(stop, np.minimum(t, dur), dur), success.copy()


def reactive_bound(p_s: float, mts_s: float, mtf_s: float) -> dict[str, float]:
    """Eq. 9 as printed and derived (unit step, continuous)."""
    return {
        "eq9_printed_s": float(eq9_printed(p_s, 1.0 - p_s, mts_s, mtf_s)),
        "eq9_derived_step1_s": float(reactive_array(p_s, mts_s, mtf_s, PAPER_STEP_S)),
        "eq9_derived_step0_s": float(reactive_array(p_s, mts_s, mtf_s, 0.0)),
    }


def recorded_cells(success: np.ndarray, code: np.ndarray) -> dict[str, np.ndarray]:
    """Indicator per Eq. 1 term of the authors' detector; Neg (TN + FN jointly) as "neg"."""
    s = np.asarray(success, dtype=bool)
    c = np.asarray(code)
    return {
        "tp": s & (c == POS),
        "ncs": s & (c == NONE),
        "fp": ~s & (c == POS),
        "ncf": ~s & (c == NONE),
        "neg": c == NEG,
    }


def _eq1_forms(
    r: dict[str, np.ndarray], mts: np.ndarray, mtf: np.ndarray, mtn: np.ndarray
) -> dict[str, np.ndarray]:
    """Eq. 1 printed, derived unit step and continuous; Neg rates go in as TN (FN = 0):
    with `apply_validity=False` both cost MTN and restart, so only their sum matters."""
    zero = np.zeros_like(r["tp"])
    args = (r["tp"], zero, r["neg"], r["fp"], r["ncs"], r["ncf"], mts, mtf, mtn)
    with np.errstate(divide="ignore", invalid="ignore"):
        return {
            "printed_s": eq1_printed(*args),
            "derived_step1_s": preemptive_array(*args, step_s=PAPER_STEP_S, apply_validity=False),
            "derived_step0_s": preemptive_array(*args, step_s=0.0, apply_validity=False),
        }


def _weighted_mean(w: np.ndarray, mask: np.ndarray, x: np.ndarray) -> np.ndarray:
    den = w @ mask.astype(np.float64)
    with np.errstate(divide="ignore", invalid="ignore"):
        return (w @ np.where(mask, x, 0.0)) / den


def authors_eq1_arrays(
    w: np.ndarray, success: np.ndarray, code: np.ndarray, decision_s: np.ndarray, dur_s: np.ndarray
) -> dict[str, np.ndarray]:
    """Eq. 1 with the authors' detector's statistics under attempt weights `w` (B, N)."""
    cells = recorded_cells(success, code)
    total = w.sum(axis=1)
    rates = {k: (w @ m.astype(np.float64)) / total for k, m in cells.items()}
    success = np.asarray(success, dtype=bool)
    mts = _weighted_mean(w, success, dur_s)
    mtf = _weighted_mean(w, cells["fp"] | cells["ncf"], dur_s)
    # no Neg at all: MTN's term vanishes (rate 0); 0 stands in for the undefined mean
    mtn = np.nan_to_num(_weighted_mean(w, cells["neg"], np.nan_to_num(decision_s)))
    mtf = np.nan_to_num(mtf)  # no non-preempted failure: its term vanishes too
    out = _eq1_forms(rates, mts, mtf, mtn)
    out["mts_s"], out["mtf_s"], out["mtn_s"] = mts, mtf, mtn
    return out


def authors_eq1(frame: pd.DataFrame, n_episodes: int) -> dict[str, Any]:
    """Eq. 1 with the authors' detector's reconstructed statistics (`reconstruct` table).

    Also: what the continuous form leaves out of the measured mean (the samples each
    preempted file runs on after its Neg), and the same rates with the reactive MTS /
    MTF are left to the caller (it has the reactive statistics).
    """
    s = frame["success"].to_numpy(bool)
    code = frame["code"].to_numpy()
    t = frame["decision_time_s"].to_numpy(float)
    dur = frame["duration_s"].to_numpy(float)
    w = np.ones((1, s.size))
    arr = authors_eq1_arrays(w, s, code, t, dur)
    cells = recorded_cells(s, code)
    neg = cells["neg"]
    after_s = float(np.sum(dur[neg] - t[neg]))
    counts = {k: int(v.sum()) for k, v in cells.items()}
    return {
        "counts": counts,
        "rates": {k: v / s.size for k, v in counts.items()},
        **{k: _finite(v[0]) for k, v in arr.items()},
        "measured_from_files_s": float(dur.sum() / n_episodes) if n_episodes else None,
        "post_decision_s_per_episode": after_s / n_episodes if n_episodes else None,
        "successes": int(s.sum()),
        "episodes": int(n_episodes),
    }


def ours_arrays(
    w: np.ndarray, success: np.ndarray, code: np.ndarray, decision_s: np.ndarray, dur_s: np.ndarray
) -> dict[str, np.ndarray]:
    """Eq. 9 (each form) and Eq. 1 (each form, our detector) under attempt weights `w`."""
    s = np.asarray(success, dtype=bool)
    cell = cells(s, code)
    total = w.sum(axis=1)
    r = {k: (w @ (cell == k).astype(np.float64)) / total for k in CELLS}
    p_s = (w @ s.astype(np.float64)) / total
    mts = _weighted_mean(w, s, dur_s)
    mtf = _weighted_mean(w, ~s, dur_s)
    mtn = np.nan_to_num(_weighted_mean(w, np.asarray(code) == NEG, np.nan_to_num(decision_s)))
    args = (r["tp"], r["fn"], r["tn"], r["fp"], r["ncs"], r["ncf"], mts, mtf, mtn)
    with np.errstate(divide="ignore", invalid="ignore"):
        return {
            "eq9_printed_s": eq9_printed(p_s, 1.0 - p_s, mts, mtf),
            "eq9_derived_step1_s": reactive_array(p_s, mts, mtf, PAPER_STEP_S),
            "eq9_derived_step0_s": reactive_array(p_s, mts, mtf, 0.0),
            "eq1_printed_s": eq1_printed(*args),
            "eq1_derived_step1_s": preemptive_array(
                *args, step_s=PAPER_STEP_S, apply_validity=False
            ),
            "eq1_derived_step0_s": preemptive_array(*args, step_s=0.0, apply_validity=False),
        }


def episode_ratio(w: np.ndarray, cost_s: np.ndarray, ends: np.ndarray) -> np.ndarray:
    """sum(cost) / |ending attempts| per replicate: the exact replay mean (no tails)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        return (w @ cost_s) / (w @ ends.astype(np.float64))


def interval(draws: np.ndarray, confidence: float) -> list[float | None]:
    """Two-sided percentile interval of finite draws ([None, None] without any)."""
    d = np.asarray(draws, dtype=np.float64)
    d = d[np.isfinite(d)]
    if d.size == 0:
        return [None, None]
    alpha = (1.0 - confidence) / 2.0
    lo, hi = np.quantile(d, [alpha, 1.0 - alpha])
    return [float(lo), float(hi)]


def _finite(x: Any) -> float | None:
    x = float(x)
    return x if np.isfinite(x) else None


def _with_ci(values: np.ndarray, draws: np.ndarray, confidence: float) -> dict[str, Any]:
    return {"value": _finite(values), "ci_s": interval(draws, confidence)}


def model_vs_experiment(
    held: pd.DataFrame,
    recorded: pd.DataFrame,
    measured: dict[str, Any],
    replay_cfg: dict[str, Any],
    seed: int,
) -> dict[str, Any]:
    """Every prediction against the measured makespans, with bootstrap intervals.

    `held`: our decisions on the reactive attempts, ordered by `replay.order_by_episode`
    and with column `first_window_end_s` (NaN: no first window); `recorded`: the authors'
    reconstructed decisions on the preemptive attempts, ordered the same way; `measured`:
    experiment_stats' means and intervals (may be empty). Intervals: percentile, over
    `replay_cfg["replicates"]` resamples of episodes (reactive and preemptive resampled
    independently; replicate b of one pairs with replicate b of the other).
    """
    from preempt.detect import replay

    episodes = int(replay_cfg["episodes"])
    replicates = int(replay_cfg["replicates"])
    confidence = float(replay_cfg["confidence"])
    ss = np.random.SeedSequence([int(seed), 5])
    rng_picks, rng_structure, rng_resampled, rng_rec = (
        np.random.default_rng(child) for child in ss.spawn(4)
    )

    ours = replay.from_frame(held)
    n_ep = ours.n_episodes
    picks = rng_picks.integers(0, n_ep, size=(replicates, n_ep))
    w = replay.episode_weights(ours.episode, picks)
    one = np.ones((1, ours.episode.size))
    s = held["success"].to_numpy(bool)
    code = held["code"].to_numpy()
    t = held["decision_time_s"].to_numpy(float)
    dur = held["duration_s"].to_numpy(float)

    point = ours_arrays(one, s, code, t, dur)
    draws = ours_arrays(w, s, code, t, dur)
    pred = {k: _with_ci(point[k][0], draws[k], confidence) for k in point}

    structure = replay.replay_structure(
        ours, episodes, replicates, rng_structure, confidence, picks=picks
    )
    resampled = replay.replay_resampled(ours, episodes, replicates, rng_resampled, confidence)
    ratio_draws = episode_ratio(w, ours.cost_s, ours.ends)
    n_end = int(ours.ends.sum())
    step_extra = ours.cost_s.size / n_end * PAPER_STEP_S

    o_cost, o_ends = oracle_costs(s, held["first_window_end_s"].to_numpy(float), dur)
    oracle = replay.EpisodeAttempts(ours.episode, o_cost, o_ends, np.zeros_like(o_ends))
    oracle_s = replay.expected_structure(oracle)
    oracle_draws = episode_ratio(w, o_cost, o_ends)
    reactive_s = float(dur.sum() / n_ep)  # nothing preempted: the measured reactive mean

    rec_ep = int(recorded["episode"].max()) + 1 if len(recorded) else 0
    rs = recorded["success"].to_numpy(bool)
    rcode = recorded["code"].to_numpy()
    rt = recorded["decision_time_s"].to_numpy(float)
    rdur = recorded["duration_s"].to_numpy(float)
    authors = authors_eq1(recorded, rec_ep)
    authors_ci: dict[str, Any] = {}
    reactive_times: dict[str, Any] = {}
    if rec_ep:
        rpicks = rng_rec.integers(0, rec_ep, size=(replicates, rec_ep))
        rw = replay.episode_weights(recorded["episode"].to_numpy(np.int64), rpicks)
        adraws = authors_eq1_arrays(rw, rs, rcode, rt, rdur)
        authors_ci = {
            k: interval(adraws[k], confidence)
            for k in ("printed_s", "derived_step1_s", "derived_step0_s")
        }
        # the same rates and MTN with the reactive attempts' MTS / MTF (a transfer)
        cells = recorded_cells(rs, rcode)
        rates_p = {k: np.array([float(v.mean())]) for k, v in cells.items()}
        rates_b = {k: (rw @ v.astype(np.float64)) / rw.sum(axis=1) for k, v in cells.items()}
        mtn_p = np.array([authors["mtn_s"] or 0.0])
        tp = _eq1_forms(
            rates_p, _weighted_mean(one, s, dur), np.nan_to_num(_weighted_mean(one, ~s, dur)), mtn_p
        )
        tb = _eq1_forms(
            rates_b,
            _weighted_mean(w, s, dur),
            np.nan_to_num(_weighted_mean(w, ~s, dur)),
            adraws["mtn_s"],
        )
        reactive_times = {k: _with_ci(tp[k][0], tb[k], confidence) for k in tp}

    return {
        "conventions": (
            "continuous time (sum of attempt times) unless a key says step1 (the paper's "
            "1 s per attempt); times from each attempt's first sample"
        ),
        "bootstrap": {
            "replicates": replicates,
            "episodes_per_replicate": episodes,
            "confidence": confidence,
            "unit": "episodes (reactive and preemptive resampled independently)",
            "seed": int(seed),
        },
        "measured": measured,
        "measured_reactive_from_attempts_s": reactive_s,
        "eq9": {k.removeprefix("eq9_"): v for k, v in pred.items() if k.startswith("eq9_")},
        "eq1_ours": {k.removeprefix("eq1_"): v for k, v in pred.items() if k.startswith("eq1_")},
        "replay": {
            "chosen": "structure",
            "structure": structure.as_dict(),
            "resampled": resampled.as_dict(),
            "expected_step1_s": structure.expected_s + step_extra,
            "exact_ratio_ci_s": interval(ratio_draws, confidence),
            "attempts_per_episode": ours.cost_s.size / n_end,
            "cut_successes": int(ours.cut_success.sum()),
        },
        "oracle": {
            "value": oracle_s,
            "ci_s": interval(oracle_draws, confidence),
            "step1_s": oracle_s + ours.cost_s.size / int(o_ends.sum()) * PAPER_STEP_S,
            "failures_stopped": int((~s & np.isfinite(held["first_window_end_s"])).sum()),
            "failures_without_window": int((~s & ~np.isfinite(held["first_window_end_s"])).sum()),
        },
        "eq1_authors": {
            **authors,
            "ci_s": authors_ci,
            "with_reactive_mts_mtf": reactive_times,
        },
        "bounds": {
            "reactive_s": reactive_s,
            "oracle_s": oracle_s,
            "ours_paper_rule_s": structure.expected_s,
            "authors_measured_s": measured.get("preemptive_s"),
            "authors_eq1_s": authors.get("derived_step0_s"),
            "reactive_step1_s": _finite(point["eq9_derived_step1_s"][0]),
            "oracle_step1_s": oracle_s + ours.cost_s.size / int(o_ends.sum()) * PAPER_STEP_S,
            "ours_paper_rule_step1_s": structure.expected_s + step_extra,
            "time": "continuous (sum of attempt times, the measured makespan's convention); "
            "*_step1_s add the paper's 1 s per attempt",
        },
    }
