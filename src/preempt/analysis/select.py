"""Makespan-optimal decision rule: threshold and start offset chosen by cross-validation.

The paper fixes the rule (confidence > 0.90 from the first full window). Here the rule
is a free choice judged by what it is for: the preemptive makespan that Eq. 1 (derived
chain, unit step, `apply_validity=False`: the form of the results row
`eq1_predicted_preemptive_s`) predicts from the rule's confusion matrix and timings.
Two knobs: the threshold θ and a start offset δ (samples after the rule's start; the
window length is fixed by the network's input).

Everything runs on probability traces computed once (`Traces`: one row per stride-1
window, concatenated over attempts), so a whole grid costs one pass per δ:
- `crossing_grid`: every attempt's first crossing for every (δ, θ) without a Python loop
  over steps or thresholds. Per step the rule reduces to a confidence c = max(P_S, P_F)
  (an exact tie or NaN never decides: c = -1) with the class of the larger; the first
  step where c crosses θ is where the running maximum of c does. Within an attempt the
  running maximum rises, so across attempts it rises too once attempt j's values are
  lifted by j x (number of distinct c), done on integer ranks of c so it is exact; one
  `searchsorted` then answers all (attempt, θ) pairs. δ masks the first δ steps.
- `grid_makespan`: Eq. 1 for every grid cell at once (counts and mean times as sums
  over attempts, any subset of attempts by a weight mask).
- `cross_validate`: K seeded, outcome-stratified folds of the attempts; per fold the rule
  minimising the makespan on the other K-1 folds decides the held-out fold's attempts;
  the CV estimate is Eq. 1 on those pooled out-of-fold decisions (per-fold values too,
  though a fold of ~10 attempts makes a noisy Eq. 1 on its own). The final rule is the
  minimiser on all attempts.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from preempt.data.index import cv_folds, ranges
from preempt.detect.rule import NEG, NONE, POS
from preempt.makespan.measured import eq1_args, eq1_forms

#: grid cells whose Eq. 1 is undefined (no success would ever end the episode) get this
INFEASIBLE = np.inf


@dataclass(frozen=True)
class Traces:
    """Probability traces of a set of attempts and what Eq. 1 needs of each.

    probs (M, 2) [P(success), P(failure)] and step_time_s (M,): per window, its
    probabilities and the time (s from the attempt's first sample) at which its
    decision would be taken; offsets (n + 1,): attempt j owns rows offsets[j]:offsets[j+1];
    success (n,) and duration_s (n,): each attempt's outcome and duration.
    """

    probs: np.ndarray
    step_time_s: np.ndarray
    offsets: np.ndarray
    success: np.ndarray
    duration_s: np.ndarray
    attempt_ids: np.ndarray

    def __post_init__(self) -> None:
        n = self.success.shape[0]
        m = self.probs.shape[0]
        if self.offsets.shape != (n + 1,) or self.offsets[0] != 0 or self.offsets[-1] != m:
            raise ValueError(
                "offsets must rise from 0 to the number of trace rows, one per attempt"
            )
        if self.step_time_s.shape != (m,) or self.duration_s.shape != (n,):
            raise ValueError("one step time per trace row and one duration per attempt")
        if self.attempt_ids.shape != (n,):
            raise ValueError("one attempt id per attempt")

    @property
    def n(self) -> int:
        return int(self.success.shape[0])

    @property
    def lengths(self) -> np.ndarray:
        return np.diff(self.offsets)

    def subset(self, index: np.ndarray) -> Traces:
        """The attempts `index` (in that order)."""
        index = np.asarray(index, dtype=np.int64)
        lengths = self.lengths[index]
        rows = ranges(self.offsets[index], lengths)
        return Traces(
            probs=self.probs[rows],
            step_time_s=self.step_time_s[rows],
            offsets=np.concatenate([[0], np.cumsum(lengths)]).astype(np.int64),
            success=self.success[index],
            duration_s=self.duration_s[index],
            attempt_ids=self.attempt_ids[index],
        )


def confidence(probs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(c, class code) per step: c = the larger probability, -1 where the two tie or a
    value is NaN (no decision possible); code POS where P(success) is the larger.

    For every threshold this is the rule of `preempt.detect.rule.crossing_codes`: a step
    decides iff c crosses θ, for the class of the larger probability.
    """
    p = np.asarray(probs, dtype=np.float64)
    ps, pf = p[:, 0], p[:, 1]
    with np.errstate(invalid="ignore"):
        valid = ~(np.isnan(ps) | np.isnan(pf)) & (ps != pf)
        c = np.where(valid, np.maximum(ps, pf), -1.0)
        code = np.where(ps > pf, POS, NEG).astype(np.int8)
    return c, code


@dataclass(frozen=True)
class Grid:
    """First crossings for every (start offset, threshold, attempt): step -1 = none."""

    thresholds: np.ndarray  # (T,)
    start_offsets: np.ndarray  # (D,) samples
    step: np.ndarray  # (D, T, n) trace step of the decision, -1 none
    code: np.ndarray  # (D, T, n) POS / NEG / NONE
    time_s: np.ndarray  # (D, T, n) decision time, NaN none


def crossing_grid(
    traces: Traces,
    thresholds: np.ndarray,
    start_offsets: np.ndarray,
    inclusive: bool = False,
) -> Grid:
    """Every attempt's first decision under every (δ, θ): one pass per δ (see module doc)."""
    thr = np.asarray(thresholds, dtype=np.float64).reshape(-1)
    offs = np.asarray(start_offsets, dtype=np.int64).reshape(-1)
    if (offs < 0).any():
        raise ValueError("start offsets must be >= 0 samples")
    n, lengths = traces.n, traces.lengths
    c, cls = confidence(traces.probs)
    values = np.unique(np.concatenate([c, [-1.0]]))  # sorted; -1 (never decides) is rank 0
    rank = np.searchsorted(values, c).astype(np.int64)
    u = np.int64(values.size)
    # rank bound per threshold: step decides iff rank > r_gt (">") or rank >= r_ge (">=")
    if inclusive:
        bound, side = np.searchsorted(values, thr, side="left"), "left"
    else:
        bound, side = np.searchsorted(values, thr, side="right") - 1, "right"
    seg = np.repeat(np.arange(n, dtype=np.int64), lengths)
    local = np.arange(seg.size, dtype=np.int64) - traces.offsets[:-1][seg]
    lift = seg * u
    queries = (np.arange(n, dtype=np.int64)[None, :] * u + bound[:, None]).ravel()  # (T*n,)
    starts = np.tile(traces.offsets[:-1], thr.size)
    lens = np.tile(lengths, thr.size)
    step = np.full((offs.size, thr.size, n), -1, dtype=np.int64)
    for d, delta in enumerate(offs):  # a handful of offsets; everything else vectorised
        key = np.where(local >= delta, rank, 0) + lift
        running = np.maximum.accumulate(key) if key.size else key
        count = np.searchsorted(running, queries, side=side) - starts  # steps not crossing
        step[d] = np.where(count < lens, count, -1).reshape(thr.size, n)
    decided = step >= 0
    rows = traces.offsets[:-1][None, None, :] + np.where(decided, step, 0)
    safe = np.minimum(rows, max(traces.probs.shape[0] - 1, 0))
    code = np.where(decided, cls[safe] if cls.size else NONE, NONE).astype(np.int8)
    time_s = np.where(decided, traces.step_time_s[safe] if cls.size else np.nan, np.nan)
    return Grid(thr, offs, step, code, time_s)


def grid_makespan(
    grid_code: np.ndarray,
    grid_time: np.ndarray,
    success: np.ndarray,
    duration_s: np.ndarray,
    weight: np.ndarray | None = None,
) -> np.ndarray:
    """Eq. 1 (derived chain, unit step, `apply_validity=False`) for every cell (..., n) -> (...).

    `weight` (n,) in {0, 1} selects attempts (a fold); P_X = count / selected attempts,
    MTS / MTF = mean duration of the selected successes / failures (MTF 0 without a
    failure: its term vanishes), MTN = mean Neg time (0 where there is no Neg: its term
    vanishes). Cells where no selected success is Pos or non-classified
    (P_TP + P_NCS = 0) are `INFEASIBLE`.
    """
    s = np.asarray(success, dtype=bool)
    w = np.ones(s.shape) if weight is None else np.asarray(weight, dtype=np.float64)
    total = w.sum()
    pos, neg, none = grid_code == POS, grid_code == NEG, grid_code == NONE
    rate = {
        "tp": (pos & s) @ w / total,
        "fn": (neg & s) @ w / total,
        "tn": (neg & ~s) @ w / total,
        "fp": (pos & ~s) @ w / total,
        "ncs": (none & s) @ w / total,
        "ncf": (none & ~s) @ w / total,
    }
    dur = np.asarray(duration_s, dtype=np.float64)
    ws, wf = w * s, w * ~s
    mts = float(dur @ ws / ws.sum()) if ws.sum() else np.nan
    mtf = float(dur @ wf / wf.sum()) if wf.sum() else 0.0
    n_neg = neg @ w
    t_neg = np.where(neg, np.nan_to_num(grid_time), 0.0) @ w
    with np.errstate(divide="ignore", invalid="ignore"):
        mtn = t_neg / n_neg  # NaN where no Neg
    args = eq1_args(rate, mts, mtf, mtn, mtn_if_no_neg_s=0.0)
    value = eq1_forms(args, ["derived_step1"])["derived_step1"]
    return np.where((rate["tp"] + rate["ncs"] > 0) & np.isfinite(value), value, INFEASIBLE)


def argmin_cell(values: np.ndarray) -> tuple[int, int]:
    """(δ index, θ index) of the smallest makespan; ties go to the earliest cell
    (smallest offset, then smallest threshold), so the choice is deterministic."""
    flat = int(np.argmin(values))
    d, t = np.unravel_index(flat, values.shape)
    return int(d), int(t)


@dataclass(frozen=True)
class Selection:
    """A chosen rule and how it was judged."""

    threshold: float
    start_offset_samples: int
    makespan_s: float  # Eq. 1 on all the selection attempts (in-sample for the rule)
    cv_makespan_s: float | None  # pooled out-of-fold Eq. 1 (the honest estimate)
    fold_makespans_s: list[float | None]
    fold_rules: list[dict[str, float]]
    surface_s: np.ndarray  # (D, T) Eq. 1 on all attempts

    def as_dict(self) -> dict[str, Any]:
        return {
            "threshold": self.threshold,
            "start_offset_samples": self.start_offset_samples,
            "makespan_s": _finite(self.makespan_s),
            "cv_makespan_s": self.cv_makespan_s,
            "fold_makespans_s": self.fold_makespans_s,
            "fold_rules": self.fold_rules,
        }


def _finite(x: float) -> float | None:
    return float(x) if np.isfinite(x) else None


def cross_validate(
    grid: Grid,
    success: np.ndarray,
    duration_s: np.ndarray,
    folds: int,
    seed: int,
) -> Selection:
    """K-fold choice of (δ, θ); the final rule is chosen on all attempts (module doc)."""
    s = np.asarray(success, dtype=bool)
    return cross_validate_on(grid, s, duration_s, cv_folds(s, folds, seed), folds)[0]


def cross_validate_on(
    grid: Grid, success: np.ndarray, duration_s: np.ndarray, fold: np.ndarray, folds: int
) -> tuple[Selection, np.ndarray, np.ndarray]:
    """`cross_validate` on given folds (`fold[i]` in [0, folds): attempt i's), with each
    attempt's out-of-fold decision (code, time): the rule chosen without its fold's."""
    s = np.asarray(success, dtype=bool)
    n = s.size
    oof_code = np.zeros(n, dtype=np.int8)
    oof_time = np.full(n, np.nan)
    fold_values: list[float | None] = []
    fold_rules: list[dict[str, float]] = []
    for f in range(folds):
        held = fold == f
        surface = grid_makespan(grid.code, grid.time_s, s, duration_s, (~held).astype(float))
        d, t = argmin_cell(surface)
        oof_code[held] = grid.code[d, t, held]
        oof_time[held] = grid.time_s[d, t, held]
        fold_rules.append(
            {
                "threshold": float(grid.thresholds[t]),
                "start_offset_samples": int(grid.start_offsets[d]),
            }
        )
        on_fold = grid_makespan(
            grid.code[d, t][None],
            grid.time_s[d, t][None],
            s,
            duration_s,
            held.astype(float),
        )[0]
        fold_values.append(_finite(on_fold))
    cv = grid_makespan(oof_code[None], oof_time[None], s, duration_s)[0]
    surface = grid_makespan(grid.code, grid.time_s, s, duration_s)
    d, t = argmin_cell(surface)
    selection = Selection(
        threshold=float(grid.thresholds[t]),
        start_offset_samples=int(grid.start_offsets[d]),
        makespan_s=float(surface[d, t]),
        cv_makespan_s=_finite(cv),
        fold_makespans_s=fold_values,
        fold_rules=fold_rules,
        surface_s=surface,
    )
    return selection, oof_code, oof_time


def threshold_grid(spec: dict[str, Any]) -> np.ndarray:
    """Thresholds from params `zoo.selection.thresholds` ({start, stop, step, extra})."""
    start, stop, step = (float(spec[k]) for k in ("start", "stop", "step"))
    if not 0 < start <= stop <= 1 or step <= 0:
        raise ValueError("zoo.selection.thresholds: need 0 < start <= stop <= 1 and step > 0")
    base = np.arange(start, stop + step / 2, step)
    values = np.concatenate([base, np.asarray(spec["extra"], dtype=np.float64)])
    values = np.unique(np.round(values, 6))
    if (values <= 0).any() or (values > 1).any():
        raise ValueError("zoo.selection.thresholds: every threshold must lie in (0, 1]")
    return values
