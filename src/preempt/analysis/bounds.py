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

from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from preempt.analysis import replay
from preempt.detect.confusion import CELLS, cells
from preempt.detect.rule import NEG, NONE, POS
from preempt.makespan.formulas import PAPER_STEP_S
from preempt.makespan.measured import Eq1Args, eq1_args, eq1_forms, eq9_forms

#: Eq. 1's forms that the bounds report (`preempt.makespan.measured.EQ1_FORMS`)
FORMS = ("printed", "derived_step1", "derived_step0")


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
    return {f"eq9_{k}_s": float(v) for k, v in eq9_forms(p_s, mts_s, mtf_s).items()}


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


def _recorded_args(
    r: dict[str, np.ndarray], mts: np.ndarray, mtf: np.ndarray, mtn: np.ndarray
) -> Eq1Args:
    """Eq. 1's arguments for the authors' detector: Neg rates go in as TN (FN = 0): with
    `apply_validity=False` both cost MTN and restart, so only their sum matters. MTN is
    NaN where there was no Neg (its term vanishes: 0 stands in)."""
    rates = {**r, "fn": np.zeros_like(r["tp"]), "tn": r["neg"]}
    return eq1_args(rates, mts, mtf, mtn, mtn_if_no_neg_s=0.0)


def _eq1_forms(args: Eq1Args) -> dict[str, np.ndarray]:
    """Eq. 1 printed, derived unit step and continuous (keys `printed_s`, ...)."""
    return {f"{k}_s": v for k, v in eq1_forms(args, FORMS).items()}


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
    mtf = np.nan_to_num(mtf)  # no non-preempted failure: its term vanishes
    mtn = _weighted_mean(w, cells["neg"], np.nan_to_num(decision_s))  # NaN: no Neg
    args = _recorded_args(rates, mts, mtf, mtn)
    out = _eq1_forms(args)
    out["mts_s"], out["mtf_s"], out["mtn_s"] = mts, mtf, np.asarray(args.mtn_s)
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
    mtn = _weighted_mean(w, np.asarray(code) == NEG, np.nan_to_num(decision_s))  # NaN: no Neg
    args = eq1_args(r, mts, mtf, mtn, mtn_if_no_neg_s=0.0)
    return {
        **{f"eq9_{k}_s": v for k, v in eq9_forms(p_s, mts, mtf).items()},
        **{f"eq1_{k}": v for k, v in _eq1_forms(args).items()},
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


@dataclass(frozen=True)
class _Bootstrap:
    """The resampling of one call: settings, the reactive episodes' weights (B, N) and
    the attempt columns of our decisions on them."""

    episodes: int
    replicates: int
    confidence: float
    w: np.ndarray
    one: np.ndarray
    success: np.ndarray
    duration_s: np.ndarray


def _columns(frame: pd.DataFrame) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(success, code, decision_time_s, duration_s) of a decisions table."""
    return (
        frame["success"].to_numpy(bool),
        frame["code"].to_numpy(),
        frame["decision_time_s"].to_numpy(float),
        frame["duration_s"].to_numpy(float),
    )


def _replays(
    ours: replay.EpisodeAttempts,
    boot: _Bootstrap,
    picks: np.ndarray,
    rng_structure: np.random.Generator,
    rng_resampled: np.random.Generator,
) -> tuple[dict[str, Any], float, float]:
    """Key `replay`, the structure replay's exact mean and its unit-step extra (s)."""
    structure = replay.replay_structure(
        ours, boot.episodes, boot.replicates, rng_structure, boot.confidence, picks=picks
    )
    resampled = replay.replay_resampled(
        ours, boot.episodes, boot.replicates, rng_resampled, boot.confidence
    )
    n_end = int(ours.ends.sum())
    step_extra = ours.cost_s.size / n_end * PAPER_STEP_S
    ratio_draws = episode_ratio(boot.w, ours.cost_s, ours.ends)
    out = {
        "chosen": "structure",
        "structure": structure.as_dict(),
        "resampled": resampled.as_dict(),
        "expected_step1_s": structure.expected_s + step_extra,
        "exact_ratio_ci_s": interval(ratio_draws, boot.confidence),
        "attempts_per_episode": ours.cost_s.size / n_end,
        "cut_successes": int(ours.cut_success.sum()),
    }
    return out, structure.expected_s, step_extra


def _oracle(held: pd.DataFrame, ours: replay.EpisodeAttempts, boot: _Bootstrap) -> dict[str, Any]:
    """Key `oracle`: failures stopped at their first window's end, with its interval."""
    s, first = boot.success, held["first_window_end_s"].to_numpy(float)
    o_cost, o_ends = oracle_costs(s, first, boot.duration_s)
    oracle = replay.EpisodeAttempts(ours.episode, o_cost, o_ends, np.zeros_like(o_ends))
    oracle_s = replay.expected_structure(oracle)
    return {
        "value": oracle_s,
        "ci_s": interval(episode_ratio(boot.w, o_cost, o_ends), boot.confidence),
        "step1_s": oracle_s + ours.cost_s.size / int(o_ends.sum()) * PAPER_STEP_S,
        "failures_stopped": int((~s & np.isfinite(held["first_window_end_s"])).sum()),
        "failures_without_window": int((~s & ~np.isfinite(held["first_window_end_s"])).sum()),
    }


def _authors(
    recorded: pd.DataFrame, boot: _Bootstrap, rng_rec: np.random.Generator
) -> dict[str, Any]:
    """Key `eq1_authors`: Eq. 1 with the authors' detector, its intervals, and the same
    rates and MTN with the reactive attempts' MTS / MTF (a transfer)."""
    rec_ep = int(recorded["episode"].max()) + 1 if len(recorded) else 0
    rs, rcode, rt, rdur = _columns(recorded)
    authors = authors_eq1(recorded, rec_ep)
    authors_ci: dict[str, Any] = {}
    reactive_times: dict[str, Any] = {}
    if rec_ep:
        rpicks = rng_rec.integers(0, rec_ep, size=(boot.replicates, rec_ep))
        rw = replay.episode_weights(recorded["episode"].to_numpy(np.int64), rpicks)
        adraws = authors_eq1_arrays(rw, rs, rcode, rt, rdur)
        authors_ci = {
            k: interval(adraws[k], boot.confidence)
            for k in ("printed_s", "derived_step1_s", "derived_step0_s")
        }
        cells = recorded_cells(rs, rcode)
        rates_p = {k: np.array([float(v.mean())]) for k, v in cells.items()}
        rates_b = {k: (rw @ v.astype(np.float64)) / rw.sum(axis=1) for k, v in cells.items()}
        s, dur = boot.success, boot.duration_s
        point = _recorded_args(
            rates_p,
            _weighted_mean(boot.one, s, dur),
            np.nan_to_num(_weighted_mean(boot.one, ~s, dur)),
            np.array([authors["mtn_s"]], dtype=np.float64),
        )
        draws = _recorded_args(
            rates_b,
            _weighted_mean(boot.w, s, dur),
            np.nan_to_num(_weighted_mean(boot.w, ~s, dur)),
            adraws["mtn_s"],
        )
        tp, tb = _eq1_forms(point), _eq1_forms(draws)
        reactive_times = {k: _with_ci(tp[k][0], tb[k], boot.confidence) for k in tp}
    return {**authors, "ci_s": authors_ci, "with_reactive_mts_mtf": reactive_times}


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
    replicates = int(replay_cfg["replicates"])
    ss = np.random.SeedSequence([int(seed), 5])
    rng_picks, rng_structure, rng_resampled, rng_rec = (
        np.random.default_rng(child) for child in ss.spawn(4)
    )
    ours = replay.from_frame(held)
    n_ep = ours.n_episodes
    picks = rng_picks.integers(0, n_ep, size=(replicates, n_ep))
    s, code, t, dur = _columns(held)
    boot = _Bootstrap(
        episodes=int(replay_cfg["episodes"]),
        replicates=replicates,
        confidence=float(replay_cfg["confidence"]),
        w=replay.episode_weights(ours.episode, picks),
        one=np.ones((1, ours.episode.size)),
        success=s,
        duration_s=dur,
    )
    point = ours_arrays(boot.one, s, code, t, dur)
    draws = ours_arrays(boot.w, s, code, t, dur)
    pred = {k: _with_ci(point[k][0], draws[k], boot.confidence) for k in point}
    replayed, ours_s, step_extra = _replays(ours, boot, picks, rng_structure, rng_resampled)
    oracle = _oracle(held, ours, boot)
    authors = _authors(recorded, boot, rng_rec)
    reactive_s = float(dur.sum() / n_ep)  # nothing preempted: the measured reactive mean
    return {
        "conventions": (
            "continuous time (sum of attempt times) unless a key says step1 (the paper's "
            "1 s per attempt); times from each attempt's first sample"
        ),
        "bootstrap": {
            "replicates": replicates,
            "episodes_per_replicate": boot.episodes,
            "confidence": boot.confidence,
            "unit": "episodes (reactive and preemptive resampled independently)",
            "seed": int(seed),
        },
        "measured": measured,
        "measured_reactive_from_attempts_s": reactive_s,
        "eq9": {k.removeprefix("eq9_"): v for k, v in pred.items() if k.startswith("eq9_")},
        "eq1_ours": {k.removeprefix("eq1_"): v for k, v in pred.items() if k.startswith("eq1_")},
        "replay": replayed,
        "oracle": oracle,
        "eq1_authors": authors,
        "bounds": {
            "reactive_s": reactive_s,
            "oracle_s": oracle["value"],
            "ours_paper_rule_s": ours_s,
            "authors_measured_s": measured.get("preemptive_s"),
            "authors_eq1_s": authors.get("derived_step0_s"),
            "reactive_step1_s": _finite(point["eq9_derived_step1_s"][0]),
            "oracle_step1_s": oracle["step1_s"],
            "ours_paper_rule_step1_s": ours_s + step_extra,
            "time": "continuous (sum of attempt times, the measured makespan's convention); "
            "*_step1_s add the paper's 1 s per attempt",
        },
    }
