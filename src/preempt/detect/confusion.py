"""Confusion bookkeeping: per-attempt decisions -> the paper's six outcomes and mean times.

Every attempt lands in exactly one cell (the paper's definitions, Results):
TP true success predicted Pos, FN true success predicted Neg, TN true failure predicted
Neg, FP true failure predicted Pos, NCS / NCF a success / failure without a decision
before it ended. P_X = count of X / attempts ("the count of event X over the total
number of attempts"): joint probabilities that sum to 1, as Eq. 1 takes them.

Times, all measured from the attempt's first sample, under one convention
(`stats.time_source`, the experiment_stats stage's; see `preempt.data.episodes`):
- "samples": sample i ends at (i + 1) x sample period, an attempt lasts n x period;
- "timestamps": sample i is at t[i] (s since the first sample), an attempt lasts t[n-1].
Either way a decision on an attempt's last sample happens at its duration.
- MTS: mean duration of the true successes (TP + FN + NCS), MTF: of the true failures
  (TN + FP + NCF): what the attempts took when nothing preempted them (reactive data),
  the same numbers as experiment_stats' mts_s / mtf_s;
- MTN: mean time of the Neg decision, over TN and FN; MTP: of the Pos decision, over TP
  and FP; `mtn_tn_s` / `mtn_fn_s` split MTN by outcome.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd

from preempt.columns import OUTCOMES as CELLS
from preempt.data.episodes import attempt_durations
from preempt.data.store import Store
from preempt.detect.rule import NEG, NONE, POS
from preempt.makespan.measured import Eq1Args, eq1_args


def sample_times(
    store: Store,
    attempt_ids: np.ndarray,
    index: np.ndarray,
    time_source: str = "samples",
    sample_period_s: float = 0.02,
) -> np.ndarray:
    """Time (s from each attempt's first sample) of sample `index` of each attempt; NaN
    where index < 0 (no decision)."""
    ids = np.asarray(attempt_ids, dtype=np.int64)
    index = np.asarray(index, dtype=np.int64)
    ok = index >= 0
    if (index >= store.attempts["n_samples"].to_numpy()[ids]).any():
        raise ValueError("a sample index lies past its attempt's last sample")
    out = np.full(ids.shape, np.nan)
    if time_source == "samples":
        out[ok] = (index[ok] + 1) * sample_period_s
    elif time_source == "timestamps":
        out[ok] = store.t[store.offsets[ids[ok]] + index[ok]]
    else:
        raise ValueError(f"time_source {time_source!r}: expected 'samples' or 'timestamps'")
    return out


def durations(
    store: Store, attempt_ids: np.ndarray, time_source: str = "samples", dt: float = 0.02
) -> np.ndarray:
    """Attempt durations under the same convention (`preempt.data.episodes`)."""
    return attempt_durations(store.attempts.loc[np.asarray(attempt_ids)], time_source, dt)


def cells(success: np.ndarray, code: np.ndarray) -> np.ndarray:
    """The outcome cell ("tp" ... "ncf") of every attempt; raises on an unknown code."""
    success = np.asarray(success, dtype=bool)
    code = np.asarray(code)
    if success.shape != code.shape:
        raise ValueError("success and code must have one entry per attempt")
    if not np.isin(code, (POS, NEG, NONE)).all():
        raise ValueError("decision codes must be 1 (Pos), -1 (Neg) or 0 (none)")
    return np.select(
        [
            success & (code == POS),
            success & (code == NEG),
            ~success & (code == NEG),
            ~success & (code == POS),
            success,
        ],
        ["tp", "fn", "tn", "fp", "ncs"],
        default="ncf",
    )


def _mean(x: np.ndarray) -> float | None:
    return float(np.mean(x)) if x.size else None


@dataclass(frozen=True)
class Confusion:
    """Counts, rates (P_X) and mean times of one set of attempts."""

    attempts: int
    counts: dict[str, int]
    mts_s: float | None
    mtf_s: float | None
    mtn_s: float | None
    mtp_s: float | None
    extra: dict[str, float | None] = field(default_factory=dict)

    @property
    def rates(self) -> dict[str, float]:
        n = self.attempts
        return {k: (v / n if n else float("nan")) for k, v in self.counts.items()}

    @classmethod
    def from_decisions(
        cls,
        success: np.ndarray,
        code: np.ndarray,
        decision_time_s: np.ndarray,
        duration_s: np.ndarray,
    ) -> Confusion:
        """From per-attempt truth, decision code, decision time (NaN: none) and duration."""
        success = np.asarray(success, dtype=bool)
        code = np.asarray(code)
        t = np.asarray(decision_time_s, dtype=np.float64)
        dur = np.asarray(duration_s, dtype=np.float64)
        if not (success.shape == code.shape == t.shape == dur.shape):
            raise ValueError("one entry per attempt in every input")
        if np.isnan(t[code != NONE]).any() or (~np.isnan(t[code == NONE])).any():
            raise ValueError("a decision needs a time and no decision has none")
        cell = cells(success, code)
        counts = {k: int(np.count_nonzero(cell == k)) for k in CELLS}
        return cls(
            attempts=int(success.size),
            counts=counts,
            mts_s=_mean(dur[success]),
            mtf_s=_mean(dur[~success]),
            mtn_s=_mean(t[code == NEG]),
            mtp_s=_mean(t[code == POS]),
            extra={
                "mtn_tn_s": _mean(t[cell == "tn"]),
                "mtn_fn_s": _mean(t[cell == "fn"]),
                "mtp_tp_s": _mean(t[cell == "tp"]),
                "mtp_fp_s": _mean(t[cell == "fp"]),
            },
        )

    @classmethod
    def from_frame(cls, frame: pd.DataFrame) -> Confusion:
        """From a decisions table (columns success, code, decision_time_s, duration_s)."""
        return cls.from_decisions(
            frame["success"].to_numpy(),
            frame["code"].to_numpy(),
            frame["decision_time_s"].to_numpy(),
            frame["duration_s"].to_numpy(),
        )

    def eq1_args(self, mtn_if_no_neg_s: float) -> Eq1Args | None:
        """Eq. 1's arguments at this matrix (`preempt.makespan.measured.eq1_args`, where
        `mtn_if_no_neg_s` is documented); None without a success or a failure (no MTS or
        MTF, so no makespan to predict)."""
        if self.mts_s is None or self.mtf_s is None:
            return None
        return eq1_args(
            self.rates, self.mts_s, self.mtf_s, self.mtn_s, mtn_if_no_neg_s=mtn_if_no_neg_s
        )

    def as_dict(self) -> dict[str, Any]:
        return {
            "attempts": self.attempts,
            "counts": dict(self.counts),
            "rates": self.rates,
            "mts_s": self.mts_s,
            "mtf_s": self.mtf_s,
            "mtn_s": self.mtn_s,
            "mtp_s": self.mtp_s,
            **self.extra,
        }
